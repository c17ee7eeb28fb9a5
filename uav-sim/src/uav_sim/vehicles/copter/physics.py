"""Rigid-body quad-X physics and its battery draw, on plain floats (numpy on 3-vectors is slower in the hot loop).

Frames: NED world (north, east, down, metres from home), FRD body. Attitude is a unit quaternion (w, x, y, z)
body-to-world. One explicit (semi-implicit Euler) step of ``DT`` seconds; all randomness from the RNG passed in.
"""
from __future__ import annotations

from math import hypot, radians

# compiled: the C library's functions (and M_PI, which is math.pi), called as CPython's math module calls them;
# interpreted: that module's
from cython.cimports.libc.math import asin, atan2, cos, pi, sin, sqrt

from uav_sim.maths import quat_from_euler
from uav_sim.world import DT, GRAVITY

MASS = 1.5  # kg
ARM_LENGTH = 0.25  # m, centre to motor
INERTIA_XX = 0.015  # kg m^2
INERTIA_YY = 0.015  # kg m^2
INERTIA_ZZ = 0.025  # kg m^2
MOTOR_TAU = 0.025  # s, first-order motor/propeller lag
HOVER_OUTPUT = 0.46  # motor output (0..1) that holds the vehicle up; thrust is linear in output
THRUST_MAX = MASS * GRAVITY / (4.0 * HOVER_OUTPUT)  # N per motor at full output
YAW_TORQUE_PER_N = 0.1  # N m of propeller reaction torque per N of thrust
DRAG_LINEAR = 0.15  # N per m/s of air-relative velocity (rotor drag)
DRAG_QUADRATIC = 0.03  # N per (m/s)^2 (body drag)
ROT_DAMPING = 0.002  # N m per rad/s of aerodynamic rotational damping
IMPACT_TIPOVER_SPEED = 4.0  # m/s, vertical touchdown speed that tips the frame over
GROUND_FRICTION_DECEL = 6.0  # m/s/s, horizontal deceleration while resting on the ground
CURRENT_AT_HOVER = 14.0  # A drawn by all motors at hover output
CURRENT_AVIONICS = 0.6  # A drawn always
# Quad-X motors in ArduPilot order: (angle from the nose in deg, +1 counter-clockwise propeller)
MOTOR_LAYOUT = ((45.0, 1), (-135.0, 1), (-45.0, -1), (135.0, -1))
MOTOR_X = tuple(ARM_LENGTH * cos(radians(a)) for a, _ in MOTOR_LAYOUT)
MOTOR_Y = tuple(ARM_LENGTH * sin(radians(a)) for a, _ in MOTOR_LAYOUT)
MOTOR_DIR = tuple(d for _, d in MOTOR_LAYOUT)
MOTOR_X0, MOTOR_X1, MOTOR_X2, MOTOR_X3 = MOTOR_X
MOTOR_Y0, MOTOR_Y1, MOTOR_Y2, MOTOR_Y3 = MOTOR_Y
MOTOR_DIR0, MOTOR_DIR1, MOTOR_DIR2, MOTOR_DIR3 = MOTOR_DIR
MOTOR_LAG = DT / MOTOR_TAU  # fraction of the command error a motor closes per step


