"""The state observer: turns the newest telemetry into one flight-data sample (Contract 1 keys, docs/INTERFACES.md
"Flight data") and watches for crashes and failsafes.

The observer reads its telemetry through :class:`Telemetry`, which a live :class:`~uav_commands.link.UastVehicle`
and a recorded flight (:class:`uav_commands.flightlog.LogTelemetry`) both provide, so that live flights and logs
map to flight data in one place."""

from __future__ import annotations

import math
from typing import Any, Protocol, runtime_checkable

from pymavlink import mavutil

mavlink = mavutil.mavlink

G = 9.80665
"""Standard gravity, m/s^2, for the IMU messages' milli-g."""
IMU_SOURCES = ("SCALED_IMU", "SCALED_IMU2", "RAW_IMU")
"""Where the Accelerometer/Gyroscope/Magnetometer keys come from, in order of preference: SCALED_IMU (IMU 0),
SCALED_IMU2 (IMU 1), RAW_IMU. ArduPilot streams SCALED_IMU only when asked by SET_MESSAGE_INTERVAL; its
RAW_SENSORS stream group (what REQUEST_DATA_STREAM starts) holds RAW_IMU and SCALED_IMU2/3 instead. The
MAVLink spec leaves RAW_IMU in sensor counts; ArduPilot fills it with IMU 0 in SCALED_IMU's units (mG, mrad/s,
mgauss: GCS_MAVLINK::send_raw_imu), so RAW_IMU is read only from an ArduPilot autopilot."""
IMU_STALE_AFTER = 1.0
"""Vehicle seconds after which an IMU message that stopped coming no longer counts as a source."""
IMPACT_DESCENT_RATE = 3.0
"""m/s: descending faster than this at 0.5 m or less above home counts as an impact."""
IMPACT_ALTITUDE = 0.5
CRASH_WORDS = ("crash",)
FAILSAFE_WORDS = ("failsafe",)
INT16_UNKNOWN = -1
UINT16_UNKNOWN = 65535


def wrap_180(angle: float) -> float:
    """Degrees wrapped to [-180, 180)."""
    return (angle + 180.0) % 360.0 - 180.0


@runtime_checkable
class Telemetry(Protocol):
    """The newest MAVLink message of each type, on vehicle time: what :class:`StateObserver` reads."""

    def latest(self, name: str) -> Any:
        """The newest message of type ``name`` (e.g. ``"VFR_HUD"``), or None if none arrived yet."""

    def age(self, name: str) -> float | None:
        """Vehicle seconds since the newest message of type ``name`` arrived, or None if none did."""

    def vehicle_time(self) -> float:
        """Vehicle seconds since boot."""

    @property
    def reboots(self) -> int:
        """Reboots of the vehicle seen so far (its telemetry starts afresh at each)."""

    @property
    def statustext_count(self) -> int:
        """STATUSTEXTs received so far."""

    def statustexts_since(self, count: int) -> list[str]:
        """Texts of the STATUSTEXTs that arrived after the ``count``-th one."""


