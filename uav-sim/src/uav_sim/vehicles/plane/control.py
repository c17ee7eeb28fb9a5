"""ArduPlane-style controllers: TECS (total energy: throttle holds the energy, pitch its balance between height
and speed), L1 lateral navigation (waypoints, lines, loiter circles) and the roll/pitch angle loops that turn
angle demands into surface deflections. They run at ArduPlane's 50 Hz loop rate; gains come from the parameters.
"""
from __future__ import annotations

import math

from uav_sim.maths import clamp, wrap_pi
from uav_sim.vehicles.plane.physics import PITCH_RATE_AUTHORITY, REFERENCE_AIRSPEED, ROLL_RATE_AUTHORITY
from uav_sim.world import GRAVITY

CONTROL_STEPS = 4  # physics steps per control update: 50 Hz, ArduPlane's SCHED_LOOP_RATE
ROLL_RATE_LIMIT = math.radians(75.0)  # rad/s, roll rate the angle loop may ask for
PITCH_RATE_LIMIT = math.radians(45.0)  # rad/s
SPEED_SCALE_MIN = 0.05  # lowest control-effectiveness estimate (never divide by a stopped airspeed)
SPEED_SCALE_MAX = 2.0
SPEED_RATE_MAX = 2.0  # m/s/s of airspeed change TECS asks for
UNDERSPEED_FRACTION = 0.9  # of AIRSPEED_MIN under which TECS gives all of pitch to speed
L1_MIN_DISTANCE = 20.0  # m, shortest L1 look-ahead
LATERAL_ACCEL_MAX = 3.0 * GRAVITY  # m/s/s


def speed_scale(airspeed: float) -> float:
    """Control effectiveness estimated from the measured airspeed (ArduPilot's speed scaling, squared)."""
    return clamp((airspeed / REFERENCE_AIRSPEED) ** 2, SPEED_SCALE_MIN, SPEED_SCALE_MAX)


def aileron_for(roll_target: float, roll: float, airspeed: float, tconst: float) -> float:
    """Aileron (-1..1) that rolls towards roll_target with the time constant RLL2SRV_TCONST."""
    rate = clamp((roll_target - roll) / max(tconst, 0.1), -ROLL_RATE_LIMIT, ROLL_RATE_LIMIT)
    return clamp(rate / (ROLL_RATE_AUTHORITY * speed_scale(airspeed)), -1.0, 1.0)


def elevator_for(pitch_target: float, pitch: float, airspeed: float, tconst: float) -> float:
    """Elevator (-1..1, positive nose up) that pitches towards pitch_target with PTCH2SRV_TCONST."""
    rate = clamp((pitch_target - pitch) / max(tconst, 0.1), -PITCH_RATE_LIMIT, PITCH_RATE_LIMIT)
    return clamp(rate / (PITCH_RATE_AUTHORITY * speed_scale(airspeed)), -1.0, 1.0)


def l1_distance(params, groundspeed: float) -> float:
    """ArduPilot's L1 look-ahead: damping * period * speed / pi."""
    return max(L1_MIN_DISTANCE, params["NAVL1_DAMPING"] * params["NAVL1_PERIOD"] * groundspeed / math.pi)


def l1_roll(params, eta: float, groundspeed: float, l1: float) -> float:
    """Bank angle of the L1 lateral acceleration 4 zeta^2 V^2 / L1 sin(eta)."""
    zeta = params["NAVL1_DAMPING"]
    accel = clamp(4.0 * zeta * zeta * groundspeed * groundspeed / l1 * math.sin(clamp(eta, -1.5, 1.5)),
                  -LATERAL_ACCEL_MAX, LATERAL_ACCEL_MAX)
    return math.atan(accel / GRAVITY)


def track_roll(params, n: float, e: float, vn: float, ve: float, a: tuple[float, float],
               b: tuple[float, float]) -> float:
    """Bank that follows the line from a to b (L1 point on the line, or b itself once closer than L1)."""
    speed = max(math.hypot(vn, ve), 1.0)
    l1 = l1_distance(params, speed)
    dn, de = b[0] - a[0], b[1] - a[1]
    length = math.hypot(dn, de)
    if length < 1e-3 or math.hypot(b[0] - n, b[1] - e) <= l1:
        target = b
    else:
        un, ue = dn / length, de / length
        along = (n - a[0]) * un + (e - a[1]) * ue
        cross = -(n - a[0]) * ue + (e - a[1]) * un
        ahead = math.sqrt(max(l1 * l1 - cross * cross, 0.0))
        along = clamp(along + ahead, 0.0, length)
        target = (a[0] + un * along, a[1] + ue * along)
    eta = wrap_pi(math.atan2(target[1] - e, target[0] - n) - math.atan2(ve, vn))
    return l1_roll(params, eta, speed, l1)


def loiter_roll(params, n: float, e: float, vn: float, ve: float, centre: tuple[float, float], radius: float,
                direction: int) -> float:
    """Bank that captures and flies a circle (direction +1 clockwise, -1 anticlockwise): the course steers
    onto the tangent, corrected by the radial error over half the L1 distance, plus the circle's own bank."""
    speed = max(math.hypot(vn, ve), 1.0)
    l1 = l1_distance(params, speed)
    rn, re = n - centre[0], e - centre[1]
    dist = math.hypot(rn, re)
    if dist > radius + 2.0 * l1:  # far away: head for the circle
        return track_roll(params, n, e, vn, ve, (n, e), centre)
    outward = math.atan2(re, rn)
    course = outward + direction * (math.pi / 2.0 + math.atan((dist - radius) / (0.5 * l1)))
    eta = wrap_pi(course - math.atan2(ve, vn))
    circle = direction * math.atan(speed * speed / (GRAVITY * max(radius, 1.0))) if dist > 0.5 * radius else 0.0
    return circle + l1_roll(params, eta, speed, l1)


