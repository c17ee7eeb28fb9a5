"""Sample-only telemetry at the sample instants (``UastVehicle.stream_for_samples``): in lockstep the messages that
only a sample reads are streamed at the instants the window samples at, not every 0.1 s; every sample still
shows each of them as of its own instant, so the samples are those of the 0.1 s streams, bit for bit."""

from __future__ import annotations

import importlib.util

import pytest
from uast_testsupport import first_free_instance

from uav_commands import StateObserver, command_set, connect
from uav_commands.link import SAMPLE_ONLY_MESSAGES
from uav_commands.vehicles import EmbeddedVehicle

pytestmark = [pytest.mark.e2e,
              pytest.mark.skipif(importlib.util.find_spec("uav_sim.cli") is None, reason="uav-sim not installed")]

PERIOD = 0.5
FLIGHT = ("Takeoff", "Arm", "Takeoff", "Disarm", "TurnRight", "MoveForward", "HoldAltitude", "FlyCircle", "Land")
"""A refused event (Takeoff while disarmed, Disarm while flying) costs 0.1 s and Arm waits for the vehicle to become
armable: they move the next window's sample instants off the previous window's."""
AFTER_RESET = ("Arm", "Takeoff", "ChangeRoll")
STAMPED = ("LOCAL_POSITION_NED", "SCALED_IMU", "SCALED_PRESSURE", "DISTANCE_SENSOR")
"""The sample-only messages that carry their instant (time_boot_ms)."""


class StampedObserver(StateObserver):
    """Records, with each sample, the vehicle time and the instant of each stamped sample-only message it read."""

    def __init__(self, vehicle, period: float) -> None:
        super().__init__(vehicle, period)
        self.stamps: list[tuple[int, dict[str, int]]] = []

    def sample(self) -> dict[str, float]:
        now_ms = round(self.vehicle.vehicle_time() * 1000)
        self.stamps.append((now_ms, {name: self.vehicle.latest(name).time_boot_ms for name in STAMPED}))
        return super().sample()


def fly(sample_streams: bool) -> tuple[list[tuple], StampedObserver, int]:
    """Fly :data:`FLIGHT`, reset the vehicle, fly :data:`AFTER_RESET`: each event's record, the observer and how
    many sample-only messages arrived."""
    with EmbeddedVehicle(instance=first_free_instance(range(20, 200)), seed=5) as simulator:
        vehicle = connect(simulator.connection_string, timeout=60)
        received = [0]

        def count(_vehicle, _name, _msg) -> None:
            received[0] += 1

        try:
            vehicle.sample_streams = sample_streams
            for name in SAMPLE_ONLY_MESSAGES:
                vehicle.add_message_listener(name, count)
            commands, observer = command_set(vehicle), StampedObserver(vehicle, period=PERIOD)
            records = []
            for event in FLIGHT + (None,) + AFTER_RESET:
                if event is None:
                    simulator.reset(seed=6)
                    records.append(("reset", observer.sample()))
                    continue
                r = commands.execute(event, observer=observer, window=3.0)
                records.append((event, r.outcome, r.message, r.t_start, r.t_accepted, r.t_end, r.mode, r.armed,
                                r.sample_times, r.samples))
            return records, observer, received[0]
        finally:
            vehicle.close()


def test_samples_see_every_sample_only_message_of_their_instant_with_half_the_messages():
    at_samples, observer, fewer = fly(sample_streams=True)
    every_step, _, all_of_them = fly(sample_streams=False)
    windows = [r for r in at_samples if r[0] != "reset"]
    assert len({round(r[4] * 1000) % round(PERIOD * 1000) for r in windows}) >= 2  # the sample instants moved
    for a, b in zip(at_samples, every_step, strict=True):
        assert a == b, f"{a[0]}: differs"
    assert len(observer.stamps) > 60
    for now_ms, stamps in observer.stamps:
        assert all(t == now_ms for t in stamps.values()), (now_ms, stamps)
    assert fewer < 0.3 * all_of_them, (fewer, all_of_them)
