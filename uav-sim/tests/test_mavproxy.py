"""MAVProxy connects and switches modes while a DroneKit client is attached to the same simulator.

MAVProxy is driven through a pseudo-terminal, as ArduPilot's autotest drives it with pexpect: its `--cmd` option
runs before the first HEARTBEAT has told it the vehicle type, so "mode GUIDED" would be looked up in the
fixed-wing mode table (GUIDED = 15) and refused. Typed at the prompt after "online system 1", it is a copter
mode name.
"""
from __future__ import annotations

import os
import pty
import select
import shutil
import subprocess
import sys
import time

import pytest
from uav_sim_testkit import stop_process

MAVPROXY_TIMEOUT = 60.0  # wall s for MAVProxy to come online / answer


class MavproxyConsole:
    def __init__(self, master: str, cwd: str) -> None:
        exe = shutil.which("mavproxy.py", path=os.path.dirname(sys.executable))
        if exe is None:
            pytest.fail("mavproxy.py is not installed next to the test interpreter")
        self.fd, slave = pty.openpty()
        self.proc = subprocess.Popen([sys.executable, exe, "--master", master, "--nowait", "--show-errors"],
                                     stdin=slave, stdout=slave, stderr=slave, cwd=cwd, close_fds=True)
        os.close(slave)
        self.output = ""

    def expect(self, text: str, timeout: float = MAVPROXY_TIMEOUT) -> None:
        deadline = time.monotonic() + timeout
        while text not in self.output:
            left = deadline - time.monotonic()
            if left <= 0 or self.proc.poll() is not None:
                raise AssertionError(f"MAVProxy never printed {text!r}; it printed:\n{self.output[-3000:]}")
            ready, _, _ = select.select([self.fd], [], [], min(left, 0.5))
            if ready:
                try:
                    self.output += os.read(self.fd, 65536).decode(errors="replace")
                except OSError:  # the pty closes when MAVProxy exits
                    pass

    def send(self, line: str) -> None:
        self.output = ""
        os.write(self.fd, (line + "\r\n").encode())

    def close(self) -> None:
        stop_process(self.proc)
        os.close(self.fd)


def wait_mode(vehicle, name: str, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while vehicle.mode.name != name:
        assert time.monotonic() < deadline, f"DroneKit still sees {vehicle.mode.name}, not {name}"
        time.sleep(0.05)


def test_MavproxySwitchesModeSeenByDronekitAtTheSameTime(sim, tmp_path):
    from dronekit import connect

    p = sim(lockstep=False, speedup=5)
    vehicle = connect(f"tcp:127.0.0.1:{p.port}", wait_ready=True, timeout=30)
    modes_seen: list[int] = []
    vehicle.add_message_listener("HEARTBEAT", lambda _v, _name, msg: modes_seen.append(msg.custom_mode))
    console = MavproxyConsole(f"tcp:127.0.0.1:{p.port}", str(tmp_path))
    try:
        console.expect("online system 1")
        console.send("mode GUIDED")
        console.expect("GUIDED>")  # MAVProxy's prompt follows the HEARTBEAT mode
        wait_mode(vehicle, "GUIDED")  # DroneKit saw the change in the HEARTBEAT custom_mode
        console.send("mode LOITER")
        console.expect("LOITER>")
        wait_mode(vehicle, "LOITER")
        assert modes_seen[-1] == 5  # LOITER's copter mode number
        console.send("param show RTL_ALT")
        console.expect("RTL_ALT")
        assert vehicle.parameters["RTL_ALT"] == 1500  # the simulator still serves the first client
        assert p.proc.poll() is None
    finally:
        console.close()
        vehicle.close()


def wait_altitude(vehicle, metres: float, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while (vehicle.location.global_relative_frame.alt or 0.0) < metres:
        assert time.monotonic() < deadline, f"DroneKit sees {vehicle.location.global_relative_frame.alt} m"
        time.sleep(0.05)


def test_MavproxyAndDronekitFlyThePlane(sim, tmp_path):
    """DroneKit arms the embedded ArduPlane in MANUAL, MAVProxy sends it through TAKEOFF into LOITER."""
    from dronekit import VehicleMode, connect

    p = sim("--vehicle", "plane", lockstep=False, speedup=10)
    vehicle = connect(f"tcp:127.0.0.1:{p.port}", wait_ready=True, timeout=30)
    console = MavproxyConsole(f"tcp:127.0.0.1:{p.port}", str(tmp_path))
    try:
        console.expect("online system 1")
        deadline = time.monotonic() + 30
        while not vehicle.is_armable:
            assert time.monotonic() < deadline, "the plane never became armable"
            time.sleep(0.1)
        assert vehicle._vehicle_type == 1 and vehicle.mode.name == "MANUAL"  # MAV_TYPE_FIXED_WING
        vehicle.armed = True
        deadline = time.monotonic() + 10
        while not vehicle.armed:
            assert time.monotonic() < deadline, "DroneKit could not arm the plane"
            time.sleep(0.05)
        console.send("mode TAKEOFF")
        console.expect("TAKEOFF>")
        wait_mode(vehicle, "TAKEOFF")
        wait_altitude(vehicle, 30.0)
        console.send("mode LOITER")
        console.expect("LOITER>")
        wait_mode(vehicle, "LOITER")
        assert vehicle.airspeed > 9.0 and vehicle.location.global_relative_frame.alt > 30.0
        vehicle.mode = VehicleMode("RTL")
        console.expect("RTL>")  # MAVProxy follows what DroneKit commanded
        console.send("param show TKOFF_ALT")
        console.expect("TKOFF_ALT")
        assert vehicle.parameters["TKOFF_ALT"] == 50
    finally:
        console.close()
        vehicle.close()
