"""The connection watchdogs: connect gives up when parameters never come, a stalled vehicle is declared
lost in time, and a link that closes (a killed simulator, a peer that hangs up, a serial device that drops)
is declared lost at once, quietly, with no thread left reading it (DroneKit ``test_timeout.py`` style, on
real sockets and a real pseudo-terminal)."""

from __future__ import annotations

import os
import pty
import select
import signal
import socket
import threading
import time
import tty
from typing import Callable

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2
from uast_testsupport import Flight, at_vehicle_time, cpu_share_while_idle, first_free_instance

from uav_commands import ConnectTimeout, VehicleLost, connect
from uav_commands.link import LINK_TIMEOUT
from uav_commands.vehicles import EmbeddedVehicle

LOST_OUTPUT_LINES = 3
"""Lines a lost link may print (stdout and stderr together): pymavlink printed one per read."""
IDLE_CPU_SHARE = 0.1
"""Share of one core the process may use while idle after the loss (a spinning reader uses all of it)."""


class HeartbeatOnlyPeer:
    """A TCP peer on 127.0.0.1 that sends a copter HEARTBEAT each 0.2 s and never answers for parameters,
    the case where DroneKit's own connect hangs for ever."""

    def __init__(self):
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self):
        self.server.settimeout(0.2)
        while not self._stop.is_set():
            try:
                conn, _ = self.server.accept()
            except socket.timeout:
                continue
            mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
            with conn:
                while not self._stop.wait(0.2):
                    hb = mav.heartbeat_encode(mavlink2.MAV_TYPE_QUADROTOR, mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                              mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4,
                                              mavlink2.MAV_STATE_STANDBY)
                    try:
                        conn.sendall(hb.pack(mav))
                    except OSError:
                        break

    def close(self):
        self._stop.set()
        self._thread.join()
        self.server.close()


def test_connect_gives_up_when_parameters_never_arrive():
    peer = HeartbeatOnlyPeer()
    try:
        started = time.monotonic()
        with pytest.raises(ConnectTimeout, match="PARAM_VALUE"):
            connect(f"tcp:127.0.0.1:{peer.port}", timeout=3.0)
        assert time.monotonic() - started < 10.0
    finally:
        peer.close()


def test_connect_rejects_a_non_positive_timeout():
    with pytest.raises(ValueError, match="timeout must be > 0"):
        connect("tcp:127.0.0.1:1", timeout=0)


def test_stalled_vehicle_is_declared_lost(own_flight):
    """SIGSTOP the simulator: the next wait on vehicle time raises VehicleLost once no HEARTBEAT came for 3 s."""
    flight = own_flight
    flight.observer.sample()
    os.kill(flight.simulator.process.pid, signal.SIGSTOP)
    stopped = time.monotonic()
    try:
        with pytest.raises(VehicleLost, match="no HEARTBEAT"):
            flight.commands.delay_sim_time(3600.0, "until the link is declared lost")
        lost_after = time.monotonic() - stopped
    finally:
        os.kill(flight.simulator.process.pid, signal.SIGCONT)
    assert 2.5 <= lost_after <= 8.0, f"declared lost {lost_after:.1f} s after the stall"


def assert_lost_at_once_and_quietly(flight, cut: Callable[[], None], capfd, reason: str) -> None:
    """Cut the link 1 vehicle s into a long window: ``execute`` raises :class:`VehicleLost` saying ``reason``
    before the HEARTBEAT timeout could have fired, the terminal gets at most a few lines, and afterwards no
    thread spins on the dead link."""
    cut_at: list[float] = []
    killer = at_vehicle_time(flight.vehicle, flight.vehicle.time_or_zero() + 1.0,
                             lambda: (cut_at.append(time.monotonic()), cut()))
    capfd.readouterr()
    with pytest.raises(VehicleLost, match=reason) as lost:
        flight.execute("Arm", window=600.0)
    lost_after = time.monotonic() - cut_at[0]
    killer.join()
    cpu_share = cpu_share_while_idle()
    out, err = capfd.readouterr()
    lines = (out + err).splitlines()
    assert "no HEARTBEAT" not in str(lost.value)
    assert lost_after < LINK_TIMEOUT, f"declared lost {lost_after:.2f} s after the cut: by the watchdog"
    assert len(lines) <= LOST_OUTPUT_LINES, f"{len(lines)} lines after the loss, e.g. {lines[:3]}"
    assert cpu_share < IDLE_CPU_SHARE, f"{cpu_share:.0%} of a core used after the loss: a thread spins"


