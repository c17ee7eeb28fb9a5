"""Recorded flights as telemetry: MAVLink telemetry logs (``.tlog``, as MAVProxy and Mission Planner write them)
and ArduPilot DataFlash logs (``.bin``), read with pymavlink (``mavutil.mavlink_connection``) and sampled by the
live :class:`~uav_commands.observer.StateObserver`, so that a log and a live flight give the same flight data.

A ``.tlog`` holds the MAVLink messages the observer reads live. A ``.bin`` holds DataFlash messages instead;
:data:`DATAFLASH_SOURCES` says which DataFlash message stands in for which MAVLink field, and
:data:`DATAFLASH_MISSING` which flight-data keys a ``.bin`` cannot provide. ``uav-commands/README.md`` has the
table. :func:`record_tlog` records a live flight as a ``.tlog`` (what MAVProxy's ``--logfile`` writes).

Sampling is the live one: one sample per ``period`` of vehicle time (``time_boot_ms``, ``TimeUS``), at the
multiples of the period, each taken after every message stamped up to its time; a reboot (vehicle time going back
more than :data:`~uav_commands.link.REBOOT_TIME_DROP`) starts the telemetry afresh, as live.
"""

from __future__ import annotations

import contextlib
import math
import os
import threading
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Iterator

from pymavlink import mavutil

from uav_commands.link import REBOOT_TIME_DROP
from uav_commands.observer import G, StateObserver

mavlink = mavutil.mavlink
NAN = math.nan
TLOG_SUFFIXES = (".tlog",)
DATAFLASH_SUFFIXES = (".bin",)


class FlightLogError(ValueError):
    """A file that is not a flight log UAST can read; the message names the file."""


@dataclass(frozen=True)
class LogSample:
    """One sample of a recorded flight.

    :param time: vehicle seconds since boot.
    :param boot: boots of the vehicle before this one in the log (0 for the first).
    :param sample: the flight data (Contract 1 keys), as :meth:`StateObserver.sample` gives it live.
    :param mode: the flight mode's name (``"GUIDED"``), None before the log names one.
    :param armed: whether the motors were armed, None before the log says.
    :param crashed: the observer's crash flag (a crash STATUSTEXT or an impact) since the boot began.
    :param failsafe: the observer's failsafe flag since the boot began.
    :param reason: what set :attr:`crashed` or :attr:`failsafe`.
    """

    time: float
    boot: int
    sample: dict[str, float]
    mode: str | None
    armed: bool | None
    crashed: bool = False
    failsafe: bool = False
    reason: str = ""


