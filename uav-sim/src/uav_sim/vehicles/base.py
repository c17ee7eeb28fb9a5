"""The interface between the server and a vehicle, and what every vehicle does alike.

The server (``uav_sim/server.py``) builds MAVLink messages from a vehicle's state (``t``, ``air``, ``battery``,
``est_pos()``, ``airspeed()``, ...), routes commands to it (``arm``, ``set_mode``, ``command``, ``guided_*``) and
broadcasts what it says (``texts``). A vehicle class names its firmware, MAV_TYPE, modes, parameters and faults.
"""
from __future__ import annotations

import math
import random

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from uav_sim.maths import clamp
from uav_sim.params import ParamStore
from uav_sim.world import Home, Wind, lat_lon_of, ne_of

SEVERITY_INFO = mavlink.MAV_SEVERITY_INFO
SEVERITY_DEBUG = mavlink.MAV_SEVERITY_DEBUG
SEVERITY_NOTICE = mavlink.MAV_SEVERITY_NOTICE
SEVERITY_WARNING = mavlink.MAV_SEVERITY_WARNING
SEVERITY_CRITICAL = mavlink.MAV_SEVERITY_CRITICAL
SEVERITY_EMERGENCY = mavlink.MAV_SEVERITY_EMERGENCY
FORCE_ARM_MAGIC = 2989.0  # MAV_CMD_COMPONENT_ARM_DISARM param2 that skips the arming checks
FORCE_DISARM_MAGIC = 21196.0  # param2 that disarms in flight
RC_CHANNELS = 8
S = mavlink
COMMON_SENSORS = (S.MAV_SYS_STATUS_SENSOR_3D_GYRO | S.MAV_SYS_STATUS_SENSOR_3D_ACCEL | S.MAV_SYS_STATUS_SENSOR_3D_MAG
                  | S.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | S.MAV_SYS_STATUS_SENSOR_GPS
                  | S.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | S.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
                  | S.MAV_SYS_STATUS_SENSOR_YAW_POSITION | S.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
                  | S.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | S.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
                  | S.MAV_SYS_STATUS_SENSOR_BATTERY | S.MAV_SYS_STATUS_AHRS)
"""SYS_STATUS sensors every simulated vehicle has."""


def rc_stick(pwm: float, dead_zone: float = 20.0) -> float:
    """-1..1 from a 1000..2000 PWM stick, with a dead zone around 1500."""
    v = pwm - 1500.0
    if abs(v) <= dead_zone:
        return 0.0
    return clamp((v - math.copysign(dead_zone, v)) / (500.0 - dead_zone), -1.0, 1.0)