def test_a_killed_vehicle_is_declared_lost_at_once_and_quietly(own_flight, capfd):
    """kill -9 of the simulator (or SITL) in the middle of a window."""
    process = own_flight.simulator.process
    assert_lost_at_once_and_quietly(own_flight, lambda: os.kill(process.pid, signal.SIGKILL), capfd,
                                    "closed: (EOF|the connection was reset)")


class Relay:
    """Copies bytes both ways between the embedded simulator's TCP port and a link of its own, the way a
    telemetry radio or a network hop would, until :meth:`cut` drops that link: :meth:`tcp` is a TCP port on
    127.0.0.1 whose cut is a clean hang-up (FIN: every read then returns 0 bytes, the case pymavlink printed
    "EOF on TCP socket" for, some 400,000 times in 3 s); :meth:`serial` is a serial device (a
    pseudo-terminal standing for a USB telemetry radio) whose cut unplugs it (reads then fail with EIO)."""

    def __init__(self, simulator: EmbeddedVehicle, connection_string: str, near: Callable[[], int],
                 drop: Callable[[], None], release: Callable[[], None]):
        self.connection_string = connection_string
        port = int(simulator.connection_string.rsplit(":", 1)[1])
        self._upstream = socket.create_connection(("127.0.0.1", port))
        self._near, self._drop, self._release = near, drop, release
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._copy, daemon=True)
        self._thread.start()

    @classmethod
    def tcp(cls, simulator: EmbeddedVehicle) -> "Relay":
        server = socket.create_server(("127.0.0.1", 0))
        accepted: list[socket.socket] = []

        def near() -> int:
            accepted.append(server.accept()[0])
            server.close()
            return accepted[0].fileno()
        return cls(simulator, f"tcp:127.0.0.1:{server.getsockname()[1]}", near,
                   lambda: accepted[0].shutdown(socket.SHUT_WR), lambda: [s.close() for s in accepted])

    @classmethod
    def serial(cls, simulator: EmbeddedVehicle) -> "Relay":
        master, slave = pty.openpty()
        tty.setraw(slave)  # no line discipline between the relay and pyserial: MAVLink is binary
        ends = [master, slave]

        def unplug() -> None:
            while ends:
                os.close(ends.pop())
        return cls(simulator, os.ttyname(slave), lambda: master, unplug, unplug)

    def _copy(self) -> None:
        near, up = self._near(), self._upstream.fileno()
        while not self._stop.is_set():
            ready, _, _ = select.select([near, up], [], [], 0.05)
            for fd in ready:
                data = os.read(fd, 65536)
                if not data:
                    return
                os.write(up if fd == near else near, data)

    def cut(self) -> None:
        self._stop.set()
        self._thread.join()
        self._drop()

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        self._release()
        self._upstream.close()


@pytest.fixture
def simulator():
    sim = EmbeddedVehicle(instance=first_free_instance(range(20, 200)), speedup=0, seed=7)
    sim.start()
    yield sim
    sim.stop()


@pytest.mark.e2e
@pytest.mark.parametrize("link, reason", [("tcp", "closed: EOF"),
                                          ("serial", "closed: .*(disconnected|Input/output error)")])
def test_a_link_that_drops_is_declared_lost_at_once_and_quietly(simulator, capfd, link, reason):
    relay = getattr(Relay, link)(simulator)
    flight = Flight(simulator, connect(relay.connection_string, timeout=60.0))
    try:
        assert_lost_at_once_and_quietly(flight, relay.cut, capfd, reason)
    finally:
        flight.vehicle.close()
        relay.close()