@dataclass
class LogTelemetry:
    """The :class:`~uav_commands.observer.Telemetry` of a recorded flight: fed message by message in log order,
    it keeps the newest message of each type on vehicle time, as a live :class:`~uav_commands.link.UastVehicle`
    does."""

    _latest: dict[str, Any] = field(default_factory=dict)
    _arrived_ms: dict[str, int] = field(default_factory=dict)
    _time_ms: int | None = None
    _clock_ms: int | None = None
    _reboots: int = 0
    _texts: list[str] = field(default_factory=list)

    def feed(self, name: str, msg: Any, time_ms: int | None) -> None:
        """Take ``msg`` of type ``name``, stamped ``time_ms`` vehicle milliseconds (None if it carries no time)."""
        if time_ms is not None:
            if self.reboots_at(time_ms):
                self._reboots += 1
                self._latest.clear()
                self._arrived_ms.clear()
                self._time_ms = None
            if self._time_ms is None or time_ms > self._time_ms:
                self._time_ms = self._clock_ms = time_ms
        self._latest[name] = msg
        self._arrived_ms[name] = self._time_ms or 0
        if name == "STATUSTEXT":
            self._texts.append(msg.text)

    def reboots_at(self, time_ms: int) -> bool:
        """Whether a message stamped ``time_ms`` means that the vehicle rebooted: its time is more than
        :data:`~uav_commands.link.REBOOT_TIME_DROP` behind the newest one, as live."""
        return self._time_ms is not None and self._time_ms - time_ms > REBOOT_TIME_DROP * 1000

    def at(self, time_ms: int) -> None:
        """Read the telemetry as of ``time_ms`` (a sample time at or after the newest message)."""
        self._clock_ms = time_ms

    @property
    def time_ms(self) -> int | None:
        """Vehicle milliseconds of the newest stamped message of this boot, None before one."""
        return self._time_ms

    def latest(self, name: str) -> Any:
        return self._latest.get(name)

    def age(self, name: str) -> float | None:
        arrived = self._arrived_ms.get(name)
        return None if arrived is None else ((self._clock_ms or 0) - arrived) / 1000.0

    def vehicle_time(self) -> float:
        return (self._clock_ms or 0) / 1000.0

    @property
    def reboots(self) -> int:
        return self._reboots

    @property
    def statustext_count(self) -> int:
        return len(self._texts)

    def statustexts_since(self, count: int) -> list[str]:
        return self._texts[count:]

    def mode_and_armed(self) -> tuple[str | None, bool | None]:
        """The flight mode's name and the arming state of the newest HEARTBEAT, (None, None) before one."""
        heartbeat = self._latest.get("HEARTBEAT")
        if heartbeat is None:
            return None, None
        mode = mavutil.mode_string_v10(heartbeat)
        armed = bool(heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        return (None if mode.startswith("Mode(") else mode), armed


def read_samples(path: str | os.PathLike[str], period: float = 0.5) -> Iterator[LogSample]:
    """The samples of a ``.tlog`` or ``.bin`` flight log, one per ``period`` vehicle seconds.

    :raises FlightLogError: the file does not exist, has another suffix, or holds no vehicle telemetry.
    """
    if period <= 0:
        raise ValueError(f"period must be > 0 vehicle seconds, got {period}")
    path = Path(path)
    if not path.is_file():
        raise FlightLogError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix in TLOG_SUFFIXES:
        messages = _tlog_messages(path)
    elif suffix in DATAFLASH_SUFFIXES:
        messages = _dataflash_messages(path)
    else:
        wanted = ", ".join(TLOG_SUFFIXES + DATAFLASH_SUFFIXES)
        raise FlightLogError(f"{path}: not a flight log UAST reads (want {wanted})")
    telemetry = LogTelemetry()
    observer = StateObserver(telemetry, period=period)
    period_ms = round(period * 1000)
    next_ms: int | None = None
    boot = 0
    any_sample = False

    def take(at_ms: int) -> LogSample:
        telemetry.at(at_ms)
        mode, armed = telemetry.mode_and_armed()
        sample = {k: v for k, v in observer.sample().items() if not math.isnan(v)}
        return LogSample(at_ms / 1000.0, boot, sample, mode, armed, observer.crashed, observer.failsafe,
                         observer.reason)

    def due(until_ms: int) -> Iterator[LogSample]:
        """The samples of the schedule up to ``until_ms``, every message stamped up to each already fed."""
        nonlocal next_ms, any_sample
        while next_ms is not None and next_ms <= until_ms:
            any_sample = True
            yield take(next_ms)
            next_ms += period_ms

    # A message without a time (VFR_HUD, HEARTBEAT, SYS_STATUS...) counts as of the next stamped message's time:
    # a vehicle sends each step's messages together, so those between the last message stamped T and the first
    # stamped after T already belong to the later step, and live they had not arrived when sample T was taken.
    unstamped: list[tuple[str, Any]] = []
    for name, msg, time_ms in messages:
        if time_ms is None:
            unstamped.append((name, msg))
            continue
        if telemetry.time_ms is not None:
            if telemetry.reboots_at(time_ms):
                yield from due(telemetry.time_ms)  # the end of the old boot
                next_ms = None  # the schedule starts again from the new boot's first time
            else:
                yield from due(time_ms - 1)
        telemetry.feed(name, msg, time_ms)
        for held in unstamped:
            telemetry.feed(*held, None)
        unstamped.clear()
        boot = telemetry.reboots
        if next_ms is None:
            next_ms = -(-time_ms // period_ms) * period_ms
    for held in unstamped:
        telemetry.feed(*held, None)
    if telemetry.time_ms is not None:
        yield from due(telemetry.time_ms)
    if not any_sample:
        raise FlightLogError(f"{path}: no vehicle telemetry stamped with vehicle time (time_boot_ms / TimeUS)")


# --- MAVLink telemetry logs ----------------------------------------------------------------------------------

def _tlog_messages(path: Path) -> Iterator[tuple[str, Any, int | None]]:
    """The vehicle's messages of a .tlog, with the vehicle time each carries. Vehicle time is SYSTEM_TIME's,
    else any time_boot_ms of the vehicle's own messages (its system id is the first non-GCS HEARTBEAT's);
    HEARTBEATs of ground stations on the link are skipped, as live."""
    try:
        connection = mavutil.mavlink_connection(str(path), robust_parsing=True)
    except Exception as e:  # pymavlink's .tlog index raises attribute and struct errors on a damaged file
        raise FlightLogError(f"{path}: not a readable MAVLink telemetry log: {e}") from None
    vehicle_system = None
    try:
        while True:
            try:
                msg = connection.recv_msg()
            except Exception as e:  # pymavlink raises its own and struct errors on a damaged log
                raise FlightLogError(f"{path}: not a readable MAVLink telemetry log: {e}") from None
            if msg is None:
                return
            name = msg.get_type()
            if name == "BAD_DATA":
                continue
            if name == "HEARTBEAT":
                if msg.type == mavlink.MAV_TYPE_GCS:
                    continue
                if vehicle_system is None:
                    vehicle_system = msg.get_srcSystem()
            if vehicle_system is not None and msg.get_srcSystem() != vehicle_system:
                continue
            time_ms = getattr(msg, "time_boot_ms", None) if vehicle_system is not None else None
            yield name, msg, time_ms
    finally:
        connection.close()


# --- DataFlash logs ------------------------------------------------------------------------------------------

DATAFLASH_SOURCES: dict[str, dict[str, str]] = {
    "HEARTBEAT": {"custom_mode": "MODE.ModeNum (MODE.Mode in older logs)",
                  "base_mode": "armed flag from ARM.ArmState, else EV.Id 10 (armed) / 11 (disarmed)",
                  "type": "vehicle type from the MSG/VER firmware banner (pymavlink's DFReader)"},
    "ATTITUDE": {"roll, pitch, yaw": "ATT.Roll, ATT.Pitch, ATT.Yaw (deg -> rad)",
                 "rollspeed, pitchspeed, yawspeed": "IMU[0] GyrX, GyrY, GyrZ (rad/s)"},
    "VFR_HUD": {"airspeed": "ARSP.Airspeed (only with an airspeed sensor)", "groundspeed": "GPS.Spd",
                "heading": "ATT.Yaw", "throttle": "CTUN.ThO x 100", "climb": "-XKF1.VD, else BARO.CRt"},
    "GLOBAL_POSITION_INT": {"lat, lon": "POS.Lat, POS.Lng", "alt": "POS.Alt", "relative_alt": "POS.RelHomeAlt",
                            "vx, vy, vz": "XKF1[0] VN, VE, VD, else GPS Spd/GCrs and VZ"},
    "LOCAL_POSITION_NED": {"x, y, z": "XKF1[0] PN, PE, PD"},
    "SCALED_IMU": {"xacc, yacc, zacc": "IMU[0] AccX, AccY, AccZ (m/s^2 -> mG)",
                   "xgyro, ygyro, zgyro": "IMU[0] GyrX, GyrY, GyrZ (rad/s -> mrad/s)",
                   "xmag, ymag, zmag": "MAG[0] MagX, MagY, MagZ (mGauss)"},
    "SCALED_PRESSURE": {"press_abs": "BARO[0].Press (Pa -> hPa)", "temperature": "BARO[0].Temp (degC -> cdegC)"},
    "SYS_STATUS": {"voltage_battery": "BAT[0].Volt", "current_battery": "BAT[0].Curr",
                   "battery_remaining": "BAT[0].RemPct"},
    "RANGEFINDER": {"distance": "RFND[0].Dist"},
    "STATUSTEXT": {"text": "MSG.Message"},
}
"""For each MAVLink message the observer reads, the DataFlash fields that stand in for its fields in a .bin."""
DATAFLASH_MISSING = {
    "UAV.airspeed": "a copter logs no airspeed (ARSP exists only with an airspeed sensor); its MAVLink VFR_HUD "
                    "airspeed is an estimate the log does not hold",
    "RangeFinder.voltage": "RFND logs the distance only",
    "Battery.level": "only in logs without BAT.RemPct (ArduPilot before 4.1)",
}
"""Flight-data keys a .bin cannot provide (or not always), and why; such keys are absent from its samples."""
DATAFLASH_ARMED_EVENT, DATAFLASH_DISARMED_EVENT = 10, 11
"""EV.Id of ArduPilot's LogEvent ARMED and DISARMED."""


def _dataflash_messages(path: Path) -> Iterator[tuple[str, Any, int | None]]:
    """The MAVLink messages the observer reads, built from the DataFlash messages of a .bin as
    :data:`DATAFLASH_SOURCES` says, each stamped with the TimeUS of the DataFlash message that completed it."""
    try:
        log = mavutil.mavlink_connection(str(path))
    except Exception as e:  # DFReader raises struct, index and value errors on a file that is not DataFlash
        raise FlightLogError(f"{path}: not a readable DataFlash log: {e}") from None
    df: dict[str, Any] = {}
    armed = _armed_when_the_log_began(log)
    mode_number: int | None = None
    try:
        while True:
            try:
                m = log.recv_msg()
            except Exception as e:
                raise FlightLogError(f"{path}: not a readable DataFlash log: {e}") from None
            if m is None:
                return
            name = m.get_type()
            instance = _instance(m)
            if instance not in (None, 0) or not hasattr(m, "TimeUS"):
                continue  # the first sensor of each kind only, as the observer reads IMU 0 live
            df[name] = m
            time_ms = int(m.TimeUS // 1000)
            if name == "MODE":
                mode_number = int(m.ModeNum if "ModeNum" in m.get_fieldnames() else m.Mode)
            elif name == "ARM":
                armed = bool(m.ArmState)
            elif name == "EV" and m.Id in (DATAFLASH_ARMED_EVENT, DATAFLASH_DISARMED_EVENT) and "ARM" not in df:
                armed = m.Id == DATAFLASH_ARMED_EVENT
            if name in ("MODE", "ARM", "EV") and mode_number is not None and armed is not None:
                yield "HEARTBEAT", _heartbeat(log.mav_type, mode_number, armed), time_ms
            for built in _built_from(name, df):
                yield built[0], built[1], time_ms
    finally:
        log.close()


def _armed_when_the_log_began(log: Any) -> bool | None:
    """Whether the vehicle was armed before the first DataFlash record of arming: by default (LOG_DISARMED 0)
    ArduPilot opens the log as it arms, too late for the arming's own ARM record, so a log whose first record
    of arming is a disarm was armed from its start. None when the log has no such record. Rewinds the log."""
    armed = None
    while (m := log.recv_match(type=["ARM", "EV"])) is not None:
        if m.get_type() == "ARM":
            armed = not bool(m.ArmState)
        elif m.Id in (DATAFLASH_ARMED_EVENT, DATAFLASH_DISARMED_EVENT):
            armed = m.Id == DATAFLASH_DISARMED_EVENT
        else:
            continue
        break
    log.rewind()
    return armed


def _instance(m: Any) -> int | None:
    for column in ("I", "Instance", "C", "Inst"):
        if column in m.get_fieldnames():
            return int(getattr(m, column))
    return None


class _Built(SimpleNamespace):
    """A MAVLink message built from DataFlash fields: its fields as attributes, its type from ``get_type``."""

    def __init__(self, name: str, **fields: Any):
        super().__init__(**fields)
        self._name = name

    def get_type(self) -> str:
        return self._name


def _heartbeat(mav_type: int, mode_number: int, armed: bool) -> _Built:
    flags = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
    return _Built("HEARTBEAT", type=mav_type, autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base_mode=flags,
                           custom_mode=mode_number,
                           system_status=mavlink.MAV_STATE_ACTIVE if armed else mavlink.MAV_STATE_STANDBY)


def _get(df: dict[str, Any], name: str, column: str, scale: float = 1.0) -> float:
    m = df.get(name)
    return NAN if m is None or column not in m.get_fieldnames() else float(getattr(m, column)) * scale


def _built_from(name: str, df: dict[str, Any]) -> list[tuple[str, _Built]]:
    """The MAVLink messages a new DataFlash message ``name`` completes (the others' newest values beside it)."""
    built = []

    def add(mavlink_name: str, **fields: float | str) -> None:
        built.append((mavlink_name, _Built(mavlink_name, **fields)))

    if name in ("ATT", "IMU"):
        add("ATTITUDE", roll=math.radians(_get(df, "ATT", "Roll")), pitch=math.radians(_get(df, "ATT", "Pitch")),
            yaw=math.radians(_get(df, "ATT", "Yaw")), rollspeed=_get(df, "IMU", "GyrX"),
            pitchspeed=_get(df, "IMU", "GyrY"), yawspeed=_get(df, "IMU", "GyrZ"))
    if name in ("ATT", "GPS", "CTUN", "XKF1", "BARO", "ARSP") and "ATT" in df:
        climb = -_get(df, "XKF1", "VD") if "XKF1" in df else _get(df, "BARO", "CRt")
        add("VFR_HUD", airspeed=_get(df, "ARSP", "Airspeed"), groundspeed=_get(df, "GPS", "Spd"),
            heading=_get(df, "ATT", "Yaw"), throttle=_get(df, "CTUN", "ThO", 100.0), climb=climb)
    if name in ("POS", "XKF1", "GPS") and "POS" in df:
        if "XKF1" in df:
            vn, ve, vd = (_get(df, "XKF1", c) for c in ("VN", "VE", "VD"))
        else:
            course = math.radians(_get(df, "GPS", "GCrs"))
            speed = _get(df, "GPS", "Spd")
            vn, ve, vd = speed * math.cos(course), speed * math.sin(course), _get(df, "GPS", "VZ")
        add("GLOBAL_POSITION_INT", lat=_get(df, "POS", "Lat", 1e7), lon=_get(df, "POS", "Lng", 1e7),
            alt=_get(df, "POS", "Alt", 1000.0), relative_alt=_get(df, "POS", "RelHomeAlt", 1000.0),
            vx=vn * 100, vy=ve * 100, vz=vd * 100)
    if name == "XKF1":
        add("LOCAL_POSITION_NED", x=_get(df, "XKF1", "PN"), y=_get(df, "XKF1", "PE"), z=_get(df, "XKF1", "PD"))
    if name in ("IMU", "MAG") and "IMU" in df:
        to_mg = 1000.0 / G
        add("SCALED_IMU", xacc=_get(df, "IMU", "AccX", to_mg), yacc=_get(df, "IMU", "AccY", to_mg),
            zacc=_get(df, "IMU", "AccZ", to_mg), xgyro=_get(df, "IMU", "GyrX", 1000.0),
            ygyro=_get(df, "IMU", "GyrY", 1000.0), zgyro=_get(df, "IMU", "GyrZ", 1000.0),
            xmag=_get(df, "MAG", "MagX"), ymag=_get(df, "MAG", "MagY"), zmag=_get(df, "MAG", "MagZ"))
    if name == "BARO":
        add("SCALED_PRESSURE", press_abs=_get(df, "BARO", "Press", 0.01), temperature=_get(df, "BARO", "Temp", 100.0))
    if name == "BAT":
        remaining = _get(df, "BAT", "RemPct")
        add("SYS_STATUS", voltage_battery=_get(df, "BAT", "Volt", 1000.0),
            current_battery=_get(df, "BAT", "Curr", 100.0),
            battery_remaining=-1 if math.isnan(remaining) else remaining)
    if name == "RFND":
        add("RANGEFINDER", distance=_get(df, "RFND", "Dist"), voltage=NAN)
    if name == "MSG":
        add("STATUSTEXT", text=df["MSG"].Message, severity=mavlink.MAV_SEVERITY_INFO)
    return built


# --- recording a live flight ---------------------------------------------------------------------------------

class _TlogFile:
    """A .tlog being written by pymavlink's reader thread and closed by another: writes after close are dropped."""

    def __init__(self, path: Path):
        self._file = path.open("wb")
        self._lock = threading.Lock()
        self.closed = False

    def write(self, data: bytes) -> None:
        with self._lock:
            if not self.closed:
                self._file.write(data)

    def close(self) -> None:
        with self._lock:
            self.closed = True
            self._file.close()


@contextlib.contextmanager
def record_tlog(vehicle: Any, path: str | os.PathLike[str]) -> Iterator[Path]:
    """Write every MAVLink message ``vehicle`` (a :class:`~uav_commands.link.UastVehicle`) receives to ``path``
    while the block runs, as MAVProxy's telemetry log does: each message's bytes after its 8-byte big-endian
    arrival time in microseconds (pymavlink's ``setup_logfile`` format)."""
    path = Path(path)
    master = vehicle._master  # DroneKit's pymavlink connection, whose reader writes mavfile.logfile
    tlog = _TlogFile(path)
    master.logfile = tlog
    try:
        yield path
    finally:
        master.logfile = None
        tlog.close()