class StateObserver:
    """Samples the vehicle's telemetry into flight data, on vehicle time.

    :param vehicle: a vehicle from :func:`uav_commands.connect`, or any other :class:`Telemetry` (a recorded
        flight).
    :param period: vehicle seconds between two samples taken by :meth:`uav_commands.commands.CommandSet.execute`.
    """

    def __init__(self, vehicle: Telemetry, period: float = 0.5):
        if not isinstance(vehicle, Telemetry):
            raise TypeError(f"StateObserver needs a vehicle from uav_commands.connect or other Telemetry, got "
                            f"{type(vehicle).__name__}")
        if period <= 0:
            raise ValueError(f"period must be > 0 vehicle seconds, got {period}")
        self.vehicle = vehicle
        self.period = period
        self._previous_heading: tuple[float, float] | None = None  # (vehicle time, VFR_HUD.heading)
        self._statustexts_seen = vehicle.statustext_count
        self._reboots = vehicle.reboots
        self.crashed = False
        self.failsafe = False
        self.reason = ""
        """The STATUSTEXT or telemetry that set :attr:`crashed` or :attr:`failsafe`."""
        self.imu_source: str | None = None
        """The message (one of :data:`IMU_SOURCES`) the newest sample's IMU keys came from, None if none."""

    def vehicle_time(self) -> float:
        """Vehicle seconds since boot (SYSTEM_TIME.time_boot_ms)."""
        return self.vehicle.vehicle_time()

    def reset(self) -> None:
        """Forget crash, failsafe and heading history (a new episode, after the vehicle was reset)."""
        self._previous_heading = None
        self._statustexts_seen = self.vehicle.statustext_count
        self._reboots = self.vehicle.reboots
        self.crashed = self.failsafe = False
        self.reason = ""

    def sample(self) -> dict[str, float]:
        """One sample of flight data now; keys the vehicle did not send are absent. After a reboot of the
        vehicle (a new episode) the crash, failsafe and heading history start afresh."""
        now = self.vehicle.vehicle_time()
        if self.vehicle.reboots != self._reboots:
            self.reset()
        v = self.vehicle
        s: dict[str, float] = {}
        hud = v.latest("VFR_HUD")
        if hud is not None:
            s["UAV.airspeed"] = float(hud.airspeed)
            s["UAV.groundspeed"] = float(hud.groundspeed)
            s["UAV.heading"] = float(hud.heading % 360)
            s["UAV.thrust"] = hud.throttle / 100.0
            s["Barometer.climb_rate"] = float(hud.climb)
            s["Attitude.yaw_rate"] = self._heading_rate(now, float(hud.heading), v.latest("ATTITUDE"))
        gpi = v.latest("GLOBAL_POSITION_INT")
        if gpi is not None:
            s["Location.latitude"] = gpi.lat / 1e7
            s["Location.longitude"] = gpi.lon / 1e7
            s["LocationGlobal.altitude_MSL"] = gpi.alt / 1000.0
            s["LocationGlobalRelative.altitude_AGL"] = gpi.relative_alt / 1000.0
            s["Velocity.vx"], s["Velocity.vy"], s["Velocity.vz"] = gpi.vx / 100.0, gpi.vy / 100.0, gpi.vz / 100.0
        local = v.latest("LOCAL_POSITION_NED")
        if local is not None:
            s["LocationLocal.north"], s["LocationLocal.east"], s["LocationLocal.down"] = local.x, local.y, local.z
        att = v.latest("ATTITUDE")
        if att is not None:
            s["Attitude.roll"] = math.degrees(att.roll)
            s["Attitude.pitch"] = math.degrees(att.pitch)
            s["Attitude.yaw"] = wrap_180(math.degrees(att.yaw))
            s["Attitude.roll_speed"] = math.degrees(att.rollspeed)
            s["Attitude.pitch_speed"] = math.degrees(att.pitchspeed)
            s["Attitude.yaw_speed"] = math.degrees(att.yawspeed)
        self._battery(s)
        self._rangefinder(s)
        self.imu_source = self._imu_source()
        if self.imu_source is not None:
            imu = v.latest(self.imu_source)
            s["Accelerometer.ax"], s["Accelerometer.ay"], s["Accelerometer.az"] = (
                imu.xacc * G / 1000.0, imu.yacc * G / 1000.0, imu.zacc * G / 1000.0)
            s["Gyroscope.gx"], s["Gyroscope.gy"], s["Gyroscope.gz"] = (
                math.degrees(imu.xgyro / 1000.0), math.degrees(imu.ygyro / 1000.0), math.degrees(imu.zgyro / 1000.0))
            s["Magnetometer.mx"], s["Magnetometer.my"], s["Magnetometer.mz"] = (
                imu.xmag / 1000.0, imu.ymag / 1000.0, imu.zmag / 1000.0)
        baro = v.latest("SCALED_PRESSURE")
        if baro is not None:
            s["Barometer.pressure"] = float(baro.press_abs)
            s["Barometer.temperature"] = baro.temperature / 100.0
        self._watch(s)
        return s

    def _imu_source(self) -> str | None:
        """The first of :data:`IMU_SOURCES` that is still coming (RAW_IMU from ArduPilot only)."""
        heartbeat = self.vehicle.latest("HEARTBEAT")
        ardupilot = heartbeat is not None and heartbeat.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
        for name in IMU_SOURCES:
            if name == "RAW_IMU" and not ardupilot:
                continue
            age = self.vehicle.age(name)
            if age is not None and age <= IMU_STALE_AFTER:
                return name
        return None

    def _heading_rate(self, now: float, heading: float, att: Any) -> float:
        """deg/s, clockwise positive: how fast the heading turns. From the autopilot's own body rates (ATTITUDE)
        turned into the earth frame, yaw' = (q sin(roll) + r cos(roll)) / cos(pitch); only without ATTITUDE from
        VFR_HUD.heading since the previous sample, wrapped (whole degrees: differences of rounded headings
        jump by a degree per sample), 0 for the first sample."""
        previous, self._previous_heading = self._previous_heading, (now, heading)
        if att is not None:
            return math.degrees((att.pitchspeed * math.sin(att.roll) + att.yawspeed * math.cos(att.roll))
                                / math.cos(att.pitch))
        if previous is not None and now > previous[0]:
            return wrap_180(heading - previous[1]) / (now - previous[0])
        return 0.0

    def _battery(self, s: dict[str, float]) -> None:
        sys_status = self.vehicle.latest("SYS_STATUS")
        battery = self.vehicle.latest("BATTERY_STATUS")
        if sys_status is not None and sys_status.voltage_battery != UINT16_UNKNOWN:
            s["Battery.voltage"] = sys_status.voltage_battery / 1000.0
        elif battery is not None and battery.voltages[0] != UINT16_UNKNOWN:
            s["Battery.voltage"] = battery.voltages[0] / 1000.0
        if sys_status is not None and sys_status.current_battery != INT16_UNKNOWN:
            s["Battery.current"] = sys_status.current_battery / 100.0
        elif battery is not None and battery.current_battery != INT16_UNKNOWN:
            s["Battery.current"] = battery.current_battery / 100.0
        if sys_status is not None and sys_status.battery_remaining != INT16_UNKNOWN:
            s["Battery.level"] = float(sys_status.battery_remaining)
        elif battery is not None and battery.battery_remaining != INT16_UNKNOWN:
            s["Battery.level"] = float(battery.battery_remaining)

    def _rangefinder(self, s: dict[str, float]) -> None:
        rangefinder = self.vehicle.latest("RANGEFINDER")
        distance_sensor = self.vehicle.latest("DISTANCE_SENSOR")
        if rangefinder is not None:
            s["RangeFinder.distance"] = float(rangefinder.distance)
            s["RangeFinder.voltage"] = float(rangefinder.voltage)
        elif distance_sensor is not None:
            s["RangeFinder.distance"] = distance_sensor.current_distance / 100.0

    def _watch(self, s: dict[str, float]) -> None:
        """Crash: a STATUSTEXT saying so, or an impact (fast descent at the ground). Failsafe: a STATUSTEXT
        saying so, or HEARTBEAT.system_status CRITICAL/EMERGENCY."""
        for text in self.vehicle.statustexts_since(self._statustexts_seen):
            lowered = text.lower()
            if any(w in lowered for w in CRASH_WORDS):
                self.crashed, self.reason = True, text
            elif any(w in lowered for w in FAILSAFE_WORDS):
                self.failsafe, self.reason = True, text
        self._statustexts_seen = self.vehicle.statustext_count
        if (s.get("LocationGlobalRelative.altitude_AGL", math.inf) <= IMPACT_ALTITUDE
                and s.get("Velocity.vz", 0.0) > IMPACT_DESCENT_RATE):
            self.crashed = True
            self.reason = (f"impact: descending at {s['Velocity.vz']:.1f} m/s at "
                           f"{s['LocationGlobalRelative.altitude_AGL']:.2f} m above home")
        heartbeat = self.vehicle.latest("HEARTBEAT")
        if heartbeat is not None and heartbeat.system_status in (mavlink.MAV_STATE_CRITICAL, mavlink.MAV_STATE_EMERGENCY):
            if not self.failsafe:
                state = mavlink.enums["MAV_STATE"][heartbeat.system_status].name
                self.reason = f"HEARTBEAT.system_status {state}"
            self.failsafe = True
