"""Vehicle lifecycle for episodes: start a simulated vehicle, put it back at home, stop it.

:class:`EmbeddedVehicle` runs the project's embedded simulator (``uav-sim``) as a child process, lockstep on by
default; :class:`SitlVehicle` runs a user-supplied ArduPilot SITL binary (``$ARDUPILOT_SITL``) in a private
working directory. Both are context managers and serve MAVLink on 127.0.0.1 only from our side: we always
connect to 127.0.0.1 (ArduPilot SITL itself listens on every interface).
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import IO, Sequence

from pymavlink import mavutil

from uav_commands.errors import ConnectTimeout, VehicleLost, WaitArmableTimeout
from uav_commands.link import connect, live_connection

log = logging.getLogger(__name__)
mavlink = mavutil.mavlink

DEFAULT_HOME = (-35.363261, 149.165230, 584.0, 353.0)
"""lat deg, lon deg, alt m AMSL, heading deg: ArduPilot SITL's default home (CMAC, Canberra)."""
READY_LINE = re.compile(r"UAV-SIM READY (tcp:127\.0\.0\.1:\d+)")
STOP_TIMEOUT = 10.0
"""Wall seconds a child gets to exit after SIGTERM before SIGKILL."""
SITL_DEFAULT_SPEEDUP = 5.0
"""SITL's ``--speedup`` unless told otherwise: the fastest at which the flight verbs' SITL tests passed on the
2-core development machine (uav-commands/README.md, "ArduPilot SITL speed")."""
BASE_PORT = 5760
"""TCP port of instance 0; instance N adds 10 * N (ArduPilot SITL and uav-sim alike)."""
SITL_CONTROL_PORT_OFFSET = 2
"""SITL's SERIAL1 (tcp 5762 + 10 N): the launcher's own link, leaving SERIAL0 to the user."""
SITL_BOOT_TIMEOUT = 120.0
"""Vehicle seconds for SITL to become armable after boot (EKF convergence and GPS lock take ~20-40 s)."""
SITL_WALL_TIMEOUT = 120.0
"""Wall seconds for a SITL link-level step (the socket to appear, a parameter to be echoed)."""
SITL_CALIBRATION = {
    # the calibration a bench-set-up vehicle would have, so that the pre-arm checks pass (ArduPilot's autotest
    # passes the same kind of values as defaults); SITL simulates two IMUs, and offsets on a missing third one
    # fail "3D Accel calibration needed"
    **{f"INS_ACC{i}OFFS_{a}": 0.001 for i in ("", "2") for a in "XYZ"},
    **{f"INS_ACC{i}SCAL_{a}": 1.001 for i in ("", "2") for a in "XYZ"},
    **{f"COMPASS_OFS{i}_{a}": v for i in ("", "2", "3") for a, v in zip("XYZ", (5, 13, -18))},
    **{f"RC{ch}_{k}": v for ch in range(1, 9) for k, v in (("MIN", 1000), ("MAX", 2000), ("TRIM", 1500))},
    "BATT_MONITOR": 4,
}
SITL_RANGEFINDER = {"RNGFND1_TYPE": 100, "RNGFND1_MIN_CM": 20, "RNGFND1_MAX_CM": 4000, "RNGFND1_ORIENT": 25}
"""SITL's simulated downward rangefinder (type 100), 0.2-40 m: the RangeFinder keys exist only with one."""
SITL_COPTER_PARAMETERS = {**SITL_CALIBRATION, **SITL_RANGEFINDER, "FRAME_CLASS": 1, "FRAME_TYPE": 0,
                          "FS_THR_ENABLE": 1}
"""A '+' quad like SITL's "quad" model, with a rangefinder."""
SITL_PLANE_PARAMETERS = {**SITL_CALIBRATION, "RC3_TRIM": 1000, "SERVO3_MIN": 1000, "SERVO3_MAX": 2000}
"""SITL's "plane" model with ArduPlane's default tuning; a plane's throttle stick rests at the bottom, and its
throttle output spans the ESC's 1000-2000 us (ArduPlane's default minimum of 1100 us is 10 % thrust in SITL,
enough to roll at 4 m/s with the throttle closed)."""
SITL_MODEL_PARAMETERS = {"quad": SITL_COPTER_PARAMETERS, "plane": SITL_PLANE_PARAMETERS}


