"""ArduCopter-style cascaded controllers: position -> velocity -> acceleration -> lean angle -> rate -> motors.

Gains are read from the parameter table (ArduPilot's names and units) by ``Gains.load`` whenever a parameter
changes, so that the hot loop only reads attributes.
"""
from __future__ import annotations

from math import hypot, radians

# compiled: the C library's functions (and M_PI, which is math.pi), called as CPython's math module calls them;
# interpreted: that module's
from cython.cimports.libc.math import atan, cos, pi, sin

from uav_sim.maths import clamp, sqrt_controller, wrap_pi
from uav_sim.world import DT, GRAVITY

CM = 0.01  # m per cm
CDEG = radians(0.01)  # rad per centidegree
RATE_LIMIT_RP = radians(360.0)  # rad/s, roll/pitch rate demand limit of the angle controller
YAW_RATE_ERROR_FILTER_HZ = 0.0  # no error filter: the simulated gyro is clean enough
ACCEL_Z_ERROR_FILTER_HZ = 20.0  # PSC_ACCZ_FLTE default
ACCEL_XY_MAX = 9.0  # m/s/s horizontal acceleration limit before the lean-angle limit
OVERSPEED_GAIN_Z = 2.0  # POSCONTROL_OVERSPEED_GAIN_Z of ArduCopter's AC_PosControl
ACCEL_Z_DOWN_MAX = 7.5  # m/s/s, AC_PosControl::input_vel_accel_z's bound on a downward setpoint acceleration


class Gains:
    def load(self, params) -> None:
        g = params.values
        self.ang_rll_p = g["ATC_ANG_RLL_P"]
        self.ang_pit_p = g["ATC_ANG_PIT_P"]
        self.ang_yaw_p = g["ATC_ANG_YAW_P"]
        self.rat_rll = (g["ATC_RAT_RLL_P"], g["ATC_RAT_RLL_I"], g["ATC_RAT_RLL_D"], g["ATC_RAT_RLL_IMAX"])
        self.rat_pit = (g["ATC_RAT_PIT_P"], g["ATC_RAT_PIT_I"], g["ATC_RAT_PIT_D"], g["ATC_RAT_PIT_IMAX"])
        self.rat_yaw = (g["ATC_RAT_YAW_P"], g["ATC_RAT_YAW_I"], 0.0, g["ATC_RAT_YAW_IMAX"])
        self.yaw_rate_max = radians(g["ATC_RATE_Y_MAX"]) if g["ATC_RATE_Y_MAX"] > 0 else radians(360.0)
        self.angle_max = g["ANGLE_MAX"] * CDEG
        self.posxy_p = g["PSC_POSXY_P"]
        self.velxy_p, self.velxy_i, self.velxy_d = g["PSC_VELXY_P"], g["PSC_VELXY_I"], g["PSC_VELXY_D"]
        self.velxy_imax = g["PSC_VELXY_IMAX"] * CM
        self.posz_p, self.velz_p = g["PSC_POSZ_P"], g["PSC_VELZ_P"]
        self.accz_p, self.accz_i = g["PSC_ACCZ_P"], g["PSC_ACCZ_I"]
        self.accz_imax = g["PSC_ACCZ_IMAX"] / 1000.0
        self.hover = g["MOT_THST_HOVER"]
        self.spin_arm, self.spin_min, self.spin_max = g["MOT_SPIN_ARM"], g["MOT_SPIN_MIN"], g["MOT_SPIN_MAX"]
        self.yaw_headroom = g["MOT_YAW_HEADROOM"] / 1000.0


class RatePid:
    __slots__ = ("integrator", "last_error", "filtered_error")

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.integrator = 0.0
        self.last_error = 0.0
        self.filtered_error = 0.0

    def update(self, error: float, gains: tuple[float, float, float, float], integrate: bool,
               error_filter_hz: float = 0.0) -> float:
        p, i, d, imax = gains
        if error_filter_hz > 0.0:
            alpha = DT / (DT + 1.0 / (2.0 * pi * error_filter_hz))
            self.filtered_error += alpha * (error - self.filtered_error)
            error = self.filtered_error
        if integrate:
            self.integrator = clamp(self.integrator + error * i * DT, -imax, imax)
        derivative = (error - self.last_error) / DT
        self.last_error = error
        return p * error + self.integrator + d * derivative


