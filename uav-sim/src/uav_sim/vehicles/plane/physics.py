"""Fixed-wing flight physics: a point mass under lift, drag, side force, thrust and gravity, with attitude dynamics
driven by the control surfaces, on plain floats, in fixed steps of the length the vehicle passes in.

Frames: NED world (north, east, down, metres from home), FRD body. Attitude is kept as Euler angles (roll, pitch,
yaw) whose rates follow the surfaces through a first-order lag, scaled by dynamic pressure; the nose weathercocks
into the relative wind, so a turn shows a little sideslip while the velocity swings round. The wing has a linear
lift curve up to the stall and loses lift beyond it (with a nose-down moment); drag is the parabolic polar. On the
ground a tricycle undercarriage holds the wings level and the nose wheel down until the elevator can lift it,
steers with the rudder, and rolls with friction (more with the brakes on). All in SI units.
"""
from __future__ import annotations

import math

from uav_sim.world import GRAVITY

MASS = 2.0  # kg
WING_AREA = 0.45  # m^2
AIR_DENSITY = 1.225  # kg/m^3, ISA sea level (the field is low enough not to matter)
CL_ZERO = 0.25  # lift coefficient at zero angle of attack (wing incidence and camber)
CL_ALPHA = 5.0  # per rad, lift-curve slope
ALPHA_STALL = math.radians(14.0)  # angle of attack of the maximum lift coefficient
CL_STALL_DROP = 2.5  # per rad beyond the stall: how fast lift falls off
CL_POST_STALL_MIN = 0.6  # lift coefficient a deep-stalled wing keeps
CD_ZERO = 0.06  # parasite drag coefficient
CD_INDUCED = 0.05  # induced drag factor k in CD = CD0 + k CL^2
CD_STALL = 1.0  # per rad beyond the stall: separated-flow drag
CY_BETA = 0.8  # per rad, side-force coefficient of sideslip
THRUST_STATIC = 24.0  # N at full throttle, standing
PROP_PITCH_SPEED = 35.0  # m/s of forward speed at which the propeller stops giving thrust
MOTOR_TAU = 0.15  # s, first-order lag of the motor and propeller
SURFACE_TAU = 0.08  # s, lag of the attitude rates behind the surfaces (servo and airframe inertia)
ROLL_RATE_AUTHORITY = math.radians(180.0)  # rad/s of roll rate at full aileron and the reference airspeed
PITCH_RATE_AUTHORITY = math.radians(90.0)  # rad/s of pitch rate at full elevator and the reference airspeed
YAW_RATE_AUTHORITY = math.radians(40.0)  # rad/s of yaw rate at full rudder and the reference airspeed
REFERENCE_AIRSPEED = 15.0  # m/s at which the surfaces have the authority above
EFFECTIVENESS_MAX = 2.0  # control effectiveness (dynamic pressure over the reference) is capped here
WEATHERCOCK_RATE = 6.0  # rad/s of yaw rate per rad of sideslip at the reference airspeed
STALL_PITCH_DOWN = 3.0  # rad/s of nose-down pitch rate per rad of angle of attack beyond the stall
NOSE_WHEEL_LOAD = math.radians(35.0)  # rad/s of pitch rate the weight on the nose wheel resists rotation with
TAIL_STRIKE_PITCH = math.radians(15.0)  # the tail touches the runway at this pitch
WHEELBASE = 0.4  # m, nose wheel to main wheels
STEER_ANGLE_MAX = math.radians(30.0)  # nose-wheel angle at full rudder
ROLLING_FRICTION = 0.04  # rolling resistance coefficient of the wheels
BRAKE_FRICTION = 0.35  # added friction coefficient with the brakes fully on
IMPACT_CRASH_SPEED = 4.0  # m/s of vertical speed at touch-down that collapses the undercarriage
MIN_AERO_SPEED = 0.5  # m/s under which the airflow gives no usable angles
QBAR_REFERENCE = 0.5 * AIR_DENSITY * REFERENCE_AIRSPEED ** 2


def lift_coefficient(alpha: float) -> float:
    """Linear up to the stall (either side), then falling towards what a stalled wing keeps."""
    if -ALPHA_STALL <= alpha <= ALPHA_STALL:
        return CL_ZERO + CL_ALPHA * alpha
    sign = 1.0 if alpha > 0 else -1.0
    peak = CL_ZERO + CL_ALPHA * ALPHA_STALL * sign
    beyond = abs(alpha) - ALPHA_STALL
    return sign * max(CL_POST_STALL_MIN, abs(peak) - CL_STALL_DROP * beyond)


