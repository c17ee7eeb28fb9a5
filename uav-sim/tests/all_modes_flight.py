"""A copter flight through every flight mode, in turbulence and gusts with faults on, for comparing the compiled
step with the interpreted one (test_compiled_step.py): prints, per phase, the mode flown, the altitude and a
digest of the vehicle's whole state at every physics step.

    python all_modes_flight.py [--interpreted]
"""
from __future__ import annotations

import hashlib
import json
import sys

from uav_sim import compiled

FAULTS = ("SIM_FLT_GUST", "SIM_FLT_GPS_GLT", "SIM_FLT_TKOF_OS", "SIM_FLT_PH_ROLL",
          "SIM_FLT_YAW_WIND", "SIM_FLT_BAT_VDR", "SIM_FLT_RF_HIGH", "SIM_FLT_AH_CARRY")
"""Shallow faults that act on the loop (gusts, a weak motor, GPS glitches, the take-off overshoot, POSHOLD's roll)
and deep faults that steer it, read the rangefinder and the battery."""
THROTTLE, ROLL, PITCH, YAW = 2, 0, 1, 3  # indices of the transmitter's channels


def phases(v, modes):
    """(name, what to do at the phase's start, vehicle seconds to fly it)."""
    def sticks(roll=1500, pitch=1500, throttle=1500, yaw=1500):
        def apply():
            v.rc[ROLL], v.rc[PITCH], v.rc[THROTTLE], v.rc[YAW] = roll, pitch, throttle, yaw
        return apply

    def mode(name, *then):
        def apply():
            if not v.set_mode(modes[name]):
                raise RuntimeError(f"mode {name} refused")
            for action in then:
                action()
        return apply

    def all_of(*actions):
        return lambda: [a() for a in actions]

    return (
        ("GUIDED on the ground", mode("GUIDED"), 5.0),
        ("take-off", lambda: v.arm() and v.takeoff(12.0) or (_ for _ in ()).throw(RuntimeError("no take-off")), 14.0),
        ("GUIDED position", lambda: v.guided_position(25.0, -15.0, 18.0), 12.0),
        ("GUIDED velocity, yaw rate", lambda: v.guided_velocity(2.0, 1.0, -0.5, yaw_rate=0.4), 6.0),
        ("GUIDED attitude", lambda: v.guided_attitude(0.1, -0.05, 1.0, 0.55), 3.0),
        ("CONDITION_YAW", lambda: v.guided_position(20.0, -10.0, 16.0) and v.condition_yaw(90, 30, 1, True), 6.0),
        ("LOITER, sticks", mode("LOITER", sticks(roll=1700, pitch=1350, throttle=1600, yaw=1600)), 6.0),
        ("POSHOLD", mode("POSHOLD", sticks(roll=1400, pitch=1600)), 6.0),
        ("ALT_HOLD", mode("ALT_HOLD", sticks(roll=1550, throttle=1400, yaw=1300)), 6.0),
        ("FLIP", all_of(sticks(), mode("FLIP")), 4.0),
        ("STABILIZE", all_of(sticks(throttle=1560, roll=1580), mode("STABILIZE")), 4.0),
        ("DRIFT", all_of(sticks(throttle=1560, roll=1650, pitch=1400), mode("DRIFT")), 4.0),
        ("BRAKE", all_of(sticks(), mode("BRAKE")), 4.0),
        ("CIRCLE", mode("CIRCLE"), 15.0),
        ("RTL", mode("RTL"), 45.0),
        ("GUIDED after RTL", all_of(mode("GUIDED"), lambda: v.arm() and v.takeoff(6.0)), 10.0),
        ("LAND", mode("LAND"), 20.0),
    )


def main() -> int:
    if "--interpreted" in sys.argv[1:]:
        compiled.run_interpreted()
    from uav_sim.vehicles import vehicle_class
    from uav_sim.world import DT, Home

    v = vehicle_class("copter")(Home(-35.363261, 149.165230, 584.0, 353.0))
    for name, value in (("SIM_SEED", 11), ("SIM_WIND_SPD", 4), ("SIM_WIND_TURB", 1.5), ("RNGFND1_TYPE", 1),
                        *((fault, 1) for fault in FAULTS)):
        v.params.set(name, value)
    v.on_params_changed()
    v.reboot()
    modes = {name: number for number, name in v.MODE_NAMES.items()}
    report = {"not_current": compiled.not_current(), "phases": []}
    for name, start, seconds in phases(v, modes):
        start()
        digest = hashlib.sha256()
        for _ in range(round(seconds / DT)):
            v.step()
            digest.update(compiled.state(v))
        report["phases"].append({"phase": name, "mode": v.MODE_NAMES[v.mode], "armed": v.armed,
                                 "alt": round(-v.air.pd, 2), "texts": len(v.texts), "digest": digest.hexdigest()})
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
