"""Injectable faults of the copter: each is a defect a tester should find, off by default.

A fault is switched by its parameter (PARAM_SET ``SIM_FLT_...`` 1) or the CLI flag ``--fault NAME``.
MAVLink parameter names hold 16 characters, so the parameter names are abbreviations of the fault names.
uav-sim/README.md documents what each does and the constraint that exposes it.

The deep faults (``DEEP_FAULTS``) stay latent until a condition on the flight's state and history holds;
:class:`DeepFaults` keeps that history and computes their effect for the vehicle's loop.
"""
from __future__ import annotations

import math

from uav_sim.vehicles import Fault
from uav_sim.vehicles.base import SEVERITY_DEBUG
from uav_sim.world import DT

SHALLOW_FAULTS = (
    Fault("TAKEOFF_OVERSHOOT", "SIM_FLT_TKOF_OS", "take-off climbs 40% (at least 4 m) above the target altitude"),
    Fault("CIRCLE_YAW_OVERSHOOT", "SIM_FLT_CIRC_YAW", "CIRCLE commands three times the circle's yaw rate"),
    Fault("POSHOLD_ROLL_OSC", "SIM_FLT_PH_ROLL", "POSHOLD adds a 15 deg, 0.8 Hz roll oscillation"),
    Fault("RNGFND_STUCK", "SIM_FLT_RF_STUCK", "the rangefinder keeps reporting the distance it read when enabled"),
    Fault("RNGFND_LIE", "SIM_FLT_RF_LIE", "the rangefinder reports half the true distance plus 3 m"),
    Fault("BATT_CLIFF", "SIM_FLT_BATCLIFF", "the pack holds 15% of BATT_CAPACITY: voltage collapses at a high level"),
    Fault("GPS_GLITCH", "SIM_FLT_GPS_GLT", "from 10 s after boot, every 20 s the position estimate jumps 25 m north for 5 s"),
    Fault("MOTOR_WEAK", "SIM_FLT_MOT_WEAK", "motor 1 gives 55% of its thrust"),
    Fault("GUST", "SIM_FLT_GUST", "gusts of 10-14 m/s from random directions, every 4-8 s"),
)

# -- deep faults: latent until a condition on the flight's state and history holds ----------------------------
# Each is modelled on a class of real autopilot defect (shared-models/ArduCopter/faults.json cites the issue).
# The triggers read only vehicle state and its history (mode entered at which speed, climb rate, altitude,
# distance from home, heading change, time airborne, battery level), never the name of a flight event.
DEEP_FAULTS = (
    Fault("POSHOLD_ENTRY_SINK", "SIM_FLT_PH_SINK",
          "POSHOLD entered at 2 m/s or more: the altitude target sinks 1.5 m/s for 5 s (not below 1.5 m)"),
    Fault("LOITER_CLIMB_CARRY", "SIM_FLT_LT_CLIMB",
          "LOITER or CIRCLE entered while climbing 0.5 m/s or more: the climb carries on at 1.5 m/s for 5 s"),
    Fault("LAND_ENTRY_PLUNGE", "SIM_FLT_LD_FAST",
          "LAND entered at 2.5 m/s or more: it descends 3 m/s faster than LAND_SPEED while above 1.5 m"),
    Fault("YAW_WINDUP_CW", "SIM_FLT_YAW_WIND",
          "after 300 deg of clockwise heading change not undone anticlockwise: GUIDED and ALT_HOLD creep 15 deg/s"),
    Fault("AIRBORNE_YAW_DRIFT", "SIM_FLT_YAW_DRFT", "after 40 s airborne: the POSHOLD heading drifts at 12 deg/s"),
    Fault("CLIMB_CEILING", "SIM_FLT_CEILING",
          "above 25 m a GUIDED climb target turns into a 1 m/s descent"),
    Fault("BATT_SAG_WOBBLE", "SIM_FLT_BAT_WOB",
          "once 4 % of BATT_CAPACITY is drawn: ALT_HOLD adds a 28 deg, 0.5 Hz roll oscillation"),
    Fault("FAR_DESCENT_CLIMB", "SIM_FLT_FAR_DSC",
          "35 m or more from home: a GUIDED descent target climbs instead"),
    Fault("HIGH_LEFT_TURN_WOBBLE", "SIM_FLT_TURN_HI",
          "above 18 m, yawing left faster than 15 deg/s adds a 25 deg, 1.5 Hz roll oscillation"),
    Fault("CIRCLE_HIGH_FAST_SPIN", "SIM_FLT_CIRC_HI",
          "CIRCLE entered above 12 m at 2 m/s or more: the nose spins 50 deg/s faster than the circle"),
    Fault("ALTHOLD_CLIMB_CARRY", "SIM_FLT_AH_CARRY",
          "ALT_HOLD entered climbing or descending 0.5 m/s or more: it carries on that way at 1.5 m/s for 5 s"),
    Fault("FAR_LOW_POSHOLD_ROLL", "SIM_FLT_FAR_LOW",
          "POSHOLD 20 m or more from home and below 8 m: a 16 deg, 0.7 Hz roll oscillation"),
    Fault("RNGFND_HIGH_DROPOUT", "SIM_FLT_RF_HIGH",
          "after 10 s in all above 9 m: the rangefinder reads 30 % of the distance"),
    Fault("BATT_VOLT_DRIFT", "SIM_FLT_BAT_VDR",
          "once 3 % of BATT_CAPACITY is drawn: the measured voltage reads 2.5 V low for 2 s in every 5 s"),
)

