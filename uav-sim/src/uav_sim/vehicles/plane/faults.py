"""Injectable faults of the plane: each is a defect a tester should find, off by default.

A fault is switched by its parameter (PARAM_SET ``SIM_FLT_...`` 1) or ``uav-sim --vehicle plane --fault NAME``.
uav-sim/README.md documents what each does and the bound a fault-free flight keeps.
"""
from __future__ import annotations

from uav_sim.vehicles import Fault

FAULTS = (
    Fault("PITOT_BIAS", "SIM_FLT_PITOT_B", "the airspeed sensor reads 6 m/s high: the plane flies slow"),
    Fault("PITOT_BLOCKED", "SIM_FLT_PITOT_BK", "the pitot tube ices over 30 s after take-off: the reading freezes"),
    Fault("FBWA_ROLL_LIMIT", "SIM_FLT_FBWA_RLL", "FBWA ignores LIM_ROLL_CD and banks to 70 deg at full stick"),
    Fault("LATE_FLARE", "SIM_FLT_LATE_FLR", "the landing flare starts at 0.3 m instead of LAND_FLARE_ALT"),
    Fault("TECS_PITCH_OSC", "SIM_FLT_TECS_OSC", "the TECS pitch loop oscillates: +-10 deg at 0.4 Hz"),
)

BY_NAME = {f.name: f for f in FAULTS}
