"""The simulated ArduPlane firmware: flight modes, missions, take-off and landing, arming, land detection and
auto-disarm, faults.

``Plane.step()`` advances vehicle time by one physics step; the controllers run every
:data:`~uav_sim.vehicles.plane.control.CONTROL_STEPS` steps (50 Hz). Commands act at the current vehicle time and
return ArduPlane 4.5's answer; STATUSTEXT lines go to ``self.texts`` for the link layer.
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from uav_sim.maths import clamp, wrap_pi
from uav_sim.params import ParamStore
from uav_sim.vehicles.base import (COMMON_SENSORS, SEVERITY_CRITICAL, SEVERITY_EMERGENCY, SEVERITY_INFO,
                                   SEVERITY_WARNING, Vehicle, rc_stick)
from uav_sim.vehicles.plane.control import (CONTROL_STEPS, Tecs, aileron_for, elevator_for, loiter_roll,
                                            track_roll)
from uav_sim.vehicles.plane.faults import BY_NAME as FAULTS, FAULTS as FAULT_LIST
from uav_sim.vehicles.plane.params import plane_params
from uav_sim.vehicles.plane.physics import Airframe
from uav_sim.world import DT, Battery, Home

S = mavlink
CONTROL_DT = CONTROL_STEPS * DT
PHYSICS_STEPS = 2  # server steps per airframe step: the airframe integrates at 100 Hz
PHYSICS_DT = PHYSICS_STEPS * DT
MANUAL, CIRCLE, STABILIZE, FBWA, FBWB, CRUISE, AUTO, RTL, LOITER, TAKEOFF, GUIDED = 0, 1, 2, 5, 6, 7, 10, 11, 12, 13, 15
MODE_NAMES = {MANUAL: "MANUAL", CIRCLE: "CIRCLE", STABILIZE: "STABILIZE", FBWA: "FBWA", FBWB: "FBWB",
              CRUISE: "CRUISE", AUTO: "AUTO", RTL: "RTL", LOITER: "LOITER", TAKEOFF: "TAKEOFF", GUIDED: "GUIDED"}
GUIDED_FLAG_MODES = {AUTO, RTL, LOITER, GUIDED, CIRCLE, TAKEOFF}  # GCS_MAVLINK_Plane::base_mode()
SENSORS = COMMON_SENSORS | S.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE | S.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
ACCEPTED, FAILED = S.MAV_RESULT_ACCEPTED, S.MAV_RESULT_FAILED
CURRENT_AVIONICS = 0.5  # A drawn always
CURRENT_FULL_THROTTLE = 30.0  # A drawn by the motor at full throttle (electrical power ~ throttle^1.5)
PREARM_REPORT_PERIOD = 30.0  # s between "PreArm:" reports while disarmed and not armable
FLYING_SKIP_TAKEOFF_AFTER = 10.0  # s airborne after which TAKEOFF climbs from where it is (ModeTakeoff)
TAKEOFF_LOCK_SPEED_FRACTION = 0.3  # of AIRSPEED_MIN: ground speed at which the take-off direction is locked
TAKEOFF_DONE_MARGIN = 2.0  # m below TKOFF_ALT at which the take-off climb ends
CRUISE_LOCK_DISTANCE = 1000.0  # m ahead of the locked course that CRUISE navigates to
STICK_DEAD_ZONE = 30.0  # PWM us around 1500 that counts as centred
FBWA_ROLL_LIMIT_FAULT = math.radians(70.0)
LATE_FLARE_ALT = 0.3  # m
PITOT_BIAS = 6.0  # m/s
PITOT_BLOCK_AFTER = 30.0  # s airborne before the pitot of PITOT_BLOCKED ices over
TECS_OSC_AMPLITUDE = math.radians(10.0)
TECS_OSC_HZ = 0.4
FLARE_PITCH_GAIN = 0.3  # rad/s of nose-up pitch per m/s of sink above the flare's sink target
LAND_STOPPED_SPEED = 1.0  # m/s of ground speed under which a landed plane counts as stopped
NAV_TAKEOFF, NAV_LAND, NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME, NAV_LOITER_TO_ALT = (
    S.MAV_CMD_NAV_TAKEOFF, S.MAV_CMD_NAV_LAND, S.MAV_CMD_NAV_WAYPOINT, S.MAV_CMD_NAV_LOITER_UNLIM,
    S.MAV_CMD_NAV_LOITER_TURNS, S.MAV_CMD_NAV_LOITER_TIME, S.MAV_CMD_NAV_LOITER_TO_ALT)
NAV_RETURN_TO_LAUNCH = S.MAV_CMD_NAV_RETURN_TO_LAUNCH
NAV_LOITERS = {NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME, NAV_LOITER_TO_ALT}
NAV_COMMANDS = {NAV_TAKEOFF, NAV_LAND, NAV_WAYPOINT, NAV_RETURN_TO_LAUNCH} | NAV_LOITERS
ABSOLUTE_FRAMES = {S.MAV_FRAME_GLOBAL, S.MAV_FRAME_GLOBAL_INT}
ROTATE = "rotate"  # pitch demand of the take-off run at rotation speed: full up elevator


class Plane(Vehicle):
    FIRMWARE = "ArduPlane"
    VERSION = (4, 5, 7)
    FRAME = "PLANE"
    MAV_TYPE = S.MAV_TYPE_FIXED_WING
    SENSORS = SENSORS
    FAULTS = FAULT_LIST
    MODE_NAMES = MODE_NAMES

    default_params = staticmethod(plane_params)

    def __init__(self, home: Home, params: ParamStore | None = None) -> None:
        super().__init__(home, params)
        self.air = Airframe()
        self.battery = Battery(CURRENT_AVIONICS)
        self.tecs = Tecs()
        self.reboot()

    def reboot(self) -> None:
        """Aircraft back at home, disarmed, time zero, RNG from SIM_SEED (parameters and mission kept)."""
        self._reboot_world()
        self.air.reset(math.radians(self.home.heading))
        self.battery.reset(self.params["SIM_BATT_CAP_AH"], self.params["SIM_BATT_VOLTAGE"])
        self.tecs.reset(0.0, 0.0, 0.0)
        self.armed = False
        self.mode = MANUAL
        self.crashed = False
        self.surfaces = (0.0, 0.0, 0.0)  # aileron, elevator, rudder -1..1
        self.throttle_out = 0.0
        self.brake = 1.0
        self.airborne_since: float | None = None
        self.pitot_frozen: float | None = None
        self.nav_target = (0.0, 0.0, 0.0)  # n, e, altitude above home of the current loiter or waypoint
        self.nav_origin = (0.0, 0.0, 0.0)  # where the current leg started
        self.loiter_radius = 0.0
        self.loiter_direction = 1
        self.loiter_turned = 0.0  # rad turned on the current loiter circle
        self.loiter_reached_t: float | None = None
        self.hold_course: float | None = None  # rad, CRUISE's locked course, the flare's course
        self.steer_heading: float | None = None  # rad, the heading the nose wheel holds
        self.takeoff_course: float | None = None  # rad, the ground course the take-off locked
        self.cruise_origin = (0.0, 0.0)
        self.height_target = 0.0
        self.speed_target = 0.0
        self.new_airspeed: float | None = None  # DO_CHANGE_SPEED target of GUIDED and AUTO
        self.takeoff_stage = ""  # "" | ground | climb | done
        self.takeoff_start = (0.0, 0.0, 0.0)
        self.takeoff_alt = 0.0  # m above home of a NAV_TAKEOFF
        self.mission_index = 0
        self.land_stage = ""  # "" | approach | flare | rollout | done
        self.land_complete_t: float | None = None
        self.flare_pitch = 0.0
        self.last_yaw = self.air.yaw
        self.on_params_changed()

    def on_params_changed(self) -> None:
        p = self.params
        self.fault = {name: p[f.param] >= 0.5 for name, f in FAULTS.items()}
        if not self.fault["PITOT_BLOCKED"]:
            self.pitot_frozen = None

    # -- estimates and what the server reads -----------------------------------------------------------
    def est_pos(self) -> tuple[float, float, float]:
        a = self.air
        return a.pn, a.pe, -a.pd

    def airspeed(self) -> float:
        """m/s, what the pitot reads (faults applied)."""
        reading = self.air.airspeed
        if self.fault["PITOT_BLOCKED"] and self.airborne_since is not None \
                and self.t - self.airborne_since >= PITOT_BLOCK_AFTER:
            if self.pitot_frozen is None:
                self.pitot_frozen = reading
            reading = self.pitot_frozen
        if self.fault["PITOT_BIAS"]:
            reading += PITOT_BIAS
        return reading

    def _speed_estimate(self) -> float:
        """m/s the controllers fly on: the sensor, or with ARSPD_USE 0 the ground speed less the (known) wind."""
        if self.params["ARSPD_USE"] >= 0.5:
            return self.airspeed()
        return self.air.airspeed

    @property
    def yaw_target(self) -> float:
        return self.air.yaw

    @property
    def flying(self) -> bool:
        return not self.air.on_ground

    def servo_pwm(self) -> list[int]:
        """SERVO_OUTPUT_RAW channels 1-8: aileron, elevator, throttle, rudder (ArduPlane's default functions)."""
        ail, elev, rud = self.surfaces
        thr = int(1000 + 1000 * self.air.throttle) if self.armed else 1000
        return [int(1500 + 500 * ail), int(1500 - 500 * elev), thr, int(1500 + 500 * rud), 0, 0, 0, 0]

    def heartbeat(self) -> tuple[int, int, int]:
        # GCS_MAVLINK_Plane::base_mode(): stick mixing on, so every mode reports manual input
        base = S.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | S.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        if self.mode != MANUAL:
            base |= S.MAV_MODE_FLAG_STABILIZE_ENABLED
        if self.mode in GUIDED_FLAG_MODES:
            base |= S.MAV_MODE_FLAG_GUIDED_ENABLED
        if self.armed:
            base |= S.MAV_MODE_FLAG_SAFETY_ARMED
        # Plane::send_heartbeat / vehicle_system_status
        if self.crashed:
            state = S.MAV_STATE_EMERGENCY
        elif self.flying:
            state = S.MAV_STATE_ACTIVE
        else:
            state = S.MAV_STATE_STANDBY
        return base, self.mode, state

    # -- commands --------------------------------------------------------------------------------------
    def arming_failure(self, force: bool = False) -> str | None:
        """Why arming is refused now (ArduPlane's check text, without its "Arm: "/"PreArm: " prefix)."""
        p = self.params
        if not self.position_ok:
            return "AHRS: waiting for home"
        if force or p["ARMING_CHECK"] == 0:
            return None
        if p["LIM_ROLL_CD"] < 300:
            return f"LIM_ROLL_CD too small ({int(p['LIM_ROLL_CD'])})"
        if p["LIM_PITCH_MAX"] < 300:
            return f"LIM_PITCH_MAX too small ({int(p['LIM_PITCH_MAX'])})"
        if p["LIM_PITCH_MIN"] > -300:
            return f"LIM_PITCH_MIN too large ({int(p['LIM_PITCH_MIN'])})"
        if p["AIRSPEED_MIN"] < 5:
            return f"AIRSPEED_MIN too low ({int(p['AIRSPEED_MIN'])} < 5)"
        if p["BATT_ARM_VOLT"] > 0 and self.battery.voltage < p["BATT_ARM_VOLT"]:
            return "Battery 1 below minimum arming voltage"
        if self.mode == AUTO and not self.mission:
            return "No mission loaded"
        return None

    def _armed(self) -> None:
        self.land_stage = ""
        self.land_complete_t = None
        self._enter_mode()
        self.say(SEVERITY_INFO, "Throttle armed")

    def _may_disarm(self) -> bool:
        return not self.flying  # AP_Arming_Plane::disarm: no GCS disarm while flying

    def _disarmed(self) -> None:
        self.new_airspeed = None
        self.say(SEVERITY_INFO, "Throttle disarmed")

    def set_mode(self, mode: int) -> bool:
        if mode == self.mode:
            return True
        if mode not in MODE_NAMES:
            self.say(SEVERITY_WARNING, f"No such mode {mode}")
            return False
        self.mode = mode
        self._enter_mode()
        return True

    def command(self, cmd: int, p: tuple, frame: int | None) -> int | None:
        if cmd == S.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return ACCEPTED if self.set_mode(RTL) else FAILED
        if cmd == S.MAV_CMD_NAV_LOITER_UNLIM:
            return ACCEPTED if self.set_mode(LOITER) else FAILED
        if cmd == S.MAV_CMD_DO_LAND_START:
            return ACCEPTED if self.jump_to_landing_sequence() else FAILED
        if cmd == S.MAV_CMD_MISSION_START:
            if not self.mission:
                return FAILED
            self.mission_index = max(0, int(p[0]) - 1)
            return ACCEPTED if self.set_mode(AUTO) else FAILED
        if cmd == S.MAV_CMD_DO_CHANGE_SPEED:
            return ACCEPTED if self.change_speed(int(p[0]), p[1]) else FAILED
        if cmd == S.MAV_CMD_DO_REPOSITION:
            if self.mode != GUIDED and not int(p[1]) & S.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE:
                return FAILED
            lat, lon = (p[4] * 1e-7, p[5] * 1e-7) if frame is not None else (p[4], p[5])
            n, e = self.ne_of(lat, lon)
            alt = p[6] - self.home.alt if frame in ABSOLUTE_FRAMES else p[6]
            self.set_mode(GUIDED)
            return ACCEPTED if self.guided_position(n, e, alt) else FAILED
        return None

    def change_speed(self, speed_type: int, speed: float) -> bool:
        """DO_CHANGE_SPEED: ArduPlane takes it in GUIDED and AUTO only (pilot modes fly their own speed)."""
        if self.mode not in (GUIDED, AUTO) or speed <= 0:
            return False
        p = self.params
        if speed_type == 0:
            if not p["AIRSPEED_MIN"] <= speed <= p["AIRSPEED_MAX"]:
                return False
            self.new_airspeed = speed
            self.say(SEVERITY_INFO, f"Set airspeed {int(speed)} m/s")
            return True
        if speed_type == 1:
            p.set("MIN_GNDSPD_CM", speed * 100.0)
            self.say(SEVERITY_INFO, f"Set groundspeed {int(speed)}")
            return True
        return False

    def guided_position(self, n: float, e: float, alt: float, yaw: float | None = None) -> bool:
        """GUIDED: loiter at (n, e) at alt m above home (DO_REPOSITION, a DroneKit simple_goto)."""
        if self.mode != GUIDED:
            return False
        self._start_loiter(n, e, alt, self._loiter_radius_param())
        return True

    def guided_velocity(self, vn: float, ve: float, vd: float, yaw: float | None = None,
                        yaw_rate: float | None = None) -> bool:
        return False  # a fixed wing flies no velocity targets

    def guided_attitude(self, roll: float, pitch: float, yaw: float, thrust: float) -> bool:
        return False

    def jump_to_landing_sequence(self) -> bool:
        """MAV_CMD_DO_LAND_START: AUTO from the mission's DO_LAND_START item (AP_Mission's wording)."""
        for i, item in enumerate(self.mission):
            if item[1] == S.MAV_CMD_DO_LAND_START:
                self.mission_index = i
                self.say(SEVERITY_INFO, "Landing sequence start")
                self.mode = AUTO
                self._enter_mode(keep_index=True)
                return True
        self.say(SEVERITY_WARNING, "Unable to start landing sequence")
        return False

    # -- mode machinery --------------------------------------------------------------------------------
    def _loiter_radius_param(self) -> float:
        return float(self.params["WP_LOITER_RAD"])

    def _start_loiter(self, n: float, e: float, alt: float, radius: float) -> None:
        self.nav_target = (n, e, alt)
        self.loiter_radius = max(abs(radius), 1.0)
        self.loiter_direction = -1 if radius < 0 else 1
        self.loiter_turned = 0.0
        self.loiter_reached_t = None
        self.height_target = alt

    def _enter_mode(self, keep_index: bool = False) -> None:
        n, e, alt = self.est_pos()
        p = self.params
        self.height_target = alt
        self.hold_course = None
        self.tecs.reset(alt, self._speed_estimate(), self.throttle_out)
        if self.mode != AUTO:
            self.land_stage = ""
        if self.mode in (LOITER, GUIDED):
            self._start_loiter(n, e, alt, self._loiter_radius_param())
        elif self.mode == RTL:
            rtl_alt = p["ALT_HOLD_RTL"] * 0.01 if p["ALT_HOLD_RTL"] >= 0 else alt
            radius = p["RTL_RADIUS"] or p["WP_LOITER_RAD"]
            self._start_loiter(0.0, 0.0, rtl_alt, radius)
        elif self.mode == TAKEOFF:
            self._enter_takeoff(n, e, alt)
        elif self.mode == AUTO:
            if not keep_index:
                self.mission_index = 0
            self._start_item()

    def _enter_takeoff(self, n: float, e: float, alt: float) -> None:
        p = self.params
        target = p["TKOFF_ALT"]
        if self.airborne_since is not None and self.t - self.airborne_since > FLYING_SKIP_TAKEOFF_AFTER \
                and math.hypot(self.air.vn, self.air.ve) > 3.0:
            course = math.atan2(self.air.ve, self.air.vn)
            if alt >= target:
                self.say(SEVERITY_INFO, "Above TKOFF alt - loitering")
                self._start_loiter(n, e, alt, self._loiter_radius_param())
                self.takeoff_stage = "done"
            else:
                self.say(SEVERITY_INFO, "Climbing to TKOFF alt then loitering")
                dist = p["TKOFF_DIST"]
                self._start_loiter(n + dist * math.cos(course), e + dist * math.sin(course), target,
                                   self._loiter_radius_param())
                self.takeoff_stage = "climb"
            return
        self.takeoff_stage = "ground"
        self.takeoff_start = (n, e, alt)
        self.takeoff_course = None

    # -- the main loop ---------------------------------------------------------------------------------
    def step(self) -> None:
        """One server step of DT: the airframe integrates every PHYSICS_STEPS of them, the controllers, wind
        and battery every CONTROL_STEPS (ArduPlane's 50 Hz loop)."""
        a = self.air
        self.t = (self.steps + 1) * DT
        control = self.steps % CONTROL_STEPS == 0
        if control:
            self._control()
            p = self.params.values
            self.wind_vec = self.wind.update(self.t, p["SIM_WIND_SPD"], p["SIM_WIND_DIR"], p["SIM_WIND_TURB"], False,
                                             CONTROL_DT)
            self.battery.step(CURRENT_AVIONICS + CURRENT_FULL_THROTTLE * a.throttle ** 1.5, CONTROL_DT)
        self.steps += 1
        if self.steps % PHYSICS_STEPS == 0:
            was_on_ground = a.on_ground
            ail, elev, rud = self.surfaces
            a.step(PHYSICS_DT, ail, elev, rud, self.throttle_out if self.armed else 0.0, self.brake, *self.wind_vec)
            if was_on_ground and not a.on_ground:
                self.airborne_since = self.t
            elif a.on_ground and not was_on_ground:
                self._touched_down()
        if self.armed:
            self._auto_disarm()
        elif self.steps % round(PREARM_REPORT_PERIOD / DT) == 0:
            failure = self.arming_failure()
            if failure is not None:
                self.say(SEVERITY_CRITICAL, "PreArm: " + failure)

    def _touched_down(self) -> None:
        self.airborne_since = None
        a = self.air
        if a.crashed and not self.crashed:
            self.crashed = True
            self.say(SEVERITY_EMERGENCY, f"Crash: impact at {a.touchdown_speed:.1f} m/s")

    def _auto_disarm(self) -> None:
        """After an automatic landing, disarm LAND_DISARMDELAY s after the aircraft stopped flying."""
        delay = self.params["LAND_DISARMDELAY"]
        if self.land_stage != "rollout" or delay <= 0:
            return
        if self.land_complete_t is None:
            return
        if self.t - self.land_complete_t >= delay:
            self.land_stage = "done"
            self.disarm(checks=False)
            self.say(SEVERITY_INFO, "Auto disarmed")

    def _control(self) -> None:
        """50 Hz: the mode's demands, then the angle loops and the throttle."""
        a, p = self.air, self.params.values
        roll, pitch, yaw = a.roll, a.pitch, a.yaw
        n, e, alt = self.est_pos()
        speed = self._speed_estimate()
        thr_stick = clamp((self.rc_in(3) - 1000.0) / 1000.0, 0.0, 1.0)
        roll_stick, pitch_stick, yaw_stick = (rc_stick(self.rc_in(ch), STICK_DEAD_ZONE) for ch in (1, 2, 4))
        roll_limit = math.radians(p["LIM_ROLL_CD"] * 0.01)
        rudder = yaw_stick
        self.brake = 0.0
        if not self.armed:
            self.surfaces = (roll_stick, pitch_stick, yaw_stick) if self.mode == MANUAL else (0.0, 0.0, 0.0)
            self.throttle_out = 0.0
            self.brake = 1.0
            return
        mode = self.mode
        if mode == MANUAL:
            self.surfaces = (roll_stick, pitch_stick, yaw_stick)
            self.throttle_out = self._pilot_throttle(thr_stick)
            self.brake = 1.0 if a.on_ground and thr_stick < 0.05 else 0.0
            return
        roll_target = pitch_target = 0.0
        throttle = None
        if mode in (STABILIZE, FBWA):
            limit = FBWA_ROLL_LIMIT_FAULT if mode == FBWA and self.fault["FBWA_ROLL_LIMIT"] else roll_limit
            roll_target = roll_stick * limit
            pitch_lim = p["LIM_PITCH_MAX"] if pitch_stick > 0 else -p["LIM_PITCH_MIN"]
            pitch_target = math.radians(pitch_stick * pitch_lim * 0.01)
            trim_thr = p["TRIM_THROTTLE"] / 100.0
            if thr_stick < trim_thr:  # STAB_PITCH_DOWN: keep the nose down as the power comes off
                pitch_target -= math.radians(p["STAB_PITCH_DOWN"]) * (trim_thr - thr_stick) / max(trim_thr, 0.01)
            throttle = self._pilot_throttle(thr_stick)
        elif mode in (FBWB, CRUISE):
            roll_target = roll_stick * roll_limit
            self.height_target += pitch_stick * p["FBWB_CLIMB_RATE"] * CONTROL_DT
            self.speed_target = p["AIRSPEED_MIN"] + thr_stick * (p["AIRSPEED_MAX"] - p["AIRSPEED_MIN"])
            if mode == CRUISE:
                roll_target = self._cruise_roll(n, e, roll_stick, roll_target)
        elif mode == CIRCLE:
            roll_target = roll_limit / 3.0
            self.speed_target = p["AIRSPEED_CRUISE"]
        elif mode in (LOITER, GUIDED, RTL):
            roll_target = self._loiter(n, e)
            self.speed_target = self.new_airspeed if mode == GUIDED and self.new_airspeed else p["AIRSPEED_CRUISE"]
        elif mode == TAKEOFF:
            roll_target, pitch_target, throttle = self._takeoff(n, e, alt, speed, p["TKOFF_ALT"])
        elif mode == AUTO:
            roll_target, pitch_target, throttle = self._auto(n, e, alt, speed)
        if throttle is None:  # the auto-throttle modes: TECS flies height and speed
            min_groundspeed = p["MIN_GNDSPD_CM"] * 0.01
            groundspeed = math.hypot(a.vn, a.ve)
            if groundspeed < min_groundspeed:  # into a headwind: fly faster through the air
                self.speed_target += min_groundspeed - groundspeed
            pitch_target, throttle = self._tecs(alt, speed)
        if self.fault["TECS_PITCH_OSC"] and mode not in (STABILIZE, FBWA) and self.flying:
            pitch_target += TECS_OSC_AMPLITUDE * math.sin(2.0 * math.pi * TECS_OSC_HZ * self.t)
        if mode not in (FBWA, STABILIZE) or not self.fault["FBWA_ROLL_LIMIT"]:
            roll_target = clamp(roll_target, -roll_limit, roll_limit)
        if pitch_target is not ROTATE:
            pitch_target = clamp(pitch_target, math.radians(p["LIM_PITCH_MIN"] * 0.01),
                                 math.radians(p["LIM_PITCH_MAX"] * 0.01))
        rotating = pitch_target is ROTATE
        if rotating:
            pitch_target = math.radians(p["TKOFF_LVL_PITCH"])
        ail = aileron_for(roll_target, roll, speed, p["RLL2SRV_TCONST"])
        if mode == STABILIZE:
            ail = clamp(ail + roll_stick, -1.0, 1.0)
        elev = 1.0 if rotating else elevator_for(pitch_target, pitch, speed, p["PTCH2SRV_TCONST"])
        if a.on_ground or alt < p["GROUND_STEER_ALT"]:
            rudder = self._ground_steer(yaw, yaw_stick)
        else:
            rudder = clamp(yaw_stick + p["KFF_RDDRMIX"] * ail, -1.0, 1.0)
        self.surfaces = (ail, elev, rudder)
        self.throttle_out = throttle
        if a.on_ground and throttle < 0.05:
            self.brake = 1.0

    def _pilot_throttle(self, thr_stick: float) -> float:
        p = self.params.values
        return clamp(thr_stick, p["THR_MIN"] / 100.0 if self.flying else 0.0, p["THR_MAX"] / 100.0)

    def _ground_steer(self, yaw: float, yaw_stick: float) -> float:
        """On the runway: the rudder stick steers; released, the nose wheel holds the heading it has."""
        if yaw_stick != 0.0:
            self.steer_heading = None
            return yaw_stick
        if self.steer_heading is None:
            self.steer_heading = yaw
        return clamp(self.params["STEER2SRV_P"] * wrap_pi(self.steer_heading - yaw), -1.0, 1.0)

    def _tecs(self, alt: float, speed: float, **kwargs) -> tuple[float, float]:
        return self.tecs.update(self.params.values, CONTROL_DT, alt, -self.air.vd, speed, self.height_target,
                                self.speed_target, **kwargs)

    def _cruise_roll(self, n: float, e: float, roll_stick: float, roll_target: float) -> float:
        """CRUISE: the pilot banks; with the roll stick released, hold the ground course it then had."""
        a = self.air
        if roll_stick != 0.0:
            self.hold_course = None
            return roll_target
        if self.hold_course is None:
            if abs(a.roll) > math.radians(10.0):
                return 0.0  # level the wings first, then lock
            self.hold_course = math.atan2(a.ve, a.vn)
            self.cruise_origin = (n, e)
        far = (self.cruise_origin[0] + CRUISE_LOCK_DISTANCE * math.cos(self.hold_course),
               self.cruise_origin[1] + CRUISE_LOCK_DISTANCE * math.sin(self.hold_course))
        return track_roll(self.params.values, n, e, a.vn, a.ve, self.cruise_origin, far)

    def _loiter(self, n: float, e: float) -> float:
        a = self.air
        tn, te, _ = self.nav_target
        dist = math.hypot(n - tn, e - te)
        if dist < self.loiter_radius * 1.3:
            if self.loiter_reached_t is None:
                self.loiter_reached_t = self.t
            self.loiter_turned += abs(wrap_pi(a.yaw - self.last_yaw))
        self.last_yaw = a.yaw
        return loiter_roll(self.params.values, n, e, a.vn, a.ve, (tn, te), self.loiter_radius, self.loiter_direction)

    # -- take-off --------------------------------------------------------------------------------------
    def _takeoff(self, n: float, e: float, alt: float, speed: float, target: float):  # noqa: C901
        """TAKEOFF mode (ModeTakeoff) and NAV_TAKEOFF: full throttle down the runway holding the heading,
        rotate at TKOFF_ROTATE_SPD, climb wings level to TKOFF_LVL_ALT at TKOFF_LVL_PITCH, then towards the
        point TKOFF_DIST ahead at ``target`` m above the start, and loiter there. (roll, pitch, throttle)
        demands; a throttle of None leaves pitch and throttle to TECS."""
        p = self.params.values
        a = self.air
        if self.takeoff_stage in ("ground", "climb_level"):
            sn, se, salt = self.takeoff_start
            if self.takeoff_course is None and \
                    math.hypot(a.vn, a.ve) > TAKEOFF_LOCK_SPEED_FRACTION * p["AIRSPEED_MIN"]:
                self.takeoff_course = course = math.atan2(a.ve, a.vn)
                dist = p["TKOFF_DIST"]
                self.say(SEVERITY_INFO, f"Takeoff to {target:.0f}m for {dist:.1f}m heading "
                                        f"{math.degrees(course) % 360.0:.1f} deg")
                self.nav_target = (sn + dist * math.cos(course), se + dist * math.sin(course), salt + target)
            thr_max = (p["TKOFF_THR_MAX"] or p["THR_MAX"]) / 100.0
            rotate = p["TKOFF_ROTATE_SPD"] or p["AIRSPEED_MIN"]
            if a.on_ground:
                if speed >= rotate and self.takeoff_course is not None:
                    return 0.0, ROTATE, thr_max  # rotate: pull until the nose wheel lifts
                return 0.0, math.radians(p["TKOFF_GND_PITCH"]), thr_max
            self.takeoff_stage = "climb_level"
            if alt - salt < p["TKOFF_LVL_ALT"]:
                return 0.0, math.radians(p["TKOFF_LVL_PITCH"]), thr_max
            self.takeoff_stage = "climb"
            self.tecs.reset(alt, speed, thr_max)
            tn, te, talt = self.nav_target
            self._start_loiter(tn, te, talt, self._loiter_radius_param())
        self.speed_target = p["AIRSPEED_CRUISE"]
        if self.takeoff_stage == "climb":
            sn, se, salt = self.takeoff_start
            tn, te, _ = self.nav_target
            roll = track_roll(p, n, e, a.vn, a.ve, (sn, se), (tn, te))
            if alt >= self.height_target - TAKEOFF_DONE_MARGIN or math.hypot(n - sn, e - se) >= p["TKOFF_DIST"]:
                self.takeoff_stage = "done"
            thr_max = (p["TKOFF_THR_MAX"] or p["THR_MAX"]) / 100.0
            pitch, _ = self._tecs(alt, speed)
            return roll, max(pitch, math.radians(p["TKOFF_LVL_PITCH"]) * 0.5), thr_max
        return self._loiter(n, e), 0.0, None

    # -- AUTO ------------------------------------------------------------------------------------------
    def _item_location(self, item) -> tuple[float, float, float]:
        frame, _, _, _, _, _, lat, lon, z = item
        n, e, alt = self.est_pos()
        if lat != 0.0 or lon != 0.0:
            n, e = self.ne_of(lat, lon)
        if z != 0.0 or item[1] != NAV_LAND:
            alt = z - self.home.alt if frame in ABSOLUTE_FRAMES else z
        return n, e, alt

    def _start_item(self) -> None:
        """Run DO items up to the next NAV item and set it up; past the end, RTL (ArduPlane's mission end)."""
        n, e, alt = self.est_pos()
        self.nav_origin = (n, e, alt)
        while self.mission_index < len(self.mission):
            item = self.mission[self.mission_index]
            cmd = item[1]
            if cmd in NAV_COMMANDS:
                break
            if cmd == S.MAV_CMD_DO_CHANGE_SPEED and item[3] > 0:
                self.new_airspeed = item[3] if int(item[2]) == 0 else self.new_airspeed
            self.mission_index += 1
        else:
            if self.flying:
                self.say(SEVERITY_INFO, "Mission complete, changing mode to RTL")
                self.mode = RTL
                self._enter_mode()
            return
        item = self.mission[self.mission_index]
        cmd = item[1]
        tn, te, talt = self._item_location(item)
        if cmd == NAV_TAKEOFF:
            self._enter_takeoff(n, e, alt)
            self.takeoff_alt = talt
            return
        if cmd == NAV_RETURN_TO_LAUNCH:
            p = self.params
            tn, te = 0.0, 0.0
            talt = p["ALT_HOLD_RTL"] * 0.01 if p["ALT_HOLD_RTL"] >= 0 else alt
        if cmd == NAV_LAND:
            self.land_stage = "approach"
            talt = 0.0 if item[8] == 0.0 else talt
        radius = item[4] if cmd in NAV_LOITERS and item[4] else \
            self._loiter_radius_param()
        self._start_loiter(tn, te, talt, radius)

    def _next_item(self) -> None:
        self.mission_index += 1
        self._start_item()

    def _auto(self, n: float, e: float, alt: float, speed: float):
        p, a = self.params.values, self.air
        if self.mission_index >= len(self.mission):
            return self._loiter(n, e), 0.0, None
        item = self.mission[self.mission_index]
        cmd = item[1]
        self.speed_target = self.new_airspeed or p["AIRSPEED_CRUISE"]
        if cmd == NAV_TAKEOFF:
            return self._takeoff_item(n, e, alt, speed)
        tn, te, talt = self.nav_target
        if cmd == NAV_LAND:
            return self._land(n, e, alt, speed)
        if not self.flying:
            return 0.0, 0.0, 0.0  # on the ground a mission needs a take-off first: throttle suppressed
        if cmd == NAV_WAYPOINT:
            on, oe, _ = self.nav_origin
            dist = math.hypot(tn - n, te - e)
            leg_n, leg_e = tn - on, te - oe
            passed = leg_n * (n - tn) + leg_e * (e - te) > 0.0  # past the finish line through the waypoint
            if dist <= p["WP_RADIUS"] or passed:  # Plane::verify_nav_wp's two ways of reaching a waypoint
                verb = "Reached" if dist <= p["WP_RADIUS"] else "Passed"
                self.say(SEVERITY_INFO, f"{verb} waypoint #{self.mission_index + 1} dist {dist:.0f}m")
                self._next_item()
                return self._auto(n, e, alt, speed)
            self.height_target = talt
            return track_roll(p, n, e, a.vn, a.ve, (on, oe), (tn, te)), 0.0, None
        roll = self._loiter(n, e)
        done = False
        if cmd == NAV_LOITER_TURNS:
            done = self.loiter_turned >= 2.0 * math.pi * max(item[2], 0.0)
        elif cmd == NAV_LOITER_TIME:
            done = self.loiter_reached_t is not None and self.t - self.loiter_reached_t >= item[2]
        elif cmd == NAV_LOITER_TO_ALT:
            done = abs(alt - talt) < 5.0 and self.loiter_reached_t is not None
        if done:
            self._next_item()
        return roll, 0.0, None

    def _takeoff_item(self, n, e, alt, speed):
        """NAV_TAKEOFF: the TAKEOFF mode's run and climb to the item's altitude, then the next item."""
        roll, pitch, thr = self._takeoff(n, e, alt, speed, self.takeoff_alt - self.takeoff_start[2])
        if self.takeoff_stage == "done":
            self._next_item()
        return roll, pitch, thr

    # -- landing ---------------------------------------------------------------------------------------
    def _land(self, n: float, e: float, alt: float, speed: float):
        """NAV_LAND (AP_Landing slope): down the glide slope from the previous waypoint to the land point at
        the approach airspeed; flare at LAND_FLARE_ALT (or LAND_FLARE_SEC to touch-down): throttle off, wings
        level, sink at TECS_LAND_SINK; then roll out on the brakes and disarm after LAND_DISARMDELAY."""
        p, a = self.params.values, self.air
        tn, te, talt = self.nav_target
        on, oe, oalt = self.nav_origin
        land_speed = p["TECS_LAND_ARSPD"] if p["TECS_LAND_ARSPD"] > 0 else \
            0.5 * (p["AIRSPEED_MIN"] + p["AIRSPEED_CRUISE"])
        self.speed_target = land_speed
        height = alt - talt
        sink = a.vd
        if self.land_stage == "approach":
            leg = math.hypot(tn - on, te - oe)
            remaining = math.hypot(tn - n, te - e)
            slope = (oalt - talt) / leg if leg > 1.0 else 0.0
            self.height_target = talt + slope * min(remaining, leg)
            flare_alt = LATE_FLARE_ALT if self.fault["LATE_FLARE"] else p["LAND_FLARE_ALT"]
            timed = not self.fault["LATE_FLARE"] and sink > 0.1 and height / sink <= p["LAND_FLARE_SEC"]
            if height <= flare_alt or timed or not self.flying:
                self.land_stage = "flare"
                self.flare_pitch = a.pitch
                self.hold_course = math.atan2(a.ve, a.vn)
                self.say(SEVERITY_INFO, f"Flare {height:.1f}m sink={sink:.2f} speed={speed:.1f} dist={remaining:.1f}")
            else:
                roll = track_roll(p, n, e, a.vn, a.ve, (on, oe), (tn, te))
                pitch, thr = self._tecs(alt, speed)
                return roll, pitch, thr
        if self.land_stage == "flare":
            if not self.flying:
                self.land_stage = "rollout"
            else:
                # an exponential flare: the sink rate may be the height over LAND_FLARE_SEC, down to
                # TECS_LAND_SINK; the nose rises while the aircraft sinks faster
                sink_target = max(p["TECS_LAND_SINK"], height / max(p["LAND_FLARE_SEC"], 0.5))
                self.flare_pitch += FLARE_PITCH_GAIN * (sink - sink_target) * CONTROL_DT
                self.flare_pitch = clamp(self.flare_pitch, math.radians(p["LAND_PITCH_CD"] * 0.01),
                                         math.radians(p["LIM_PITCH_MAX"] * 0.01))
                return 0.0, self.flare_pitch, 0.0
        # roll-out: throttle off, brakes, nose wheel on the heading
        if self.land_complete_t is None and math.hypot(a.vn, a.ve) < LAND_STOPPED_SPEED:
            self.land_complete_t = self.t
        return 0.0, 0.0, 0.0
