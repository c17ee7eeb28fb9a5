"""Helpers the tests of several components share (on sys.path through ``pythonpath`` in pytest.ini)."""

from __future__ import annotations

import socket
import threading
import time
from typing import Callable, Iterable

SIM_TCP_BASE_PORT = 5760
"""TCP port of instance 0 of ArduPilot SITL and of the embedded simulator."""
PORTS_PER_INSTANCE = 10


def first_free_instance(instances: Iterable[int], base_port: int = SIM_TCP_BASE_PORT,
                        ports_per_instance: int = PORTS_PER_INSTANCE) -> int:
    """The first of ``instances`` whose TCP port (``base_port + ports_per_instance * i``) is free on 127.0.0.1;
    RuntimeError if none is."""
    instances = list(instances)
    for instance in instances:
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", base_port + ports_per_instance * instance))
            except OSError:
                continue
            return instance
    raise RuntimeError(f"no free simulator port among instances {instances[0]}..{instances[-1]}")


class Flight:
    """One connected vehicle with its command set and observer."""

    def __init__(self, simulator, vehicle):
        from uav_commands import StateObserver, command_set
        self.simulator = simulator
        self.vehicle = vehicle
        self.commands = command_set(vehicle)
        self.observer = StateObserver(vehicle, period=0.5)

    def execute(self, event: str, window: float = 3.0):
        return self.commands.execute(event, observer=self.observer, window=window)


def start_flight(simulator, flight_class: type[Flight] = Flight, timeout: float = 60.0) -> Flight:
    """Start ``simulator`` and connect to it through DroneKit (a ``flight_class`` of the two); the simulator is
    stopped if the connect fails."""
    from uav_commands import connect
    simulator.start()
    try:
        vehicle = connect(simulator.connection_string, timeout=timeout)
    except BaseException:
        simulator.stop()
        raise
    return flight_class(simulator, vehicle)


def fly_then_reset(simulator, commands, observer, flight: Iterable[str], after_reset: Iterable[str],
                   reset_seed: int = 6, window: float = 3.0) -> list[tuple]:
    """Fly the events of ``flight``, reset ``simulator`` (``reset_seed``), fly ``after_reset``: per event its
    outcome, message, times, mode, armed state, sample times and samples, and the reset's first sample, for
    comparing two ways of flying the same events record by record."""
    records = []
    for event in (*flight, None, *after_reset):
        if event is None:
            simulator.reset(seed=reset_seed)
            records.append(("reset", observer.sample()))
            continue
        r = commands.execute(event, observer=observer, window=window)
        records.append((event, r.outcome, r.message, r.t_start, r.t_accepted, r.t_end, r.mode, r.armed,
                        r.sample_times, r.samples))
    return records


def at_vehicle_time(vehicle, t: float, action: Callable[[], None]) -> threading.Thread:
    """Run ``action`` on a thread once ``vehicle``'s time reaches ``t`` s (e.g. in the middle of a window)."""
    def wait_then_act():
        while vehicle.time_or_zero() < t:
            time.sleep(0.005)
        action()
    thread = threading.Thread(target=wait_then_act, daemon=True)
    thread.start()
    return thread


def cpu_share_while_idle(seconds: float = 2.0) -> float:
    """Share of one core this process used while the calling thread slept ``seconds`` wall seconds: what the
    process's other threads burn (a reader spinning on a dead socket uses all of it)."""
    cpu, wall = time.process_time(), time.monotonic()
    time.sleep(seconds)
    return (time.process_time() - cpu) / (time.monotonic() - wall)