def _format_home(home: tuple[float, float, float, float]) -> str:
    if len(home) != 4:
        raise ValueError(f"home must be (lat, lon, alt, heading), got {home!r}")
    return ",".join(f"{x:g}" for x in home)


def _stop(process: subprocess.Popen | None, what: str, grace: float = STOP_TIMEOUT) -> None:
    """SIGTERM the child's process group, SIGKILL it if it does not exit in ``grace`` wall s; SIGKILL at once
    when ``grace`` is 0."""
    if process is None or process.poll() is not None:
        return
    try:
        if grace > 0:
            os.killpg(process.pid, signal.SIGTERM)
            try:
                process.wait(grace)
                return
            except subprocess.TimeoutExpired:
                log.warning("%s did not exit on SIGTERM; killing it", what)
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
    except ProcessLookupError:
        process.wait()


class EmbeddedVehicle:
    """The embedded simulator ``uav-sim`` as a child process (docs/INTERFACES.md "Vehicles").

    :param instance: serves ``tcp:127.0.0.1:5760 + 10 * instance``.
    :param speedup: vehicle/wall time ratio; 0 runs as fast as it can.
    :param seed: the simulator's seed (``SIM_SEED``).
    :param home: (lat deg, lon deg, alt m AMSL, heading deg).
    :param faults: ``SIM_FAULT_*`` names to switch on at start (``uav-sim/README.md``).
    :param lockstep: vehicle time advances only when the client grants it (docs/INTERFACES.md "Lockstep").
    :param ready_timeout: wall seconds to wait for the ready line.
    :param vehicle: ``uav-sim --vehicle``: ``copter`` (ArduCopter) or ``plane`` (ArduPlane).
    """

    def __init__(self, instance: int = 0, speedup: float = 0.0, seed: int = 1,
                 home: tuple[float, float, float, float] = DEFAULT_HOME, faults: Sequence[str] = (),
                 lockstep: bool = True, ready_timeout: float = 30.0, vehicle: str = "copter"):
        if instance < 0:
            raise ValueError(f"instance must be >= 0, got {instance}")
        if speedup < 0:
            raise ValueError(f"speedup must be >= 0 (0: as fast as possible), got {speedup}")
        self.instance, self.speedup, self.seed = instance, speedup, seed
        self.home, self.faults, self.lockstep = home, tuple(faults), lockstep
        self.vehicle = vehicle
        self.ready_timeout = ready_timeout
        self.connection_string = f"tcp:127.0.0.1:{BASE_PORT + 10 * instance}"
        self.process: subprocess.Popen | None = None
        self._output: list[str] = []
        self._ready = threading.Event()

    def command_line(self) -> list[str]:
        exe = shutil.which("uav-sim", path=str(Path(sys.executable).parent)) or shutil.which("uav-sim")
        if exe is None:
            raise FileNotFoundError(f"uav-sim is not installed next to {sys.executable} nor on PATH "
                                    "(pip install -e uav-sim)")
        cmd = [exe, "--instance", str(self.instance), "--speedup", f"{self.speedup:g}", "--seed", str(self.seed),
               f"--home={_format_home(self.home)}",  # '=': a southern latitude starts with '-'
               "--exit-with-parent",  # a killed owner must not leave its vehicle running
               "--vehicle", self.vehicle]

        for fault in self.faults:
            cmd += ["--fault", fault]
        return cmd + (["--lockstep"] if self.lockstep else [])

    def __enter__(self) -> EmbeddedVehicle:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def start(self) -> None:
        """Start ``uav-sim`` and return once it printed its ready line."""
        cmd = self.command_line()
        log.info("starting %s", " ".join(cmd))
        self._ready.clear()
        self.process = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                        start_new_session=True)
        drainer = threading.Thread(target=self._drain, args=(self.process.stdout,), daemon=True)
        drainer.start()
        deadline = time.monotonic() + self.ready_timeout
        while not self._ready.wait(0.1):
            exited = self.process.poll() is not None
            if exited or time.monotonic() > deadline:
                if exited:
                    drainer.join(1.0)  # the output up to the exit, for the message
                output = "".join(self._output[-20:])
                self.stop()
                why = "exited" if exited else f"printed no ready line within {self.ready_timeout} s"
                raise ConnectTimeout(f"uav-sim instance {self.instance} {why}; its output:\n{output}")

    def _drain(self, stream: IO[str]) -> None:
        """Read the child's output for ever (a full pipe would block it), spotting the ready line."""
        for line in stream:
            self._output.append(line)
            del self._output[:-200]
            match = READY_LINE.search(line)
            if match:
                self.connection_string = match.group(1)
                self._ready.set()
            log.debug("uav-sim[%d] %s", self.instance, line.rstrip())

    def stop(self) -> None:
        _stop(self.process, f"uav-sim instance {self.instance}")
        self.process = None

    def reset(self, seed: int) -> None:
        """A new episode: ``SIM_SEED`` = ``seed``, then reboot in place (vehicle at home, disarmed, time 0),
        over the open connection to this simulator if there is one (the connection stays up)."""
        if self.process is None or self.process.poll() is not None:
            raise VehicleLost(f"uav-sim instance {self.instance} is not running")
        vehicle = live_connection(self.connection_string)
        owned = vehicle is None
        if owned:
            vehicle = connect(self.connection_string, timeout=self.ready_timeout)
        try:
            vehicle.parameters["SIM_SEED"] = seed
            vehicle.reboot_in_place()
        finally:
            if owned:
                vehicle.close()
        self.seed = seed


