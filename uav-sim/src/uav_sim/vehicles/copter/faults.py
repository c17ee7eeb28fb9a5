"""Injectable faults of the copter: each is a defect a tester should find, off by default.

A fault is switched by its parameter (PARAM_SET ``SIM_FLT_...`` 1) or the CLI flag ``--fault NAME``.
MAVLink parameter names hold 16 characters, so the parameter names are abbreviations of the fault names.
uav-sim/README.md documents what each does and the constraint that exposes it.
"""
from __future__ import annotations

from uav_sim.vehicles import Fault

FAULTS = (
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

BY_NAME = {f.name: f for f in FAULTS}