class Airframe:
    """The aircraft's true state and its step."""

    def __init__(self) -> None:
        self.reset(0.0)

    def reset(self, yaw: float) -> None:
        self.pn = self.pe = self.pd = 0.0
        self.vn = self.ve = self.vd = 0.0
        self.roll = self.pitch = 0.0
        self.yaw = yaw
        self.roll_rate = self.pitch_rate = self.yaw_rate = 0.0  # Euler-angle rates, rad/s
        self.p = self.q = self.r = 0.0  # body rates, rad/s
        self.throttle = 0.0  # lagged motor output 0..1
        self.motor = [0.0]
        self.alpha = self.beta = 0.0
        self.airspeed = 0.0  # m/s, true airspeed
        self.on_ground = True
        self.crashed = False
        self.touchdown_speed = 0.0  # m/s down at the last touch-down
        self.fx, self.fy, self.fz = 0.0, 0.0, -GRAVITY  # specific force in the body frame, m/s/s
        self._update_rotation()

    def _update_rotation(self) -> None:
        cr, sr = math.cos(self.roll), math.sin(self.roll)
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        self.r00, self.r01, self.r02 = cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy
        self.r10, self.r11, self.r12 = cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy
        self.r20, self.r21, self.r22 = -sp, sr * cp, cr * cp

    def euler(self) -> tuple[float, float, float]:
        return self.roll, self.pitch, self.yaw

    def total_motor_output(self) -> float:
        return self.throttle

    def step(self, dt: float, aileron: float, elevator: float, rudder: float, throttle: float, brake: float,
             wind_n: float, wind_e: float, wind_d: float) -> None:
        """One step of dt s with the surfaces (-1..1, positive rolls right, pitches up, yaws right), throttle
        and brake (0..1) held, in the wind (m/s NED)."""
        self.throttle += (throttle - self.throttle) * dt / MOTOR_TAU
        self.motor[0] = self.throttle
        an, ae, ad = self.vn - wind_n, self.ve - wind_e, self.vd - wind_d
        speed = math.sqrt(an * an + ae * ae + ad * ad)
        self.airspeed = speed
        # body axes in the world frame: x = (r00, r10, r20), y = (r01, r11, r21), z = (r02, r12, r22)
        u = an * self.r00 + ae * self.r10 + ad * self.r20
        v = an * self.r01 + ae * self.r11 + ad * self.r21
        w = an * self.r02 + ae * self.r12 + ad * self.r22
        qbar = 0.5 * AIR_DENSITY * speed * speed
        fn = fe = 0.0
        fd = MASS * GRAVITY
        if speed > MIN_AERO_SPEED:
            alpha = math.atan2(w, u)
            beta = math.asin(max(-1.0, min(1.0, v / speed)))
            cl = lift_coefficient(alpha)
            stalled = max(0.0, abs(alpha) - ALPHA_STALL)
            cd = CD_ZERO + CD_INDUCED * cl * cl + CD_STALL * stalled
            ux, uy, uz = an / speed, ae / speed, ad / speed
            # lift is perpendicular to the relative wind, in the plane of symmetry: body y cross the wind
            lx = self.r11 * uz - self.r21 * uy
            ly = self.r21 * ux - self.r01 * uz
            lz = self.r01 * uy - self.r11 * ux
            norm = math.sqrt(lx * lx + ly * ly + lz * lz)
            if norm > 1e-6:
                lx, ly, lz = lx / norm, ly / norm, lz / norm
            lift, drag, side = qbar * WING_AREA * cl, qbar * WING_AREA * cd, -qbar * WING_AREA * CY_BETA * beta
            fn += lift * lx - drag * ux + side * self.r01
            fe += lift * ly - drag * uy + side * self.r11
            fd += lift * lz - drag * uz + side * self.r21
        else:
            alpha = beta = 0.0
        self.alpha, self.beta = alpha, beta
        thrust = THRUST_STATIC * self.throttle * self.throttle * max(0.0, 1.0 - max(u, 0.0) / PROP_PITCH_SPEED)
        fn += thrust * self.r00
        fe += thrust * self.r10
        fd += thrust * self.r20
        acc_n, acc_e, acc_d = fn / MASS, fe / MASS, fd / MASS

        # attitude: the rates follow the surfaces, with authority growing with dynamic pressure
        eff = min(qbar / QBAR_REFERENCE, EFFECTIVENESS_MAX)
        want_roll = aileron * ROLL_RATE_AUTHORITY * eff
        want_pitch = elevator * PITCH_RATE_AUTHORITY * eff
        if abs(alpha) > ALPHA_STALL and not self.on_ground:
            want_pitch -= math.copysign(STALL_PITCH_DOWN * (abs(alpha) - ALPHA_STALL), alpha)
        cos_pitch = max(math.cos(self.pitch), 0.1)
        want_yaw = (WEATHERCOCK_RATE * beta * eff + rudder * YAW_RATE_AUTHORITY * eff) / cos_pitch

        if self.on_ground:
            acc_n, acc_e, acc_d, want_roll, want_pitch, want_yaw = self._ground(
                dt, acc_n, acc_e, acc_d, want_pitch, rudder, brake)

        lag = dt / SURFACE_TAU
        self.roll_rate += (want_roll - self.roll_rate) * lag
        self.pitch_rate += (want_pitch - self.pitch_rate) * lag
        self.yaw_rate += (want_yaw - self.yaw_rate) * (lag if not self.on_ground else 1.0)
        self.roll = (self.roll + self.roll_rate * dt + math.pi) % (2.0 * math.pi) - math.pi
        pitch = self.pitch + self.pitch_rate * dt
        self.pitch = -1.5 if pitch < -1.5 else 1.5 if pitch > 1.5 else pitch
        self.yaw = (self.yaw + self.yaw_rate * dt + math.pi) % (2.0 * math.pi) - math.pi
        if self.on_ground:
            self.roll, self.roll_rate = 0.0, 0.0
            if self.pitch <= 0.0 and self.pitch_rate <= 0.0:
                self.pitch, self.pitch_rate = 0.0, 0.0
            self.pitch = min(self.pitch, TAIL_STRIKE_PITCH)

        self.vn += acc_n * dt
        self.ve += acc_e * dt
        self.vd += acc_d * dt
        if self.on_ground:
            self._roll_along()
        self.pn += self.vn * dt
        self.pe += self.ve * dt
        self.pd += self.vd * dt
        if self.pd >= 0.0 and not self.on_ground:
            self._touch_down()
        self._update_rotation()
        sr, cr = math.sin(self.roll), math.cos(self.roll)
        sp, cp = math.sin(self.pitch), math.cos(self.pitch)
        self.p = self.roll_rate - self.yaw_rate * sp
        self.q = self.pitch_rate * cr + self.yaw_rate * sr * cp
        self.r = -self.pitch_rate * sr + self.yaw_rate * cr * cp
        # accelerometer: world acceleration less gravity, in the body frame
        sn, se, sd = acc_n, acc_e, acc_d - GRAVITY
        self.fx = self.r00 * sn + self.r10 * se + self.r20 * sd
        self.fy = self.r01 * sn + self.r11 * se + self.r21 * sd
        self.fz = self.r02 * sn + self.r12 * se + self.r22 * sd

    def _ground(self, dt, acc_n, acc_e, acc_d, want_pitch, rudder, brake):
        """On the wheels: the runway carries what the wing does not, the wheels steer and roll."""
        if acc_d < 0.0 and not self.crashed:  # the wing lifts more than the weight: airborne
            self.on_ground = False
            return acc_n, acc_e, acc_d, 0.0, want_pitch, self.yaw_rate
        normal = acc_d  # m/s/s the runway pushes up with
        speed = self.vn * math.cos(self.yaw) + self.ve * math.sin(self.yaw)  # along the nose
        decel = (ROLLING_FRICTION + BRAKE_FRICTION * brake) * normal
        if self.crashed:
            decel = 3.0 * GRAVITY
        # friction opposes the roll and can stop it, never reverse it
        drive = acc_n * math.cos(self.yaw) + acc_e * math.sin(self.yaw)
        if abs(speed) > decel * dt:
            acc_along = drive - math.copysign(decel, speed)
        elif abs(drive) > decel:
            acc_along = drive - math.copysign(decel, drive)
        else:
            acc_along = -speed / dt
        acc_n, acc_e = acc_along * math.cos(self.yaw), acc_along * math.sin(self.yaw)
        want_pitch -= NOSE_WHEEL_LOAD
        yaw_rate = speed * math.tan(rudder * STEER_ANGLE_MAX) / WHEELBASE
        self.vd = 0.0
        return acc_n, acc_e, 0.0, 0.0, want_pitch, yaw_rate

    def _roll_along(self) -> None:
        """Wheels do not slide sideways: the ground velocity lies along the heading."""
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        along = self.vn * cy + self.ve * sy
        self.vn, self.ve = along * cy, along * sy
        self.vd = 0.0
        self.pd = 0.0

    def _touch_down(self) -> None:
        self.touchdown_speed = self.vd
        self.pd = 0.0
        self.on_ground = True
        if self.vd > IMPACT_CRASH_SPEED:
            self.crashed = True
        self.vd = 0.0
        self.roll, self.roll_rate = 0.0, 0.0
        self.pitch = max(0.0, min(self.pitch, TAIL_STRIKE_PITCH))
