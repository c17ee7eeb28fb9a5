"""The simulated ArduCopter firmware: flight modes, arming, land and crash detection, failsafes, sensors, faults.

``Copter.step()`` advances vehicle time by one physics step. Commands (``arm``, ``set_mode``, ...) act at the
current vehicle time and return ArduPilot's answer; STATUSTEXT lines go to ``self.texts`` for the link layer.
"""
from __future__ import annotations

from math import acos, degrees, hypot, radians

# compiled: the C library's functions (and M_PI, which is math.pi), called as CPython's math module calls them;
# interpreted: that module's
from cython.cimports.libc.math import atan2, cos, pi, sin, sqrt
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from uav_sim.maths import clamp, sqrt_controller, wrap_pi
from uav_sim.params import ParamStore
from uav_sim.vehicles.base import (COMMON_SENSORS, SEVERITY_CRITICAL, SEVERITY_EMERGENCY, SEVERITY_INFO,
                                   SEVERITY_WARNING, Vehicle, rc_stick)
from uav_sim.vehicles.copter.control import CM, AttitudeController, Gains, PositionController, accel_to_lean
from uav_sim.vehicles.copter.faults import BY_NAME as FAULTS, FAULTS as FAULT_LIST, DeepFaults
from uav_sim.vehicles.copter.params import copter_params
from uav_sim.vehicles.copter.physics import CURRENT_AVIONICS, Airframe, battery_current
from uav_sim.world import DT, GRAVITY, Battery, Home

S = mavlink
PREARM_REPORT_PERIOD = 30.0  # s between "PreArm:" reports while disarmed and not armable (PREARM_DISPLAY_PERIOD)
ATTITUDE_READY_AFTER = 2.0  # s before the EKF attitude is good (arming in any mode allowed)
LAND_DETECT_SECONDS = 1.0  # LAND_DETECTOR_TRIGGER_SEC
# the crash check of ArduCopter 4.5.6 (ArduCopter/crash_check.cpp)
CRASH_ANGLE_DEG = 30.0  # CRASH_CHECK_ANGLE_DEVIATION_DEG: attitude error beyond which control is lost
CRASH_ANGLE_MIN_DEG = 15.0  # CRASH_CHECK_ANGLE_MIN_DEG: lean the vehicle must exceed
CRASH_SPEED_MAX = 10.0  # m/s, CRASH_CHECK_SPEED_MAX: a vehicle moving faster is not crashed
CRASH_ACCEL_MAX = 3.0  # m/s/s, CRASH_CHECK_ACCEL_MAX: a vehicle accelerating harder is not crashed
CRASH_SECONDS = 2.0  # CRASH_CHECK_TRIGGER_SEC
LAND_ACCEL_LPF_HZ = 1.0  # LAND_DETECTOR_ACCEL_LPF_CUTOFF, of the earth-frame acceleration the crash check reads
LAND_ACCEL_ALPHA = DT / (DT + 1.0 / (2.0 * pi * LAND_ACCEL_LPF_HZ))  # ArduPilot's LowPassFilter
FLIP_RATE = radians(400.0)  # FLIP_ROTATION_RATE
FLIP_TIMEOUT = 2.5  # s
YAW_ACCEL = radians(90.0)  # rad/s/s, heading acceleration of autonomous yaw
YAW_SLEW_DEFAULT_DEGS = 60.0  # deg/s of CONDITION_YAW without a rate

MODE_NUMBERS = dict(mavlink.enums["COPTER_MODE"].items())
STABILIZE, ALT_HOLD, AUTO, GUIDED, LOITER, RTL, CIRCLE, LAND, DRIFT, FLIP, POSHOLD, BRAKE = (
    0, 2, 3, 4, 5, 6, 7, 9, 11, 14, 16, 17)
MODE_NAMES = {STABILIZE: "STABILIZE", ALT_HOLD: "ALT_HOLD", AUTO: "AUTO", GUIDED: "GUIDED", LOITER: "LOITER",
              RTL: "RTL", CIRCLE: "CIRCLE", LAND: "LAND", DRIFT: "DRIFT", FLIP: "FLIP", POSHOLD: "POSHOLD",
              BRAKE: "BRAKE"}
REQUIRES_GPS = {AUTO, GUIDED, LOITER, RTL, CIRCLE, DRIFT, POSHOLD, BRAKE}
GUIDED_FLAG_MODES = {AUTO, RTL, LOITER, GUIDED, CIRCLE, POSHOLD, BRAKE}  # HEARTBEAT MAV_MODE_FLAG_GUIDED_ENABLED
MANUAL_THROTTLE = {STABILIZE, DRIFT}
SPEED_CHANGE_MODES = {AUTO, GUIDED, RTL}  # the modes that take DO_CHANGE_SPEED (Mode::set_speed_xy overridden)
ARMABLE = {STABILIZE, ALT_HOLD, GUIDED, LOITER, DRIFT, POSHOLD}
ALLOWS_FLIP = {STABILIZE, ALT_HOLD}
SENSORS = COMMON_SENSORS | S.MAV_SYS_STATUS_SENSOR_LASER_POSITION  # the rangefinder
ACCEPTED, FAILED = S.MAV_RESULT_ACCEPTED, S.MAV_RESULT_FAILED