class Airframe:
    """The vehicle's true state and its rigid-body step."""

    def __init__(self) -> None:
        self.reset(0.0)

    def reset(self, yaw: float) -> None:
        self.pn = self.pe = self.pd = 0.0
        self.vn = self.ve = self.vd = 0.0
        self.qw, self.qx, self.qy, self.qz = quat_from_euler(0.0, 0.0, yaw)
        self.p = self.q = self.r = 0.0
        self.motor = [0.0, 0.0, 0.0, 0.0]  # lagged output 0..1
        self.motor_health = [1.0, 1.0, 1.0, 1.0]
        self.on_ground = True
        self.tipped_over = False
        self.touchdown_speed = 0.0
        # specific force in the body frame (what an accelerometer reads), m/s/s
        self.fx, self.fy, self.fz = 0.0, 0.0, -GRAVITY
        self._update_rotation()

    def _update_rotation(self) -> None:
        w, x, y, z = self.qw, self.qx, self.qy, self.qz
        self.r00 = 1 - 2 * (y * y + z * z)
        self.r01 = 2 * (x * y - w * z)
        self.r02 = 2 * (x * z + w * y)
        self.r10 = 2 * (x * y + w * z)
        self.r11 = 1 - 2 * (x * x + z * z)
        self.r12 = 2 * (y * z - w * x)
        self.r20 = 2 * (x * z - w * y)
        self.r21 = 2 * (y * z + w * x)
        self.r22 = 1 - 2 * (x * x + y * y)
        # once per rotation: the controllers, the rangefinder and the telemetry all read the angles every step
        self._euler = (atan2(self.r21, self.r22), asin(max(-1.0, min(1.0, -self.r20))),
                       atan2(self.r10, self.r00))

    def euler(self) -> tuple[float, float, float]:
        """Roll, pitch, yaw (rad) of the current attitude."""
        return self._euler

    def total_motor_output(self) -> float:
        m = self.motor
        return m[0] + m[1] + m[2] + m[3]

    def step(self, motor_cmd: list[float], wind_n: float, wind_e: float, wind_d: float) -> None:
        # unrolled over the four motors, in plain floats: this runs 200 times per vehicle second
        m = self.motor
        h0, h1, h2, h3 = self.motor_health
        c0, c1, c2, c3 = motor_cmd
        k = MOTOR_LAG
        m0, m1, m2, m3 = m[0], m[1], m[2], m[3]
        m0 += (c0 - m0) * k
        m1 += (c1 - m1) * k
        m2 += (c2 - m2) * k
        m3 += (c3 - m3) * k
        m[0], m[1], m[2], m[3] = m0, m1, m2, m3
        t0, t1, t2, t3 = m0 * THRUST_MAX * h0, m1 * THRUST_MAX * h1, m2 * THRUST_MAX * h2, m3 * THRUST_MAX * h3
        t_total = t0 + t1 + t2 + t3
        tau_x = -(MOTOR_Y0 * t0 + MOTOR_Y1 * t1 + MOTOR_Y2 * t2 + MOTOR_Y3 * t3)
        tau_y = MOTOR_X0 * t0 + MOTOR_X1 * t1 + MOTOR_X2 * t2 + MOTOR_X3 * t3
        tau_z = YAW_TORQUE_PER_N * (MOTOR_DIR0 * t0 + MOTOR_DIR1 * t1 + MOTOR_DIR2 * t2 + MOTOR_DIR3 * t3)

        # translational: thrust along -z body, drag on air-relative velocity
        an, ae, ad = self.vn - wind_n, self.ve - wind_e, self.vd - wind_d
        air = sqrt(an * an + ae * ae + ad * ad)
        drag = DRAG_LINEAR + DRAG_QUADRATIC * air
        fn = -self.r02 * t_total - drag * an
        fe = -self.r12 * t_total - drag * ae
        fd = -self.r22 * t_total - drag * ad
        acc_n, acc_e, acc_d = fn / MASS, fe / MASS, fd / MASS + GRAVITY

        # rotational: Euler's equations with aerodynamic damping
        p, q, r = self.p, self.q, self.r
        dp = (tau_x - ROT_DAMPING * p - (INERTIA_ZZ - INERTIA_YY) * q * r) / INERTIA_XX
        dq = (tau_y - ROT_DAMPING * q - (INERTIA_XX - INERTIA_ZZ) * p * r) / INERTIA_YY
        dr = (tau_z - ROT_DAMPING * 10 * r - (INERTIA_YY - INERTIA_XX) * p * q) / INERTIA_ZZ

        if self.on_ground:
            lift_off = -acc_d > 0.05 and not self.tipped_over
            if not lift_off:
                acc_d = 0.0
                self.vd = 0.0
                dp = dq = 0.0
                self.p = self.q = 0.0
                dr = 0.0
                self.r *= 0.5
                self._ground_friction()
                acc_n = acc_e = 0.0
            else:
                self.on_ground = False

        self.vn += acc_n * DT
        self.ve += acc_e * DT
        self.vd += acc_d * DT
        self.pn += self.vn * DT
        self.pe += self.ve * DT
        self.pd += self.vd * DT
        self.p += dp * DT
        self.q += dq * DT
        self.r += dr * DT

        if self.pd >= 0.0 and not self.on_ground:
            self._touch_down()

        # quaternion kinematics q' = q (x) (0, p, q, r) / 2
        w, x, y, z = self.qw, self.qx, self.qy, self.qz
        p, q, r = self.p * 0.5 * DT, self.q * 0.5 * DT, self.r * 0.5 * DT
        w, x, y, z = (w - x * p - y * q - z * r, x + w * p + y * r - z * q,
                      y + w * q - x * r + z * p, z + w * r + x * q - y * p)
        norm = 1.0 / sqrt(w * w + x * x + y * y + z * z)
        self.qw, self.qx, self.qy, self.qz = w * norm, x * norm, y * norm, z * norm
        self._update_rotation()

        # accelerometer: world acceleration minus gravity, rotated into the body frame
        sn, se, sd = acc_n, acc_e, acc_d - GRAVITY
        if self.on_ground:
            sn, se, sd = 0.0, 0.0, -GRAVITY
        self.fx = self.r00 * sn + self.r10 * se + self.r20 * sd
        self.fy = self.r01 * sn + self.r11 * se + self.r21 * sd
        self.fz = self.r02 * sn + self.r12 * se + self.r22 * sd

    def _ground_friction(self) -> None:
        speed = hypot(self.vn, self.ve)
        if speed <= GROUND_FRICTION_DECEL * DT:
            self.vn = self.ve = 0.0
        else:
            scale = 1.0 - GROUND_FRICTION_DECEL * DT / speed
            self.vn *= scale
            self.ve *= scale

    def _touch_down(self) -> None:
        self.touchdown_speed = self.vd
        self.pd = 0.0
        self.on_ground = True
        roll, pitch, yaw = self.euler()
        if self.vd > IMPACT_TIPOVER_SPEED:
            # the frame lands on an arm and rests on its side
            self.tipped_over = True
            roll = pi / 2
        else:
            roll = pitch = 0.0
        self.vd = 0.0
        self.p = self.q = self.r = 0.0
        self.qw, self.qx, self.qy, self.qz = quat_from_euler(roll, 0.0 if self.tipped_over else pitch, yaw)
        self._update_rotation()


def battery_current(motor_output_sum: float) -> float:
    """A drawn by the avionics and the four motors: electrical power grows with thrust^1.5, thrust is linear
    in output."""
    per_motor = motor_output_sum / 4.0
    return CURRENT_AVIONICS + CURRENT_AT_HOVER * (per_motor / HOVER_OUTPUT) ** 1.5
