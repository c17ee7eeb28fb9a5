"""Test kit: the simulator as a real subprocess on loopback, and a pymavlink ground station driving it."""
from __future__ import annotations

import math
import os
import subprocess
import sys
import time

from pymavlink import mavutil
from uast_testsupport import first_free_instance

from uav_sim.server import MAV_CMD_USER_1, PORTS_PER_INSTANCE, TCP_BASE_PORT

mavlink = mavutil.mavlink
START_TIMEOUT = 20.0  # wall s for the ready line
REPLY_TIMEOUT = 10.0  # wall s for an answer from the simulator


def free_instance(first: int = 40) -> int:
    """A simulator instance with a free port, starting at an offset of the pid so parallel runs spread out."""
    return first_free_instance(range(first + os.getpid() % 50, first + 400), TCP_BASE_PORT, PORTS_PER_INSTANCE)


def stop_process(proc: subprocess.Popen) -> None:
    """Terminate ``proc`` if it still runs, killing it if it does not exit within 10 s."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


class SimProcess:
    def __init__(self, *args: str, lockstep: bool = True, seed: int = 1, speedup: float = 0) -> None:
        self.instance = free_instance()
        self.port = TCP_BASE_PORT + PORTS_PER_INSTANCE * self.instance
        cmd = [sys.executable, "-m", "uav_sim.cli", "--instance", str(self.instance), "--speedup", str(speedup),
               "--seed", str(seed), *args]
        if lockstep:
            cmd.append("--lockstep")
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        if not line.startswith("UAV-SIM READY"):
            self.stop()
            raise RuntimeError(f"simulator did not start: {line!r} {self.proc.stderr.read()}")
        self.ready_line = line.strip()

    def stop(self) -> None:
        stop_process(self.proc)
        for f in (self.proc.stdout, self.proc.stderr):
            if f:
                f.close()


class Gcs:
    """A ground station on pymavlink that grants vehicle time in lockstep and records telemetry."""

    def __init__(self, port: int, rate_hz: int = 10) -> None:
        self.m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255, source_component=190)
        heartbeat = self.m.wait_heartbeat(timeout=REPLY_TIMEOUT)
        if heartbeat is None:
            raise AssertionError("no HEARTBEAT from the simulator")
        self.modes = mavutil.mode_mapping_byname(heartbeat.type)  # the vehicle's mode names -> numbers
        self.m.mav.request_data_stream_send(1, 1, mavlink.MAV_DATA_STREAM_ALL, rate_hz, 1)
        self.texts: list[str] = []
        self.last: dict[str, object] = {}
        self.log: list = []

    def close(self) -> None:
        self.m.close()

    def _recv(self, timeout: float):
        msg = self.m.recv_match(blocking=True, timeout=timeout)
        if msg is None:
            return None
        kind = msg.get_type()
        if kind == "STATUSTEXT":
            self.texts.append(msg.text)
        self.last[kind] = msg
        self.log.append(msg)
        return msg

    def wait(self, predicate, what: str, timeout: float = REPLY_TIMEOUT):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = self._recv(deadline - time.monotonic())
            if msg is not None and predicate(msg):
                return msg
        raise AssertionError(f"timed out waiting for {what}")

    def advance(self, seconds: float) -> list:
        """Grant vehicle time; returns the messages received while it ran."""
        start = len(self.log)
        boot_ms = self.boot_ms()
        result = self.command(MAV_CMD_USER_1, seconds)
        assert result == mavlink.MAV_RESULT_ACCEPTED, result
        target = boot_ms + int(round(seconds * 1000))
        self.wait(lambda m: m.get_type() == "SYSTEM_TIME" and m.time_boot_ms >= target, f"vehicle time {target} ms",
                  timeout=max(REPLY_TIMEOUT, seconds * 2))
        return self.log[start:]

    def boot_ms(self) -> int:
        st = self.last.get("SYSTEM_TIME")
        if st is None:
            self.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_SYSTEM_TIME)
            st = self.last.get("SYSTEM_TIME") or self.wait(lambda m: m.get_type() == "SYSTEM_TIME", "SYSTEM_TIME")
        return st.time_boot_ms

    def command(self, cmd: int, *params: float) -> int:
        p = list(params) + [0.0] * (7 - len(params))
        self.m.mav.command_long_send(1, 1, cmd, 0, *p)
        ack = self.wait(lambda m: m.get_type() == "COMMAND_ACK" and m.command == cmd, f"COMMAND_ACK of {cmd}")
        return ack.result

    def set_mode(self, name: str) -> int:
        return self.command(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, self.modes[name])

    def arm(self) -> int:
        return self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)

    def param_set(self, name: str, value: float) -> float:
        self.m.mav.param_set_send(1, 1, name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32)
        pv = self.wait(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == name, f"PARAM_VALUE {name}")
        return pv.param_value

    def rc_throttle_mid(self) -> None:
        self.m.mav.rc_channels_override_send(1, 1, 1500, 1500, 1500, 1500, 65535, 65535, 65535, 65535)

    def takeoff(self, alt: float = 10.0, settle: float = 15.0) -> list:
        self.advance(5.0)
        assert self.set_mode("GUIDED") == mavlink.MAV_RESULT_ACCEPTED
        assert self.arm() == mavlink.MAV_RESULT_ACCEPTED
        assert self.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt) == mavlink.MAV_RESULT_ACCEPTED
        return self.advance(settle)


def of(msgs: list, kind: str) -> list:
    return [m for m in msgs if m.get_type() == kind]


def yaw_rates_deg(msgs: list) -> list[float]:
    """Heading rate between consecutive VFR_HUD samples (deg/s), as Contract 1 derives Attitude.yaw_rate."""
    att = of(msgs, "ATTITUDE")
    rates = []
    for a, b in zip(att, att[1:]):
        dt = (b.time_boot_ms - a.time_boot_ms) / 1000.0
        if dt > 0:
            rates.append(math.degrees((b.yaw - a.yaw + math.pi) % (2 * math.pi) - math.pi) / dt)
    return rates