class SitlVehicle:
    """ArduPilot SITL (``arducopter`` or ``arduplane`` built for ``--board sitl``) as a child process.

    :param binary: path of the SITL executable (``$ARDUPILOT_SITL``).
    :param instance: ``-I``; SERIAL0 is ``tcp:127.0.0.1:5760 + 10 * instance`` (pick one nobody else uses).
    :param speedup: ``--speedup``.
    :param home: ``--home`` (lat, lon, alt m AMSL, heading).
    :param model: ``--model`` (``quad`` for ArduCopter, ``plane`` for ArduPlane).
    :param parameters: boot-time defaults of the wiped EEPROM (a ``--defaults`` file written to the private
        working directory); defaults to what the model needs (:data:`SITL_MODEL_PARAMETERS`).
    """

    def __init__(self, binary: str, instance: int = 0, speedup: float = SITL_DEFAULT_SPEEDUP,
                 home: tuple[float, float, float, float] = DEFAULT_HOME, model: str = "quad",
                 parameters: dict[str, float] | None = None):
        if not os.access(binary, os.X_OK):
            raise FileNotFoundError(f"ArduPilot SITL binary {binary!r} does not exist or is not executable")
        if speedup <= 0:
            raise ValueError(f"speedup must be > 0 for ArduPilot SITL, got {speedup}")
        self.binary, self.instance, self.speedup, self.home, self.model = binary, instance, speedup, home, model
        self.parameters = dict(SITL_MODEL_PARAMETERS.get(model, {}) if parameters is None else parameters)
        self.connection_string = f"tcp:127.0.0.1:{BASE_PORT + 10 * instance}"
        self._control_address = f"tcp:127.0.0.1:{BASE_PORT + 10 * instance + SITL_CONTROL_PORT_OFFSET}"
        self.process: subprocess.Popen | None = None
        self.workdir: str | None = None
        self._log: IO[str] | None = None

    def __enter__(self) -> SitlVehicle:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def start(self) -> None:
        """Start SITL with a wiped EEPROM and :attr:`parameters` in a fresh working directory, and return once
        it is armable."""
        self.workdir = tempfile.mkdtemp(prefix=f"uast-sitl-{self.instance}-")
        self._log = open(Path(self.workdir) / "sitl.log", "w")
        cmd = [self.binary, "-I", str(self.instance), "--model", self.model, "--speedup", f"{self.speedup:g}",
               f"--home={_format_home(self.home)}", "--serial0", "tcp:0", "--wipe"]
        if self.parameters:
            # boot-time defaults of the wiped EEPROM: FRAME_CLASS only takes effect at boot, and a reboot
            # over MAVLink would race the re-exec of the process
            defaults = Path(self.workdir) / "uast.parm"
            defaults.write_text("".join(f"{name} {value:g}\n" for name, value in self.parameters.items()))
            cmd += ["--defaults", str(defaults)]
        log.info("starting %s in %s", " ".join(cmd), self.workdir)
        self.process = subprocess.Popen(cmd, cwd=self.workdir, stdout=self._log, stderr=subprocess.STDOUT,
                                        start_new_session=True)
        try:
            link = self._open_control()
            self._wait_armable(link)
            link.close()
        except BaseException:
            self.stop()
            raise

    def _sitl_output(self) -> str:
        if self.workdir is None:
            return ""
        return (Path(self.workdir) / "sitl.log").read_text(errors="replace")[-2000:]

    def _open_control(self) -> mavutil.mavfile:
        """The launcher's own MAVLink link on SERIAL1, once SITL listens and sends HEARTBEATs."""
        deadline = time.monotonic() + SITL_WALL_TIMEOUT
        while True:
            if self.process.poll() is not None:
                raise VehicleLost(f"SITL exited with {self.process.returncode}:\n{self._sitl_output()}")
            try:
                # retries=0: one attempt, our own loop retries; pymavlink's retries print "Connection refused
                # sleeping" to stdout on every boot
                link = mavutil.mavlink_connection(self._control_address, source_system=254, autoreconnect=False,
                                                  retries=0)
            except OSError as e:
                log.debug("SITL instance %d not listening yet on %s: %s", self.instance, self._control_address, e)
                if time.monotonic() > deadline:
                    raise ConnectTimeout(f"SITL never listened on {self._control_address}:\n{self._sitl_output()}")
                threading.Event().wait(0.2)  # link-level retry while the process binds its port
                continue
            if link.wait_heartbeat(timeout=30) is not None:
                link.mav.request_data_stream_send(link.target_system, link.target_component,
                                                  mavlink.MAV_DATA_STREAM_ALL, 4, 1)
                return link
            link.close()
            if time.monotonic() > deadline:
                raise ConnectTimeout(f"no HEARTBEAT from SITL on {self._control_address}:\n{self._sitl_output()}")

    def _wait_armable(self, link: mavutil.mavfile) -> None:
        """Wait, on vehicle time (SYSTEM_TIME), until the pre-arm checks pass and the EKF has an absolute
        horizontal position (GUIDED needs one)."""
        start: float | None = None
        prearm = ekf = False
        last_text = ""
        while True:
            msg = link.recv_match(type=["SYSTEM_TIME", "SYS_STATUS", "EKF_STATUS_REPORT", "STATUSTEXT"],
                                  blocking=True, timeout=5)
            if msg is None:
                if self.process.poll() is not None:
                    raise VehicleLost(f"SITL exited with {self.process.returncode}:\n{self._sitl_output()}")
                continue
            kind = msg.get_type()
            if kind == "STATUSTEXT":
                last_text = msg.text
                log.debug("SITL instance %d: %s", self.instance, msg.text)
            elif kind == "SYS_STATUS":
                prearm = bool(msg.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK)
            elif kind == "EKF_STATUS_REPORT":
                ekf = bool(msg.flags & mavlink.EKF_PRED_POS_HORIZ_ABS)
            elif kind == "SYSTEM_TIME":
                now = msg.time_boot_ms / 1000.0
                start = now if start is None else start
                if prearm and ekf:
                    log.info("SITL instance %d armable at %.1f vehicle s", self.instance, now)
                    return
                if now - start > SITL_BOOT_TIMEOUT:
                    raise WaitArmableTimeout(f"Failed to attain armable want pre-arm checks and EKF position, "
                                             f"reached prearm={prearm} ekf={ekf} after {now - start:.0f} s "
                                             f"(last STATUSTEXT {last_text!r})")

    def stop(self) -> None:
        """Kill SITL at once: its EEPROM is wiped at the next start anyway, and at a speed-up above 1 its main
        loop waits for its serial queues to drain, which never happens once a client closed its link with data
        queued: SIGTERM would wait for the kill."""
        _stop(self.process, f"SITL instance {self.instance}", grace=0)
        self.process = None
        if self._log is not None:
            self._log.close()
            self._log = None
        if self.workdir is not None:
            shutil.rmtree(self.workdir, ignore_errors=True)
            self.workdir = None

    def reset(self, seed: int) -> None:
        """A new episode: restart SITL with a wiped EEPROM (its connections drop: connect again). ArduPilot
        SITL has no seed of its own; ``seed`` is logged for the record."""
        log.info("resetting SITL instance %d (seed %d: SITL is not seeded)", self.instance, seed)
        self.stop()
        self.start()