class Vehicle:
    FIRMWARE = ""  # "ArduCopter": the banner's and the version's firmware name
    VERSION = (0, 0, 0)  # the release the vehicle answers as (the SITL it is checked against)
    FRAME = ""  # the banner's "Frame:" line
    MAV_TYPE = mavlink.MAV_TYPE_GENERIC
    SENSORS = 0  # SYS_STATUS sensor bits present and enabled
    FAULTS: tuple = ()
    MODE_NAMES: dict[int, str] = {}
    GPS_FIX_AFTER = 1.0  # s of vehicle time before the GPS reports a 3D fix
    POSITION_READY_AFTER = 4.0  # s before the EKF has an absolute position
    glitch_n = 0.0  # m, north error of the position estimate (the copter's GPS_GLITCH fault)
    battery_monitored = True  # the vehicle reports its battery (SYS_STATUS, BATTERY_STATUS)

    @staticmethod
    def default_params() -> ParamStore:
        raise NotImplementedError

    def __init__(self, home: Home, params: ParamStore | None) -> None:
        self.params = params or self.default_params()
        self.home0 = home
        self.texts: list[tuple[int, str]] = []  # STATUSTEXT (severity, text) for the server to send
        self.mission: list = []  # uploaded items, kept across reboots

    def _reboot_world(self) -> None:
        """What every reboot restarts: the RNG from SIM_SEED, the wind, home, time zero, the transmitter with
        its sticks centred and its throttle at the bottom, no overrides, no ground station seen."""
        self.rng = random.Random(int(self.params["SIM_SEED"]))
        self.wind = Wind(self.rng)
        self.home = Home(self.home0.lat, self.home0.lon, self.home0.alt, self.home0.heading)
        self.t = 0.0
        self.steps = 0
        self.rc = [1500] * RC_CHANNELS
        self.rc[2] = 1000
        self.rc_override = [0] * RC_CHANNELS
        self.rc_override_t = [0.0] * RC_CHANNELS
        self.wind_vec = (0.0, 0.0, 0.0)
        self.home_sent = False
        self.gcs_seen_t = None  # vehicle s of the last HEARTBEAT from the ground station

    def say(self, severity: int, text: str) -> None:
        self.texts.append((severity, text))

    def arming_failure(self, force: bool = False) -> str | None:
        """Why the vehicle may not arm now (ArduPilot's wording), None if it may."""
        raise NotImplementedError

    def arm(self, force: bool = False) -> bool:
        """MAV_CMD_COMPONENT_ARM_DISARM 1: refused, and said, when an arming check fails."""
        if self.armed:
            return True
        failure = self.arming_failure(force)
        if failure is not None:
            # ArduPilot prefixes checks run by an arming request "Arm:", its periodic report "PreArm:"
            self.say(SEVERITY_CRITICAL, "Arm: " + failure)
            return False
        self.armed = True
        self._armed()
        return True

    def _armed(self) -> None:
        """What the vehicle starts afresh as it arms, and what it says."""
        raise NotImplementedError

    def disarm(self, force: bool = False, checks: bool = True) -> bool:
        """MAV_CMD_COMPONENT_ARM_DISARM 0: refused while the vehicle may not disarm, unless forced or unchecked."""
        if not self.armed:
            return True
        if checks and not force and not self._may_disarm():
            return False
        self.armed = False
        self._disarmed()
        return True

    def _may_disarm(self) -> bool:
        raise NotImplementedError

    def _disarmed(self) -> None:
        """What the vehicle says, and forgets, as it disarms."""
        raise NotImplementedError

    @property
    def gps_fix(self) -> bool:
        """The GPS reports a 3D fix (GPS_FIX_AFTER s after boot)."""
        return self.t >= self.GPS_FIX_AFTER

    @property
    def position_ok(self) -> bool:
        """The EKF has an absolute position (POSITION_READY_AFTER s after boot)."""
        return self.t >= self.POSITION_READY_AFTER

    def lat_lon(self, n: float, e: float) -> tuple[float, float]:
        return lat_lon_of(self.home, n, e)

    def ne_of(self, lat: float, lon: float) -> tuple[float, float]:
        return ne_of(self.home, lat, lon)

    def rc_in(self, ch: int) -> float:
        """Channel ch (1-based) PWM: a live override wins over the simulated transmitter."""
        i = ch - 1
        if self.rc_override[i] and self.t - self.rc_override_t[i] <= self.params.values["RC_OVERRIDE_TIME"]:
            return self.rc_override[i]
        return self.rc[i]

    def set_home(self, lat: float, lon: float, alt: float) -> None:
        n, e = self.ne_of(lat, lon)
        # keep the vehicle where it is: the local frame follows home
        self.air.pn -= n
        self.air.pe -= e
        self.air.pd += alt - self.home.alt
        self.home = Home(lat, lon, alt, self.home.heading)
        self.home_sent = False

    def airspeed(self) -> float:
        """m/s, VFR_HUD.airspeed: the speed through the air (wind_vec is the wind at the vehicle)."""
        a = self.air
        wn, we, _ = self.wind_vec
        return math.hypot(a.vn - wn, a.ve - we)

    def gcs_heartbeat(self) -> None:
        """A HEARTBEAT from the ground station (system 255, ArduPilot's SYSID_MYGCS) arrived now."""
        self.gcs_seen_t = self.t

    def rangefinder(self) -> float | None:
        """m, the downward rangefinder's reading, or None without one."""
        return None
