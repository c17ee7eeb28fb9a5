"""Small numeric helpers of the controllers of every vehicle (ArduPilot's names where it has them)."""
from __future__ import annotations

# compiled: the C library's functions (and M_PI, which is math.pi), called as CPython's math module calls them;
# interpreted: that module's
from cython.cimports.libc.math import cos, pi, sin, sqrt


def wrap_pi(a: float) -> float:
    return (a + pi) % (2.0 * pi) - pi


def clamp(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


def sqrt_controller(error: float, p: float, accel: float) -> float:
    """ArduPilot's sqrt_controller: linear P near the target, constant deceleration beyond."""
    if accel <= 0.0 or p <= 0.0:
        return error * p
    linear = accel / (p * p)
    if error > linear:
        return sqrt(2.0 * accel * (error - linear / 2.0))
    if error < -linear:
        return -sqrt(2.0 * accel * (-error - linear / 2.0))
    return error * p


def quat_from_euler(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    cr, sr = cos(roll / 2), sin(roll / 2)
    cp, sp = cos(pitch / 2), sin(pitch / 2)
    cy, sy = cos(yaw / 2), sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)