class AttitudeController:
    """Angle P to rate demand, rate PID to normalised roll/pitch/yaw, then the quad-X mixer."""

    def __init__(self, gains: Gains) -> None:
        self.gains = gains
        self.roll_pid, self.pitch_pid, self.yaw_pid = RatePid(), RatePid(), RatePid()
        self.yaw_target = 0.0
        self.angle_error = 0.0  # rad, tilt error read by the crash check
        self.motor_cmd = [0.0, 0.0, 0.0, 0.0]

    def reset(self, yaw: float) -> None:
        self.roll_pid.reset()
        self.pitch_pid.reset()
        self.yaw_pid.reset()
        self.yaw_target = yaw
        self.angle_error = 0.0

    def rates_from_angles(self, roll_t: float, pitch_t: float, yaw_rate_ff: float, yaw_hold: bool,
                          roll: float, pitch: float, yaw: float) -> tuple[float, float, float]:
        """Body-rate demands for a lean-angle target and a yaw rate (or held yaw target)."""
        g = self.gains
        lim = g.angle_max
        roll_t, pitch_t = clamp(roll_t, -lim, lim), clamp(pitch_t, -lim, lim)
        self.yaw_target = wrap_pi(self.yaw_target + yaw_rate_ff * DT)
        e_roll, e_pitch = roll_t - roll, pitch_t - pitch
        e_yaw = wrap_pi(self.yaw_target - yaw) if yaw_hold else 0.0
        self.angle_error = hypot(e_roll, e_pitch)
        p_t = clamp(g.ang_rll_p * e_roll, -RATE_LIMIT_RP, RATE_LIMIT_RP)
        q_t = clamp(g.ang_pit_p * e_pitch, -RATE_LIMIT_RP, RATE_LIMIT_RP)
        r_t = clamp(g.ang_yaw_p * e_yaw + yaw_rate_ff, -g.yaw_rate_max, g.yaw_rate_max)
        # Euler-rate to body-rate for the yaw term, so that a yawing vehicle stays level
        cr, sr, cp = cos(roll), sin(roll), cos(pitch)
        return p_t - sin(pitch) * r_t, cr * q_t + sr * cp * r_t, -sr * q_t + cr * cp * r_t

    def mix(self, throttle: float, p_t: float, q_t: float, r_t: float, p: float, q: float, r: float,
            integrate: bool) -> list[float]:
        """Rate PIDs and the quad-X mixer; throttle 0..1 of the output range. Returns motor outputs 0..1."""
        g = self.gains
        roll_in = self.roll_pid.update(p_t - p, g.rat_rll, integrate)
        pitch_in = self.pitch_pid.update(q_t - q, g.rat_pit, integrate)
        yaw_in = self.yaw_pid.update(r_t - r, g.rat_yaw, integrate, YAW_RATE_ERROR_FILTER_HZ)
        roll_in, pitch_in = clamp(roll_in, -1.0, 1.0), clamp(pitch_in, -1.0, 1.0)
        # roll and pitch have priority: keep yaw inside the headroom, then shift throttle to fit
        yaw_lim = max(g.yaw_headroom, 0.5 - abs(roll_in) * 0.5 - abs(pitch_in) * 0.5)
        yaw_in = clamp(yaw_in, -yaw_lim, yaw_lim)
        m0 = throttle - 0.5 * roll_in + 0.5 * pitch_in + 0.5 * yaw_in  # front right, CCW
        m1 = throttle + 0.5 * roll_in - 0.5 * pitch_in + 0.5 * yaw_in  # back left, CCW
        m2 = throttle + 0.5 * roll_in + 0.5 * pitch_in - 0.5 * yaw_in  # front left, CW
        m3 = throttle - 0.5 * roll_in - 0.5 * pitch_in - 0.5 * yaw_in  # back right, CW
        hi, lo = max(m0, m1, m2, m3), min(m0, m1, m2, m3)
        shift = 0.0
        if hi > 1.0:
            shift = 1.0 - hi
        elif lo < 0.0:
            shift = -lo
        span = g.spin_max - g.spin_min
        out = self.motor_cmd
        for i, m in enumerate((m0, m1, m2, m3)):
            out[i] = g.spin_min + span * clamp(m + shift, 0.0, 1.0)
        return out

    def idle(self, spin: float) -> list[float]:
        out = self.motor_cmd
        for i in range(4):
            out[i] = spin
        return out