class Tecs:
    """Total energy control: throttle from the specific total energy error, pitch from the energy balance."""

    def __init__(self) -> None:
        self.reset(0.0, 0.0, 0.0)

    def reset(self, height: float, airspeed: float, throttle: float) -> None:
        self.height_demand = height
        self.integ_throttle = 0.0
        self.integ_balance = 0.0
        self.throttle = throttle
        self.last_airspeed = airspeed
        self.speed_rate = 0.0

    def update(self, params, dt: float, height: float, climb: float, airspeed: float, height_target: float,
               speed_target: float, *, climb_max: float | None = None, sink_max: float | None = None,
               speed_weight: float | None = None, throttle_limits: tuple[float, float] | None = None,
               height_rate_demand: float | None = None) -> tuple[float, float]:
        """(pitch demand rad, throttle 0..1) towards a height (m) and airspeed (m/s); ``height_rate_demand``
        flies a sink or climb rate instead of a height (the flare)."""
        p = params
        g = GRAVITY
        tconst = max(p["TECS_TIME_CONST"], 1.0)
        climb_max = p["TECS_CLMB_MAX"] if climb_max is None else climb_max
        sink_max = p["TECS_SINK_MAX"] if sink_max is None else sink_max
        weight = p["TECS_SPDWEIGHT"] if speed_weight is None else speed_weight
        thr_min, thr_max = throttle_limits or (p["THR_MIN"] / 100.0, p["THR_MAX"] / 100.0)
        speed_target = clamp(speed_target, p["AIRSPEED_MIN"], p["AIRSPEED_MAX"])
        # measured speed rate, low-passed
        rate = (airspeed - self.last_airspeed) / dt
        self.last_airspeed = airspeed
        self.speed_rate += (rate - self.speed_rate) * min(1.0, dt / 0.5)
        if height_rate_demand is None:
            # the height demand moves towards the target no faster than the climb and sink limits
            step = clamp(height_target - self.height_demand, -sink_max * dt, climb_max * dt)
            self.height_demand += step
            rate_demand = clamp((self.height_demand - height) / tconst + step / dt, -sink_max, climb_max)
        else:
            self.height_demand = height
            rate_demand = height_rate_demand
        if airspeed < UNDERSPEED_FRACTION * p["AIRSPEED_MIN"] and height_rate_demand is None:
            weight = 2.0  # underspeed: pitch for speed only, whatever the height does
        speed_rate_demand = clamp((speed_target - airspeed) / (0.5 * tconst), -SPEED_RATE_MAX, SPEED_RATE_MAX)
        w_speed, w_height = clamp(weight, 0.0, 1.0), clamp(2.0 - weight, 0.0, 1.0)
        spe_err = g * (self.height_demand - height)
        ske_err = 0.5 * (speed_target * speed_target - airspeed * airspeed)
        spe_rate_dem, ske_rate_dem = g * rate_demand, airspeed * speed_rate_demand
        spe_rate, ske_rate = g * climb, airspeed * self.speed_rate
        # throttle: total energy
        ste_rate_range = g * (p["TECS_CLMB_MAX"] + p["TECS_SINK_MIN"])
        k_ste = 1.0 / (tconst * ste_rate_range)
        ste_err = spe_err + ske_err
        ste_rate_err = spe_rate_dem + ske_rate_dem - spe_rate - ske_rate
        feed_forward = p["TRIM_THROTTLE"] / 100.0 + (spe_rate_dem + ske_rate_dem) / ste_rate_range * (thr_max - thr_min)
        self.integ_throttle = clamp(self.integ_throttle + ste_err * p["TECS_INTEG_GAIN"] * dt * k_ste, -0.3, 0.3)
        throttle = feed_forward + (ste_err + 0.5 * ste_rate_err) * k_ste + self.integ_throttle
        slew = p["THR_SLEWRATE"] / 100.0 * dt if p["THR_SLEWRATE"] > 0 else 1.0
        throttle = clamp(clamp(throttle, self.throttle - slew, self.throttle + slew), thr_min, thr_max)
        if throttle in (thr_min, thr_max):
            self.integ_throttle -= ste_err * p["TECS_INTEG_GAIN"] * dt * k_ste  # no wind-up against a limit
        self.throttle = throttle
        # pitch: energy balance between height and speed
        seb_err = spe_err * w_height - ske_err * w_speed
        seb_rate_dem = spe_rate_dem * w_height - ske_rate_dem * w_speed
        seb_rate_err = seb_rate_dem - (spe_rate * w_height - ske_rate * w_speed)
        gain_inv = max(airspeed, 1.0) * tconst * g
        pitch_max, pitch_min = p["LIM_PITCH_MAX"] * 0.01, p["LIM_PITCH_MIN"] * 0.01
        self.integ_balance = clamp(self.integ_balance + seb_err * p["TECS_INTEG_GAIN"] * dt,
                                   math.radians(pitch_min) * gain_inv, math.radians(pitch_max) * gain_inv)
        pitch = (seb_err + seb_rate_dem * tconst + seb_rate_err * p["TECS_PTCH_DAMP"] * tconst
                 + self.integ_balance) / gain_inv
        return clamp(pitch, math.radians(pitch_min), math.radians(pitch_max)), throttle