FAULTS = SHALLOW_FAULTS + DEEP_FAULTS
BY_NAME = {f.name: f for f in FAULTS}

ENTRY_SPEED = 2.0  # m/s of groundspeed at a mode's entry above which the entry defects trigger
CARRY_SECONDS = 5.0  # s a carried (or sunk) vertical speed lasts after the mode's entry
FLOOR_ALT = 1.5  # m above home under which no fault drives the vehicle further down
WINDUP_RAD = math.radians(300.0)  # clockwise heading change after which YAW_WINDUP_CW's integrator saturates
TURN_RATE_LEFT = math.radians(-15.0)  # rad/s, the body yaw rate of a left turn (HIGH_LEFT_TURN_WOBBLE)
RF_HIGH_ALT = 9.0  # m above which RNGFND_HIGH_DROPOUT's driver counts its long-range readings
VOLT_DIP_S, VOLT_DIP_PERIOD = 2.0, 5.0  # s: BATT_VOLT_DRIFT's voltage sense reads low for VOLT_DIP_S of every
# VOLT_DIP_PERIOD (an intermittent sense, as PX4 26819's battery driver's sporadic low readings). Each dip is
# shorter than BATT_LOW_TIMER (10 s), so the low-voltage failsafe filters it out as that timer is meant to: the
# defect is a wrong reading a tester's constraint sees, not a failsafe that ends every long flight.
ANNOUNCE_HOLD = 1.0  # s a fault stays announced active after its condition last held: the vehicle takes about
# that long to answer the end of an effect (a drifted altitude target, a roll oscillation)
ANNOUNCE_PREFIX = "SIM fault "
"""STATUSTEXT ``SIM fault <NAME> on`` / ``... off`` (DEBUG severity): the benchmark's ground truth of when a deep
fault's effect was active (aitester.benchmark), as Magma's canaries report a triggered bug. The tester's agents
do not observe it."""