class PositionController:
    """Shaped targets and the horizontal/vertical PID cascade, producing lean angles and throttle."""

    def __init__(self, gains: Gains) -> None:
        self.gains = gains
        self.reset_xy(0.0, 0.0, 0.0, 0.0)
        self.reset_z(0.0, 0.0)

    # -- horizontal --------------------------------------------------------------------------------------
    def reset_xy(self, n: float, e: float, vn: float, ve: float) -> None:
        self.tn, self.te = n, e  # position setpoint (moves along the shaped path)
        self.tvn, self.tve = vn, ve  # velocity setpoint
        self.tan = self.tae = 0.0  # acceleration feed-forward of the setpoint
        self.vi_n = self.vi_e = 0.0
        self.last_ve_n = self.last_ve_e = 0.0

    def shape_xy_to(self, goal_n: float, goal_e: float, speed: float, accel: float) -> None:
        """Move the setpoint towards a goal position within a speed and acceleration."""
        dn, de = goal_n - self.tn, goal_e - self.te
        dist = hypot(dn, de)
        want = min(speed, sqrt_controller(dist, self.gains.posxy_p, accel)) if dist > 1e-6 else 0.0
        wn, we = (dn / dist * want, de / dist * want) if dist > 1e-6 else (0.0, 0.0)
        self.shape_xy_vel(wn, we, accel)

    def shape_xy_vel(self, want_n: float, want_e: float, accel: float) -> None:
        step = accel * DT
        dvn, dve = want_n - self.tvn, want_e - self.tve
        dv = hypot(dvn, dve)
        if dv > step:
            dvn, dve = dvn / dv * step, dve / dv * step
        self.tvn += dvn
        self.tve += dve
        self.tan, self.tae = dvn / DT, dve / DT
        self.tn += self.tvn * DT
        self.te += self.tve * DT

    def set_xy_target(self, n: float, e: float, vn: float, ve: float, an: float, ae: float) -> None:
        """Externally driven setpoint (CIRCLE): position with its feed-forward velocity and acceleration."""
        self.tn, self.te, self.tvn, self.tve, self.tan, self.tae = n, e, vn, ve, an, ae

    def lean_angles(self, n: float, e: float, vn: float, ve: float, yaw: float,
                    integrate: bool) -> tuple[float, float]:
        g = self.gains
        cmd_vn = self.tvn + g.posxy_p * (self.tn - n)
        cmd_ve = self.tve + g.posxy_p * (self.te - e)
        en, ee = cmd_vn - vn, cmd_ve - ve
        if integrate:
            self.vi_n = clamp(self.vi_n + en * g.velxy_i * DT, -g.velxy_imax, g.velxy_imax)
            self.vi_e = clamp(self.vi_e + ee * g.velxy_i * DT, -g.velxy_imax, g.velxy_imax)
        an = self.tan + g.velxy_p * en + self.vi_n + g.velxy_d * (en - self.last_ve_n) / DT * 0.02
        ae = self.tae + g.velxy_p * ee + self.vi_e + g.velxy_d * (ee - self.last_ve_e) / DT * 0.02
        self.last_ve_n, self.last_ve_e = en, ee
        a = hypot(an, ae)
        if a > ACCEL_XY_MAX:
            an, ae = an / a * ACCEL_XY_MAX, ae / a * ACCEL_XY_MAX
        return accel_to_lean(an, ae, yaw)

    # -- vertical (NED down is positive; targets here are altitude, up positive) -------------------------
    def reset_z(self, alt: float, climb: float) -> None:
        self.talt = alt
        self.tclimb = climb
        self.acc_i = 0.0
        self.acc_err = 0.0
        self.limit_z = 0.0  # +1: the last throttle was at its upper limit, -1: at its lower, 0: neither
        self.climb_err = 0.0  # the last commanded climb rate minus the measured one, m/s
        self.taccel_z = 0.0  # acceleration of the climb-rate setpoint in its last step, m/s/s (feed-forward)

    def shape_z_to(self, goal_alt: float, up: float, down: float, accel: float) -> None:
        err = goal_alt - self.talt
        want = clamp(sqrt_controller(err, self.gains.posz_p, accel), -down, up)
        self.shape_z_rate(want, accel, up, down)

    def shape_z_rate(self, want_climb: float, accel: float, up: float = 0.0, down: float = 0.0) -> None:
        """Move the climb-rate setpoint towards ``want_climb`` at ``accel``. A setpoint faster than the mode's
        limits (``up``, ``down`` m/s; 0: no limit), such as the climb or descent a mode inherits as it is entered,
        changes at ``accel`` times twice its speed over the limit (AC_PosControl::calculate_overspeed_gain), downwards
        at most ACCEL_Z_DOWN_MAX: a descent of 7 m/s entered into GUIDED stops within metres, not over the 25 m
        WPNAV_ACCEL_Z would take. While the throttle is at a limit and the vehicle lags the setpoint that way, the
        setpoint waits for it (AP_Math's update_pos_vel_accel with AC_PosControl's limit vector): a fast climb
        that the motors at idle brake more slowly than the setpoint would is stopped where the vehicle can stop,
        not overshot and flown back down."""
        gain = 1.0
        if down > 0.0 and self.tclimb < -down:
            gain = OVERSPEED_GAIN_Z * -self.tclimb / down
        elif up > 0.0 and self.tclimb > up:
            gain = OVERSPEED_GAIN_Z * self.tclimb / up
        rise = accel * gain * DT
        fall = min(accel * gain, ACCEL_Z_DOWN_MAX) * DT
        lagging = self.climb_err * self.limit_z > 0.0
        step = clamp(want_climb - self.tclimb, -fall, rise)
        if lagging and step * self.limit_z > 0.0:
            step = 0.0
        self.tclimb += step
        self.taccel_z = step / DT
        if not (lagging and self.tclimb * self.limit_z > 0.0):
            self.talt += self.tclimb * DT

    def throttle(self, alt: float, climb: float, accel_up: float, tilt_cos: float, integrate: bool) -> float:
        """Throttle 0..1 from the altitude setpoint; accel_up is the measured vertical acceleration."""
        g = self.gains
        cmd_climb = self.tclimb + g.posz_p * (self.talt - alt)
        accel_target = g.velz_p * (cmd_climb - climb) + self.taccel_z
        err_cmss = (accel_target - accel_up) * 100.0
        alpha = DT / (DT + 1.0 / (2.0 * pi * ACCEL_Z_ERROR_FILTER_HZ))
        self.acc_err += alpha * (err_cmss - self.acc_err)
        if integrate:
            self.acc_i = clamp(self.acc_i + self.acc_err * g.accz_i * DT * 0.001, -g.accz_imax, g.accz_imax)
        thr = (g.hover + g.accz_p * self.acc_err * 0.001 + self.acc_i) / max(tilt_cos, 0.5)
        self.climb_err = cmd_climb - climb
        self.limit_z = 1.0 if thr >= 1.0 else -1.0 if thr <= 0.0 else 0.0
        return clamp(thr, 0.0, 1.0)


def accel_to_lean(an: float, ae: float, yaw: float) -> tuple[float, float]:
    """Lean angles (roll, pitch) that produce a horizontal acceleration (m/s/s, NED) at a heading."""
    cy, sy = cos(yaw), sin(yaw)
    fwd = an * cy + ae * sy
    right = -an * sy + ae * cy
    pitch = atan(-fwd / GRAVITY)
    roll = atan(right * cos(pitch) / GRAVITY)
    return roll, pitch