class Copter(Vehicle):
    FIRMWARE = "ArduCopter"
    VERSION = (4, 5, 6)
    FRAME = "QUAD/X"
    MAV_TYPE = S.MAV_TYPE_QUADROTOR
    SENSORS = SENSORS
    FAULTS = FAULT_LIST
    MODE_NAMES = MODE_NAMES

    default_params = staticmethod(copter_params)

    def __init__(self, home: Home, params: ParamStore | None = None) -> None:
        super().__init__(home, params)
        self.gains = Gains()
        self.att = AttitudeController(self.gains)
        self.pos = PositionController(self.gains)
        self.air = Airframe()
        self.battery = Battery(CURRENT_AVIONICS)
        self.deep = DeepFaults()
        self.reboot()

    # ---------------------------------------------------------------------------------------------------
    def reboot(self) -> None:
        """Vehicle back at home, disarmed, time zero, RNG from SIM_SEED (parameters kept)."""
        self._reboot_world()
        self.air.reset(radians(self.home.heading))
        self.att.reset(radians(self.home.heading))
        self.battery.reset(self.params.values["SIM_BATT_CAP_AH"], self.params.values["SIM_BATT_VOLTAGE"])
        self.armed = False
        self.mode = STABILIZE
        self.land_complete = True
        self.land_timer = 0.0
        self.crash_timer = 0.0
        self.disarm_timer = 0.0
        self.crashed = False
        self.failsafe_battery = 0  # 0 none, 1 low, 2 critical
        self.failsafe_gcs = False
        self.gcs_seen_t = None
        self.batt_low_since = None
        self.rc = [1500] * 8
        self.rc[2] = 1000
        self.rc_override = [0] * 8
        self.rc_override_t = [0.0] * 8
        self.guided = "hold"  # hold | pos | vel | att | takeoff
        self.guided_t = 0.0
        self.target = (0.0, 0.0, 0.0)  # GUIDED position target n, e, alt or velocity n, e, d
        self.att_target = (0.0, 0.0, 0.0, 0.5)
        self.auto_yaw = "hold"  # hold | fixed | rate | travel
        self.yaw_fixed = 0.0
        self.yaw_slew = 0.0
        self.yaw_rate_cmd = 0.0
        self.takeoff_goal = 0.0
        self.takeoff_final = 0.0
        self.rtl_stage = ""
        self.rtl_stage_t = 0.0
        self.circle_center = (0.0, 0.0)
        self.circle_angle = 0.0
        self.circle_rate = 0.0
        self.flip_prev = STABILIZE
        self.flip_angle = 0.0
        self.flip_t = 0.0
        self.rf_stuck_reading = None
        self.glitch_n = 0.0
        self.deep.reset()
        self.throttle_out = 0.0
        self.acc_up = 0.0
        self.accel_ef = (0.0, 0.0, 0.0)  # m/s/s NED, 1 Hz low-passed acceleration less gravity (land_accel_ef_filter)
        self.on_params_changed()

    def on_params_changed(self) -> None:
        self.gains.load(self.params)
        p = self.params.values
        self.fault = {name: p[f.param] >= 0.5 for name, f in FAULTS.items()}
        self.deep.switch(self.fault)
        self.air.motor_health[0] = 0.55 if self.fault["MOTOR_WEAK"] else 1.0
        cap = p["SIM_BATT_CAP_AH"]
        self.battery.capacity_ah = cap * 0.15 if self.fault["BATT_CLIFF"] else cap
        if not self.fault["RNGFND_STUCK"]:
            self.rf_stuck_reading = None
        elif self.rf_stuck_reading is None:
            # stuck at what it read as the fault was switched on, not at whichever instant a client first asked
            self.rangefinder()
        self.wp_speed = p["WPNAV_SPEED"] * CM
        self.speed_up = p["WPNAV_SPEED_UP"] * CM
        self.speed_dn = p["WPNAV_SPEED_DN"] * CM

    # -- estimates -------------------------------------------------------------------------------------
    def est_pos(self) -> tuple[float, float, float]:
        """EKF position: north, east (m from home) and altitude above home (m)."""
        a = self.air
        return a.pn + self.glitch_n, a.pe, -a.pd

    def rangefinder(self) -> float:
        """Rangefinder reading in m (faults applied), clipped to its range."""
        p = self.params.values
        roll, pitch, _ = self.air.euler()
        tilt = max(cos(roll) * cos(pitch), 0.1)
        d = max(0.0, -self.air.pd) / tilt + 0.1  # sensor 10 cm above the ground contact
        if self.fault["RNGFND_LIE"]:
            d = 0.5 * d + 3.0
        if self.deep.on:
            d = self.deep.rangefinder(d)
        if self.fault["RNGFND_STUCK"]:
            if self.rf_stuck_reading is None:
                self.rf_stuck_reading = d
            d = self.rf_stuck_reading
        return clamp(d, p["RNGFND1_MIN_CM"] * CM, p["RNGFND1_MAX_CM"] * CM)

    # -- commands --------------------------------------------------------------------------------------
    def arming_failure(self, force: bool = False) -> str | None:
        """Why arming is refused now (ArduCopter's check text, without its "Arm: "/"PreArm: " prefix)."""
        p = self.params.values
        if p["FRAME_CLASS"] != 1 or p["FRAME_TYPE"] != 1:
            return "Check firmware or FRAME_CLASS"  # AP_Arming_Copter: the motors of no other frame exist here
        if self.t < ATTITUDE_READY_AFTER:
            return "EKF attitude is bad"
        if not force and p["ARMING_CHECK"] != 0:
            if self.mode in REQUIRES_GPS and not self.gps_fix:
                return "GPS 1: Bad fix"
            if self.failsafe_battery:
                return "Battery 1 failsafe"
            if p["BATT_ARM_VOLT"] > 0 and self.battery.voltage < p["BATT_ARM_VOLT"]:
                return "Battery 1 below minimum arming voltage"
        if self.mode in REQUIRES_GPS and not self.position_ok:
            return "Need Position Estimate"
        if self.mode not in ARMABLE:
            return f"{MODE_NAMES[self.mode]} mode not armable"
        if self.crashed and not force:
            return "Vehicle tipped over"
        return None

    def _armed(self) -> None:
        self.land_complete = True
        self.disarm_timer = 0.0
        self.att.reset(self.air.euler()[2])
        self._reset_nav()
        self.say(SEVERITY_INFO, "Arming motors")

    def _may_disarm(self) -> bool:
        return self.land_complete

    def _disarmed(self) -> None:
        self.say(SEVERITY_INFO, "Disarming motors")

    def set_mode(self, mode: int) -> bool:
        if mode == self.mode:
            return True
        name = MODE_NAMES.get(mode)
        if name is None:
            self.say(SEVERITY_WARNING, f"No such mode {mode}")
            return False
        ignore_checks = not self.armed
        if not ignore_checks and mode in REQUIRES_GPS and not self.position_ok:
            self.say(SEVERITY_WARNING, f"Mode change to {name} failed: requires position")
            return False
        if mode == FLIP and (self.mode not in ALLOWS_FLIP or not self.armed or self.land_complete):
            self.say(SEVERITY_WARNING, f"Mode change to {name} failed: init failed")
            return False
        if mode == AUTO and self.armed:
            # missions are stored but not flown: ArduCopter's answer on the ground with no take-off item
            self.say(SEVERITY_CRITICAL, "Auto: Missing Takeoff Cmd")
            self.say(SEVERITY_WARNING, f"Mode change to {name} failed: init failed")
            return False
        self.flip_prev = self.mode
        self.mode = mode
        self._enter_mode()
        if mode == LAND and self.armed and self.land_complete:
            self.disarm(checks=False)  # LAND on the ground disarms at once, as ModeLand does
        return True

    def takeoff(self, alt: float) -> bool:
        """MAV_CMD_NAV_TAKEOFF: GUIDED, armed and landed only (ArduCopter answers FAILED otherwise)."""
        if self.mode != GUIDED or not self.armed or not self.land_complete or alt <= 0:
            return False
        self.takeoff_final = alt
        goal = alt + max(4.0, 0.4 * alt) if self.fault["TAKEOFF_OVERSHOOT"] else alt
        self.takeoff_goal = goal
        self.guided = "takeoff"
        n, e, a = self.est_pos()
        self.target = (n, e, alt)
        self.land_complete = False
        self.pos.reset_xy(n, e, 0.0, 0.0)
        self.pos.reset_z(a, 0.0)
        return True

    def guided_position(self, n: float, e: float, alt: float, yaw: float | None = None) -> bool:
        if self.mode != GUIDED:
            return False
        self.guided, self.target, self.guided_t = "pos", (n, e, alt), self.t
        self._set_yaw_mode(yaw, None, travel=True)
        return True

    def guided_velocity(self, vn: float, ve: float, vd: float, yaw: float | None = None,
                        yaw_rate: float | None = None) -> bool:
        if self.mode != GUIDED:
            return False
        if self.guided != "vel":
            self._reset_nav_xy_from_state()
        self.guided, self.target, self.guided_t = "vel", (vn, ve, vd), self.t
        self._set_yaw_mode(yaw, yaw_rate, travel=False)
        return True

    def guided_attitude(self, roll: float, pitch: float, yaw: float, thrust: float) -> bool:
        if self.mode != GUIDED:
            return False
        self.guided, self.att_target, self.guided_t = "att", (roll, pitch, yaw, thrust), self.t
        return True

    def condition_yaw(self, angle_deg: float, rate_degs: float, direction: float, relative: bool) -> bool:
        if not 0.0 <= angle_deg <= 360.0:
            return False
        yaw = self.att.yaw_target
        if relative:
            sign = -1.0 if direction < 0 else 1.0
            target = yaw + sign * radians(angle_deg)
        else:
            target = radians(angle_deg)
            if direction != 0:
                delta = wrap_pi(target - yaw)
                if direction > 0 and delta < 0:
                    delta += 2 * pi
                if direction < 0 and delta > 0:
                    delta -= 2 * pi
                target = yaw + delta
        self.auto_yaw = "fixed"
        self.yaw_fixed = target if relative or direction != 0 else yaw + wrap_pi(target - yaw)
        self.yaw_slew = radians(rate_degs if rate_degs > 0 else YAW_SLEW_DEFAULT_DEGS)
        return True

    def change_speed(self, speed_type: int, speed: float) -> bool:
        # GCS_MAVLINK_Copter::handle_MAV_CMD_DO_CHANGE_SPEED: only the modes that override Mode::set_speed_xy/
        # up/down (AUTO, GUIDED, RTL) take it; any other mode FAILs it and keeps its speeds
        if speed <= 0 or self.mode not in SPEED_CHANGE_MODES:
            return False
        if speed_type in (0, 1):
            self.wp_speed = speed
        elif speed_type == 2:
            self.speed_up = speed
        elif speed_type == 3:
            self.speed_dn = speed
        else:
            return False
        return True

    # -- the server's interface ------------------------------------------------------------------------
    def heartbeat(self) -> tuple[int, int, int]:
        """HEARTBEAT base_mode, custom_mode and system_status."""
        # as GCS_MAVLINK_Copter::base_mode(): a copter always reports manual input and stabilisation
        base = (S.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | S.MAV_MODE_FLAG_STABILIZE_ENABLED
                | S.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED)
        if self.mode in GUIDED_FLAG_MODES:
            base |= S.MAV_MODE_FLAG_GUIDED_ENABLED
        if self.armed:
            base |= S.MAV_MODE_FLAG_SAFETY_ARMED
        # as GCS_MAVLINK_Copter::vehicle_system_status(): landed is standby, armed or not
        if self.failsafe_battery:
            state = S.MAV_STATE_CRITICAL
        elif self.land_complete:
            state = S.MAV_STATE_STANDBY
        else:
            state = S.MAV_STATE_ACTIVE
        return base, self.mode, state

    def command(self, cmd: int, p: tuple, frame: int | None) -> int | None:
        """The MAV_RESULT of a vehicle command (COMMAND_LONG/INT parameters p), None if not one of them."""
        if cmd == S.MAV_CMD_NAV_TAKEOFF:
            return ACCEPTED if self.takeoff(p[6]) else FAILED
        if cmd == S.MAV_CMD_NAV_LAND:
            return ACCEPTED if self.set_mode(LAND) else FAILED
        if cmd == S.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return ACCEPTED if self.set_mode(RTL) else FAILED
        if cmd == S.MAV_CMD_NAV_LOITER_UNLIM:
            return ACCEPTED if self.set_mode(LOITER) else FAILED
        if cmd == S.MAV_CMD_CONDITION_YAW:
            return ACCEPTED if self.condition_yaw(p[0], p[1], p[2], p[3] != 0) else FAILED
        if cmd == S.MAV_CMD_DO_CHANGE_SPEED:
            return ACCEPTED if self.change_speed(int(p[0]), p[1]) else FAILED
        if cmd == S.MAV_CMD_DO_REPOSITION:
            if self.mode != GUIDED:
                return FAILED
            n, e = self.ne_of(p[4] * 1e-7, p[5] * 1e-7) if frame is not None else self.ne_of(p[4], p[5])
            alt = p[6] - self.home.alt if frame == S.MAV_FRAME_GLOBAL_INT else p[6]
            return ACCEPTED if self.guided_position(n, e, alt) else FAILED
        return None

    @property
    def battery_monitored(self) -> bool:
        """BATT_MONITOR is not 0: the copter reports its battery."""
        return self.params.values["BATT_MONITOR"] != 0

    @property
    def yaw_target(self) -> float:
        """rad, the heading the attitude controller holds (SET_ATTITUDE_TARGET without an attitude keeps it)."""
        return self.att.yaw_target

    def servo_pwm(self) -> list[int]:
        """SERVO_OUTPUT_RAW channels 1-8."""
        return [int(1000 + 1000 * m) if self.armed else 1000 for m in self.air.motor] + [0] * 4

    # -- mode machinery --------------------------------------------------------------------------------
    def _set_yaw_mode(self, yaw: float | None, yaw_rate: float | None, travel: bool) -> None:
        if yaw is not None:
            self.auto_yaw, self.yaw_fixed = "fixed", self.att.yaw_target + wrap_pi(yaw - self.att.yaw_target)
            self.yaw_slew = radians(self.params.values["ATC_SLEW_YAW"] * 0.01)
        elif yaw_rate is not None:
            self.auto_yaw, self.yaw_rate_cmd = "rate", yaw_rate
        elif travel:
            self.auto_yaw = "travel"
        elif self.auto_yaw == "rate":
            self.auto_yaw = "hold"

    def _reset_nav_xy_from_state(self) -> None:
        n, e, _ = self.est_pos()
        self.pos.reset_xy(n, e, self.air.vn, self.air.ve)

    def _reset_nav(self) -> None:
        n, e, a = self.est_pos()
        self.pos.reset_xy(n, e, self.air.vn, self.air.ve)
        self.pos.reset_z(a, -self.air.vd)
        self.pos.acc_i = 0.0 if self.land_complete else self.pos.acc_i
        self.guided = "hold"
        self.auto_yaw = "hold"
        self.att.yaw_target = self.air.euler()[2]

    def _enter_mode(self) -> None:
        n, e, a = self.est_pos()
        keep_i = self.pos.acc_i
        self._reset_nav()
        if not self.land_complete and self.mode not in MANUAL_THROTTLE:
            if self.throttle_out > 0.0:
                keep_i = self.throttle_out - self.gains.hover
            self.pos.acc_i = keep_i
        p = self.params.values
        if self.mode == RTL:
            self.rtl_stage, self.rtl_stage_t = "climb", self.t
            self.rtl_alt = max(a + p["RTL_CLIMB_MIN"] * CM, p["RTL_ALT"] * CM if p["RTL_ALT"] > 0 else a)
        elif self.mode == CIRCLE:
            radius = p["CIRCLE_RADIUS"] * CM
            yaw = self.air.euler()[2]
            self.circle_center = (n + radius * cos(yaw), e + radius * sin(yaw))
            self.circle_angle = atan2(e - self.circle_center[1], n - self.circle_center[0])
            self.circle_rate = 0.0
        elif self.mode == FLIP:
            self.flip_angle, self.flip_t = 0.0, self.t
        elif self.mode == BRAKE:
            self.pos.reset_xy(n, e, self.air.vn, self.air.ve)

    # -- the main loop ---------------------------------------------------------------------------------
    def step(self) -> None:
        a = self.air
        self.t = (self.steps + 1) * DT
        self.steps += 1
        self._update_glitch()
        if self.deep.on:
            self.deep.update(self)
        roll, pitch, yaw = a.euler()
        if self.armed:
            motors = self._run_mode(roll, pitch, yaw)
        else:
            motors = self.att.idle(0.0)
            self.throttle_out = 0.0
        p = self.params.values
        self.wind_vec = wind_n, wind_e, wind_d = self.wind.update(self.t, p["SIM_WIND_SPD"], p["SIM_WIND_DIR"],
                                                                  p["SIM_WIND_TURB"], self.fault["GUST"])
        a.step(motors, wind_n, wind_e, wind_d)
        world_fd = a.r20 * a.fx + a.r21 * a.fy + a.r22 * a.fz
        self.acc_up = -(world_fd + GRAVITY)
        fn, fe, fd = self.accel_ef
        k = LAND_ACCEL_ALPHA
        self.accel_ef = (fn + k * (a.r00 * a.fx + a.r01 * a.fy + a.r02 * a.fz - fn),
                         fe + k * (a.r10 * a.fx + a.r11 * a.fy + a.r12 * a.fz - fe),
                         fd + k * (world_fd + GRAVITY - fd))
        self.battery.step(battery_current(a.total_motor_output()), DT)
        if self.deep.on:
            self.battery.voltage = self.deep.voltage(self)
        if self.gcs_seen_t is not None:
            self._gcs_failsafe()
        if self.armed:
            self._land_detector()
            self._crash_check(roll, pitch)
            self._auto_disarm()
            self._battery_failsafe()
        elif self.steps % round(PREARM_REPORT_PERIOD / DT) == 0:
            failure = self.arming_failure()
            if failure is not None:
                self.say(SEVERITY_CRITICAL, "PreArm: " + failure)

    def _update_glitch(self) -> None:
        # The first glitch 10 s after boot, while a flight is still taking off: later glitches the position
        # controller flies back from at up to LOIT_SPEED, which the hold states' groundspeed bounds allow.
        if not self.fault["GPS_GLITCH"] or self.t < 10.0:
            self.glitch_n = 0.0
            return
        phase = (self.t - 10.0) % 20.0
        self.glitch_n = 25.0 * min(1.0, phase / 0.5) if phase < 5.0 else 0.0

    def _throttle_stick(self) -> float:
        return clamp((self.rc_in(3) - 1000.0) / 1000.0, 0.0, 1.0)

    def _pilot_speeds(self) -> tuple[float, float]:
        """The pilot's climb and descent limits, m/s (PILOT_SPEED_DN 0: PILOT_SPEED_UP)."""
        p = self.params.values
        return p["PILOT_SPEED_UP"] * CM, (p["PILOT_SPEED_DN"] or p["PILOT_SPEED_UP"]) * CM

    def _pilot_climb(self, up: float, dn: float) -> float:
        """ALT_HOLD/LOITER/POSHOLD/CIRCLE climb rate from the throttle stick, m/s, within the pilot's limits
        (``_pilot_speeds``, which the caller passes on to the altitude controller too)."""
        dz = self.params.values["THR_DZ"]
        v = self.rc_in(3) - 1500.0
        if abs(v) <= dz:
            return 0.0
        return up * clamp((v - dz) / (500.0 - dz), 0.0, 1.0) if v > 0 else -dn * clamp((-v - dz) / (500.0 - dz), 0.0, 1.0)

    def _pilot_yaw_rate(self) -> float:
        return rc_stick(self.rc_in(4)) * radians(self.params.values["PILOT_Y_RATE"])

    def _manual_throttle(self) -> float:
        t = self._throttle_stick()
        h = self.gains.hover
        return t / 0.5 * h if t < 0.5 else h + (t - 0.5) / 0.5 * (1.0 - h)

    def _run_mode(self, roll: float, pitch: float, yaw: float) -> list[float]:
        a, g, pc = self.air, self.gains, self.pos
        n, e, alt = self.est_pos()
        vn, ve, climb = a.vn, a.ve, -a.vd
        mode = self.mode
        yaw_rate = 0.0
        yaw_hold = True
        roll_t = pitch_t = 0.0
        throttle = None  # None = from the altitude controller
        flying = not self.land_complete
        accel = self.params.values["WPNAV_ACCEL"] * CM
        accel_z = self.params.values["WPNAV_ACCEL_Z"] * CM
        if mode in MANUAL_THROTTLE:
            lim = g.angle_max
            roll_t = rc_stick(self.rc_in(1)) * lim
            pitch_t = rc_stick(self.rc_in(2)) * lim
            yaw_rate = self._pilot_yaw_rate()
            throttle = self._manual_throttle()
            if mode == DRIFT:
                # coordinated turn: roll stick yaws, speed decays with the velocity damping
                yaw_rate += roll_t * 2.0
                roll_t, pitch_t = accel_to_lean(-0.4 * vn, -0.4 * ve, yaw)
                pitch_t += rc_stick(self.rc_in(2)) * lim
            if self.land_complete:
                if throttle > 0.6 * g.hover:
                    self.land_complete = False
                else:
                    return self.att.idle(g.spin_arm)
        elif mode == ALT_HOLD:
            lim = g.angle_max
            roll_t = rc_stick(self.rc_in(1)) * lim
            pitch_t = rc_stick(self.rc_in(2)) * lim
            yaw_rate = self._pilot_yaw_rate()
            flying = self._pilot_z(alt, climb)
        elif mode in (LOITER, POSHOLD):
            speed = self.params.values["LOIT_SPEED"] * CM
            fwd = -rc_stick(self.rc_in(2)) * speed
            right = rc_stick(self.rc_in(1)) * speed
            cy, sy = cos(yaw), sin(yaw)
            pc.shape_xy_vel(fwd * cy - right * sy, fwd * sy + right * cy, self.params.values["LOIT_BRK_ACCEL"] * CM * 2)
            roll_t, pitch_t = pc.lean_angles(n, e, vn, ve, yaw, flying)
            yaw_rate = self._pilot_yaw_rate()
            flying = self._pilot_z(alt, climb)
            if mode == POSHOLD and self.fault["POSHOLD_ROLL_OSC"] and flying:
                roll_t += radians(15.0) * sin(2.0 * pi * 0.8 * self.t)
        elif mode == GUIDED:
            roll_t, pitch_t, yaw_rate, yaw_hold, throttle = self._run_guided(n, e, alt, vn, ve, climb, yaw,
                                                                               accel, accel_z)
        elif mode == RTL:
            yaw_rate = self._run_rtl(n, e, alt, yaw, accel, accel_z)
            roll_t, pitch_t = pc.lean_angles(n, e, vn, ve, yaw, flying)
        elif mode == LAND:
            self._land_descent(alt)
            pc.shape_xy_vel(0.0, 0.0, accel)
            roll_t, pitch_t = pc.lean_angles(n, e, vn, ve, yaw, flying)
        elif mode == BRAKE:
            pc.shape_xy_vel(0.0, 0.0, 8.0)
            pc.shape_z_rate(0.0, accel_z * 5)
            roll_t, pitch_t = pc.lean_angles(n, e, vn, ve, yaw, flying)
        elif mode == CIRCLE:
            yaw_rate, yaw_hold = self._run_circle(n, e, yaw)
            up, dn = self._pilot_speeds()
            pc.shape_z_rate(self._pilot_climb(up, dn), accel_z, up, dn)
            roll_t, pitch_t = pc.lean_angles(n, e, vn, ve, yaw, flying)
        elif mode == FLIP:
            return self._run_flip(roll, pitch, yaw)
        if self.land_complete and throttle is None:
            # auto-throttle modes on the ground: spin at idle until a take-off or climb demand
            if mode == GUIDED and self.guided == "takeoff" or mode in (ALT_HOLD, LOITER, POSHOLD) and flying:
                self.land_complete = False
            else:
                pc.reset_xy(n, e, 0.0, 0.0)
                pc.reset_z(alt, 0.0)
                self.att.yaw_target = yaw
                self.throttle_out = 0.0
                return self.att.idle(g.spin_arm)
        if throttle is None:
            tilt_cos = cos(roll) * cos(pitch)
            throttle = pc.throttle(alt, climb, self.acc_up, tilt_cos, True)
        self.throttle_out = throttle
        if self.deep.on:
            roll_t, yaw_rate, yaw_hold = self.deep.steer(self.t, roll_t, yaw_rate, yaw_hold)
        p_t, q_t, r_t = self.att.rates_from_angles(roll_t, pitch_t, yaw_rate, yaw_hold, roll, pitch, yaw)
        return self.att.mix(throttle, p_t, q_t, r_t, a.p, a.q, a.r, not self.land_complete)

    def _pilot_z(self, alt: float, climb: float) -> bool:
        """Pilot climb-rate control; returns whether the vehicle is (or is getting) airborne."""
        up, dn = self._pilot_speeds()
        rate = self._pilot_climb(up, dn)
        if self.land_complete and rate <= 0.0:
            return False
        self.pos.shape_z_rate(rate, self.params.values["PILOT_ACCEL_Z"] * CM, up, dn)
        return True

    def _auto_yaw(self, yaw: float, travel_n: float, travel_e: float) -> tuple[float, bool]:
        """(yaw rate feed-forward, hold) of the autonomous yaw modes."""
        if self.auto_yaw == "fixed":
            err = self.yaw_fixed - self.att.yaw_target
            # decelerate into the target heading (ATC_ACCEL_Y_MAX-like), never faster than the slew rate
            rate = clamp(sqrt_controller(err, self.gains.ang_yaw_p, YAW_ACCEL), -self.yaw_slew, self.yaw_slew)
            if abs(err) < 1e-4:
                self.att.yaw_target = wrap_pi(self.yaw_fixed)
                self.yaw_fixed = self.att.yaw_target
                return 0.0, True
            return rate, True
        if self.auto_yaw == "rate":
            return self.yaw_rate_cmd, True
        if self.auto_yaw == "travel" and hypot(travel_n, travel_e) > 2.0:
            want = atan2(travel_e, travel_n)
            err = wrap_pi(want - self.att.yaw_target)
            slew = radians(self.params.values["ATC_SLEW_YAW"] * 0.01)
            return clamp(err * 2.0, -slew, slew), True
        return 0.0, True

    def _run_guided(self, n, e, alt, vn, ve, climb, yaw, accel, accel_z):
        pc = self.pos
        flying = not self.land_complete
        timeout = self.params.values["GUID_TIMEOUT"]
        travel_n = travel_e = 0.0
        if self.guided == "takeoff":
            pc.shape_xy_vel(0.0, 0.0, accel)
            pc.shape_z_to(self.takeoff_goal, self.speed_up, self.speed_dn, accel_z)
            if self.takeoff_goal != self.takeoff_final and pc.talt >= self.takeoff_goal - 0.05:
                self.takeoff_goal = self.takeoff_final
            if self.takeoff_goal == self.takeoff_final and abs(pc.talt - self.takeoff_final) < 0.01:
                self.guided = "hold"
        elif self.guided == "pos":
            tn, te, talt = self.target
            travel_n, travel_e = tn - n, te - e
            pc.shape_xy_to(tn, te, self.wp_speed, accel)
            pc.shape_z_to(talt, self.speed_up, self.speed_dn, accel_z)
        elif self.guided == "vel":
            tvn, tve, tvd = self.target if self.t - self.guided_t <= timeout else (0.0, 0.0, 0.0)
            pc.shape_xy_vel(tvn, tve, accel)
            pc.shape_z_rate(clamp(-tvd, -self.speed_dn, self.speed_up), accel_z, self.speed_up, self.speed_dn)
        elif self.guided == "att":
            r_t, p_t, y_t, thrust = self.att_target
            if self.t - self.guided_t > timeout:
                r_t, p_t, thrust = 0.0, 0.0, 0.5
            rate = (thrust - 0.5) * 2.0 * (self.speed_up if thrust >= 0.5 else self.speed_dn)
            pc.shape_z_rate(rate, accel_z, self.speed_up, self.speed_dn)
            pc.reset_xy(n, e, vn, ve)
            self.att.yaw_target = y_t
            return r_t, p_t, 0.0, True, None
        else:
            pc.shape_xy_vel(0.0, 0.0, accel)
            pc.shape_z_rate(0.0, accel_z, self.speed_up, self.speed_dn)
        yaw_rate, hold = self._auto_yaw(yaw, travel_n, travel_e)
        roll_t, pitch_t = pc.lean_angles(n, e, vn, ve, yaw, flying)
        return roll_t, pitch_t, yaw_rate, hold, None

    def _run_rtl(self, n, e, alt, yaw, accel, accel_z) -> float:
        pc, p = self.pos, self.params.values
        # ModeRTL::init (AC_WPNav::wp_and_spline_init(RTL_SPEED)): home at RTL_SPEED, else WPNAV_SPEED, climbing and
        # descending at WPNAV_SPEED_UP/DN, whatever a DO_CHANGE_SPEED had set for GUIDED before
        speed = (p["RTL_SPEED"] or p["WPNAV_SPEED"]) * CM
        up, down = p["WPNAV_SPEED_UP"] * CM, p["WPNAV_SPEED_DN"] * CM
        if self.rtl_stage == "climb":
            pc.shape_xy_vel(0.0, 0.0, accel)
            pc.shape_z_to(self.rtl_alt, up, down, accel_z)
            if abs(pc.talt - self.rtl_alt) < 0.05:
                self.rtl_stage = "return"
        elif self.rtl_stage == "return":
            pc.shape_xy_to(0.0, 0.0, speed, accel)
            pc.shape_z_to(self.rtl_alt, up, down, accel_z)
            if hypot(pc.tn, pc.te) < 0.05 and hypot(pc.tvn, pc.tve) < 0.05:
                self.rtl_stage, self.rtl_stage_t = "loiter", self.t
            want = atan2(-e, -n)
            if hypot(n, e) > 2.0:
                return clamp(wrap_pi(want - self.att.yaw_target) * 2.0, -1.0, 1.0)
        elif self.rtl_stage == "loiter":
            pc.shape_xy_to(0.0, 0.0, speed, accel)
            pc.shape_z_rate(0.0, accel_z, up, down)
            if self.t - self.rtl_stage_t >= p["RTL_LOIT_TIME"] / 1000.0:
                self.rtl_stage = "final" if p["RTL_ALT_FINAL"] > 0 else "land"
        elif self.rtl_stage == "final":
            pc.shape_xy_to(0.0, 0.0, speed, accel)
            pc.shape_z_to(p["RTL_ALT_FINAL"] * CM, up, down, accel_z)
        else:
            pc.shape_xy_to(0.0, 0.0, speed, accel)
            self._land_descent(alt)
        return 0.0

    def _land_descent(self, alt: float) -> None:
        p = self.params.values
        high = (p["LAND_SPEED_HIGH"] or p["WPNAV_SPEED_DN"]) * CM
        low = p["LAND_SPEED"] * CM
        height = self.rangefinder() if p["RNGFND1_TYPE"] else alt
        rate = high if height > p["LAND_ALT_LOW"] * CM else low
        self.pos.shape_z_rate(-rate, p["WPNAV_ACCEL_Z"] * CM)

    def _run_circle(self, n: float, e: float, yaw: float) -> tuple[float, bool]:
        p, pc = self.params.values, self.pos
        radius = p["CIRCLE_RADIUS"] * CM
        want = radians(p["CIRCLE_RATE"])
        rate = self.circle_rate
        if radius > 0.0:
            ang_accel = p["WPNAV_ACCEL"] * CM / radius
            rate += clamp(want - rate, -ang_accel * DT, ang_accel * DT)
        else:
            rate = want
        angle = self.circle_angle + rate * DT
        self.circle_rate, self.circle_angle = rate, angle
        cn, ce = self.circle_center
        ca, sa = cos(angle), sin(angle)
        v = rate * radius
        centripetal = rate * v
        pc.set_xy_target(cn + radius * ca, ce + radius * sa, -v * sa, v * ca, -centripetal * ca, -centripetal * sa)
        if radius <= 0.0:
            return rate, False
        if self.fault["CIRCLE_YAW_OVERSHOOT"]:
            return rate * 3.0, False
        # face the centre: the nose turns with the vehicle around the circle
        want = atan2(ce - e, cn - n)
        att = self.att
        att.yaw_target = att.yaw_target + clamp(wrap_pi(want - att.yaw_target), -0.5, 0.5) * 0.02
        return rate, True

    def _run_flip(self, roll: float, pitch: float, yaw: float) -> list[float]:
        a, g = self.air, self.gains
        self.flip_angle += a.p * DT
        if self.flip_angle >= 2 * pi - radians(45.0) or self.t - self.flip_t > FLIP_TIMEOUT:
            prev = self.flip_prev
            self.mode = prev
            self._enter_mode()
            return self.att.idle(g.spin_min + (g.spin_max - g.spin_min) * g.hover)
        throttle = g.hover * 1.2 if self.flip_angle < radians(45.0) else g.hover * 0.6
        self.throttle_out = throttle
        self.att.yaw_target = yaw
        return self.att.mix(throttle, FLIP_RATE, 0.0, 0.0, a.p, a.q, a.r, False)

    # -- monitors --------------------------------------------------------------------------------------
    def _land_detector(self) -> None:
        a, g = self.air, self.gains
        if self.land_complete:
            return
        landed = a.on_ground and not a.tipped_over and self.throttle_out < 0.9 * g.hover
        self.land_timer = self.land_timer + DT if landed else 0.0
        if self.land_timer >= LAND_DETECT_SECONDS:
            self.land_complete = True
            self.land_timer = 0.0
            if self.mode in (LAND, RTL):
                self.disarm(checks=False)

    def _crash_check(self, roll: float, pitch: float) -> None:
        """Copter::crash_check: leaning over 15 deg with an attitude error over 30 deg, slower than 10 m/s and
        accelerating less than 3 m/s/s, for 2 s, disarms (not in FLIP; ACRO is not modelled)."""
        if self.land_complete or self.mode == FLIP or not self.params.values["FS_CRASH_CHECK"]:
            self.crash_timer = 0.0
            return
        # each condition alone clears the count, so the one that usually holds (no attitude error) goes first
        err = degrees(self.att.angle_error)
        if err <= CRASH_ANGLE_DEG:
            self.crash_timer = 0.0
            return
        a = self.air
        fn, fe, fd = self.accel_ef
        accel = sqrt(fn * fn + fe * fe + fd * fd)
        lean = degrees(acos(clamp(cos(roll) * cos(pitch), -1.0, 1.0)))
        speed = sqrt(a.vn * a.vn + a.ve * a.ve + a.vd * a.vd)
        if accel >= CRASH_ACCEL_MAX or lean <= CRASH_ANGLE_MIN_DEG or speed >= CRASH_SPEED_MAX:
            self.crash_timer = 0.0
            return
        self.crash_timer += DT
        if self.crash_timer >= CRASH_SECONDS - DT / 2:
            self.say(SEVERITY_EMERGENCY, f"Crash: Disarming: AngErr={err:.0f}>{CRASH_ANGLE_DEG:.0f}, "
                                         f"Accel={accel:.1f}<{CRASH_ACCEL_MAX:.1f}")
            self.crashed = True
            self.crash_timer = 0.0
            self.disarm(checks=False)

    def _auto_disarm(self) -> None:
        delay = self.params.values["DISARM_DELAY"]
        if delay <= 0 or not self.land_complete:
            self.disarm_timer = 0.0
            return
        if self.mode in MANUAL_THROTTLE and self._throttle_stick() > 0.05:
            self.disarm_timer = 0.0
            return
        self.disarm_timer += DT
        if self.disarm_timer >= delay:
            self.disarm(checks=False)

    def _gcs_failsafe(self) -> None:
        """Copter::failsafe_gcs_check: no ground-station HEARTBEAT for FS_GCS_TIMEOUT s (once one was seen)."""
        p = self.params.values
        if not p["FS_GCS_ENABLE"]:
            self.failsafe_gcs = False
            return
        lost = self.t - self.gcs_seen_t > p["FS_GCS_TIMEOUT"]
        if lost == self.failsafe_gcs:
            return
        self.failsafe_gcs = lost
        if not lost:
            self.say(SEVERITY_WARNING, "GCS Failsafe Cleared")
            return
        self.rc_override = [0] * 8  # RC_Channels::clear_overrides
        if self.armed and self.land_complete:
            self.disarm(checks=False)
            self.say(SEVERITY_WARNING, "GCS Failsafe - Disarming")
            return
        self.say(SEVERITY_WARNING, "GCS Failsafe")
        if not self.armed:
            return
        action = int(p["FS_GCS_ENABLE"])
        if action in (4, 5) or not self.set_mode(RTL):  # 4 SmartRTL or land, 5 land; SmartRTL is not simulated
            self.set_mode(LAND)

    def _battery_failsafe(self) -> None:
        p, b = self.params.values, self.battery
        if not self.battery_monitored:
            return
        remaining_mah = p["BATT_CAPACITY"] - b.consumed_ah * 1000.0
        low_v = p["BATT_LOW_VOLT"] > 0 and b.voltage < p["BATT_LOW_VOLT"]
        crit_v = p["BATT_CRT_VOLT"] > 0 and b.voltage < p["BATT_CRT_VOLT"]
        if not (low_v or crit_v):
            self.batt_low_since = None
        elif self.batt_low_since is None:
            self.batt_low_since = self.t
        timed = self.batt_low_since is not None and self.t - self.batt_low_since >= p["BATT_LOW_TIMER"]
        level = 0
        if (crit_v and timed) or (p["BATT_CRT_MAH"] > 0 and remaining_mah < p["BATT_CRT_MAH"]):
            level = 2
        elif (low_v and timed) or (p["BATT_LOW_MAH"] > 0 and remaining_mah < p["BATT_LOW_MAH"]):
            level = 1
        if level <= self.failsafe_battery:
            return
        self.failsafe_battery = level
        kind = "critical" if level == 2 else "low"
        self.say(SEVERITY_CRITICAL, f"Battery 1 is {kind} {b.voltage:.2f}V used {b.consumed_ah * 1000:.0f} mAh")
        action = int(p["BATT_FS_CRT_ACT"] if level == 2 else p["BATT_FS_LOW_ACT"])
        if self.land_complete:
            if action:
                self.disarm(checks=False)
            return
        if action == 1 or action == 4:
            self.set_mode(LAND)
        elif action in (2, 3):
            if not self.set_mode(RTL):
                self.set_mode(LAND)
        elif action == 5:
            self.disarm(checks=False)