class DeepFaults:
    """The history the deep faults read (updated every physics step while one of them is on) and their effect:
    a drift of the altitude target (``z_rate``, m/s), a roll oscillation (``roll_amp`` rad at ``roll_hz``) and
    a yaw-rate bias (``yaw_bias``, rad/s, with the heading hold dropped when ``yaw_free``) that :meth:`steer`
    adds to the attitude targets, and the rangefinder reading of :meth:`rangefinder`."""

    def __init__(self) -> None:
        self.on: frozenset[str] = frozenset()
        self.reset()

    def reset(self) -> None:
        self.mode = ""
        self.entered_t = 0.0
        self.entry_speed = 0.0  # m/s of groundspeed when the current mode was entered
        self.entry_climb = 0.0  # m/s of climb rate then
        self.entry_alt = 0.0
        self.airborne_s = 0.0
        self.high_s = 0.0  # s spent above RF_HIGH_ALT
        self.cw_run = 0.0  # rad: one-sided cumulative clockwise heading change (anticlockwise turns undo it)
        self.last_yaw: float | None = None
        self.z_rate = self.roll_amp = self.roll_hz = self.yaw_bias = 0.0
        self.yaw_free = False  # the heading is not held: the yaw rate is the feed-forward alone
        self.announced: set[str] = set()  # faults announced active (ANNOUNCE_PREFIX ... on) and not yet off
        self.last_active: dict[str, float] = {}  # vehicle s at which each fault's condition last held

    def switch(self, enabled: dict[str, bool]) -> None:
        self.on = frozenset(f.name for f in DEEP_FAULTS if enabled[f.name])

    def update(self, v) -> None:
        """Record one step of the flight of copter ``v``, set the effects of the faults whose condition holds and
        announce the faults whose effect started or ended (:data:`ANNOUNCE_PREFIX`)."""
        active = self._apply(v)
        if active or self.announced:
            self._announce(v, active)

    def _announce(self, v, active: set[str]) -> None:
        for name in sorted(active):
            self.last_active[name] = v.t
            if name not in self.announced:
                self.announced.add(name)
                v.say(SEVERITY_DEBUG, f"{ANNOUNCE_PREFIX}{name} on")
        for name in sorted(self.announced - active):
            if v.t - self.last_active[name] >= ANNOUNCE_HOLD:
                self.announced.discard(name)
                v.say(SEVERITY_DEBUG, f"{ANNOUNCE_PREFIX}{name} off")

    def _apply(self, v) -> set[str]:
        """Set the effects of the faults whose condition holds; returns the names of those faults."""
        a = v.air
        n, e, alt = v.est_pos()
        speed, climb = math.hypot(a.vn, a.ve), -a.vd
        mode = v.MODE_NAMES[v.mode]
        if mode != self.mode:
            self.mode, self.entered_t = mode, v.t
            self.entry_speed, self.entry_climb, self.entry_alt = speed, climb, alt
        yaw = a.euler()[2]
        if self.last_yaw is not None:
            self.cw_run = max(0.0, self.cw_run + math.remainder(yaw - self.last_yaw, 2 * math.pi))
        self.last_yaw = yaw
        flying = v.armed and not v.land_complete
        if flying:
            self.airborne_s += DT
        if alt > RF_HIGH_ALT:
            self.high_s += DT
        self.z_rate = self.roll_amp = self.yaw_bias = 0.0
        self.yaw_free = False
        on = self.on
        active = {name for name, holds in (("RNGFND_HIGH_DROPOUT", self._rf_dropout()),
                                           ("BATT_VOLT_DRIFT", self._volt_drift(v))) if holds}
        if not flying:
            return active
        since = v.t - self.entered_t
        fresh = since < CARRY_SECONDS
        home = math.hypot(n, e)
        z = 0.0
        if "POSHOLD_ENTRY_SINK" in on and mode == "POSHOLD" and fresh and self.entry_speed >= ENTRY_SPEED:
            z -= 1.5
            active.add("POSHOLD_ENTRY_SINK")
        if ("LOITER_CLIMB_CARRY" in on and mode in ("LOITER", "CIRCLE") and fresh and self.entry_climb >= 0.5):
            z += 1.5
            active.add("LOITER_CLIMB_CARRY")
        if "LAND_ENTRY_PLUNGE" in on and mode == "LAND" and self.entry_speed >= 2.5:
            z -= 3.0
            active.add("LAND_ENTRY_PLUNGE")
        if "ALTHOLD_CLIMB_CARRY" in on and mode == "ALT_HOLD" and fresh and abs(self.entry_climb) >= 0.5:
            z += math.copysign(1.5, self.entry_climb)
            active.add("ALTHOLD_CLIMB_CARRY")
        tclimb = v.pos.tclimb
        if "CLIMB_CEILING" in on and mode == "GUIDED" and alt > 25.0 and tclimb > 0.3:
            z -= tclimb + 1.0  # the target climb's own integration is undone, then 1 m/s down
            active.add("CLIMB_CEILING")
        if "FAR_DESCENT_CLIMB" in on and mode == "GUIDED" and home >= 35.0 and tclimb < -0.3:
            z -= 2.0 * tclimb  # the descent's sign flips
            active.add("FAR_DESCENT_CLIMB")
        self.z_rate = z if z > 0.0 or alt > FLOOR_ALT else 0.0
        v.pos.talt += self.z_rate * DT
        if "YAW_WINDUP_CW" in on and mode in ("GUIDED", "ALT_HOLD") and self.cw_run >= WINDUP_RAD:
            self.yaw_bias += math.radians(15.0)
            active.add("YAW_WINDUP_CW")
        if "AIRBORNE_YAW_DRIFT" in on and mode == "POSHOLD" and self.airborne_s >= 40.0:
            self.yaw_bias += math.radians(12.0)
            active.add("AIRBORNE_YAW_DRIFT")
        if ("CIRCLE_HIGH_FAST_SPIN" in on and mode == "CIRCLE" and self.entry_alt > 12.0
                and self.entry_speed >= ENTRY_SPEED):
            self.yaw_bias += math.radians(50.0)
            self.yaw_free = True  # the circle's own pull of the nose to the centre is lost with it
            active.add("CIRCLE_HIGH_FAST_SPIN")
        drawn_mah = v.battery.consumed_ah * 1000.0
        if "BATT_SAG_WOBBLE" in on and mode == "ALT_HOLD" and drawn_mah > 0.04 * v.params.values["BATT_CAPACITY"]:
            self.roll_amp, self.roll_hz = math.radians(28.0), 0.5
            active.add("BATT_SAG_WOBBLE")
        if "HIGH_LEFT_TURN_WOBBLE" in on and alt > 18.0 and a.r < TURN_RATE_LEFT:
            self.roll_amp, self.roll_hz = math.radians(25.0), 1.5
            active.add("HIGH_LEFT_TURN_WOBBLE")
        if "FAR_LOW_POSHOLD_ROLL" in on and mode == "POSHOLD" and home >= 20.0 and alt < 8.0:
            self.roll_amp, self.roll_hz = math.radians(16.0), 0.7
            active.add("FAR_LOW_POSHOLD_ROLL")
        return active

    def _rf_dropout(self) -> bool:
        return "RNGFND_HIGH_DROPOUT" in self.on and self.high_s >= 10.0

    def _volt_drift(self, v) -> bool:
        drawn_mah = v.battery.consumed_ah * 1000.0
        return ("BATT_VOLT_DRIFT" in self.on and drawn_mah > 0.03 * v.params.values["BATT_CAPACITY"]
                and v.t % VOLT_DIP_PERIOD < VOLT_DIP_S)

    def rangefinder(self, distance: float) -> float:
        """The rangefinder's reading (m) of the true ``distance``, RNGFND_HIGH_DROPOUT applied."""
        if self._rf_dropout():
            return 0.3 * distance
        return distance

    def voltage(self, v) -> float:
        """The battery monitor's voltage (V) of copter ``v``, BATT_VOLT_DRIFT applied."""
        if self._volt_drift(v):
            return v.battery.voltage - 2.5
        return v.battery.voltage

    def steer(self, t: float, roll_t: float, yaw_rate: float, yaw_hold: bool) -> tuple[float, float, bool]:
        """The roll target (rad), yaw-rate feed-forward (rad/s) and heading hold of the loop, the active faults
        applied."""
        if self.roll_amp:
            roll_t += self.roll_amp * math.sin(2.0 * math.pi * self.roll_hz * t)
        return roll_t, yaw_rate + self.yaw_bias, yaw_hold and not self.yaw_free

