"""ArduPlane parameters the simulated plane implements, with ArduPlane 4.5's names, units and defaults.

Every parameter here changes behaviour; a parameter the simulator would only store is left out, so that a
tester never sets a value that silently does nothing. ArduPlane 4.5 renamed TRIM_ARSPD_CM, ARSPD_FBW_MIN and
ARSPD_FBW_MAX to AIRSPEED_CRUISE, AIRSPEED_MIN and AIRSPEED_MAX; like 4.5 the simulator serves the new names only.
"""
from __future__ import annotations

from uav_sim.params import INT8, INT16, INT32, REAL32, ParamDef, ParamStore, vehicle_params
from uav_sim.vehicles.plane.faults import FAULTS

PLANE_DEFS = [
    # Identity and arming
    ParamDef("SYSID_THISMAV", 1, INT16, "MAVLink system id of the vehicle"),
    ParamDef("ARMING_CHECK", 1, INT32, "bitmask of pre-arm checks, 1 = all, 0 = none"),
    ParamDef("RC_OVERRIDE_TIME", 3, REAL32, "s an RC_CHANNELS_OVERRIDE value stays valid"),
    ParamDef("BATT_CAPACITY", 3300, INT32, "mAh, pack capacity used for the remaining level"),
    ParamDef("BATT_ARM_VOLT", 0, REAL32, "V below which arming is refused, 0 = no check"),
    # Airspeed
    ParamDef("AIRSPEED_CRUISE", 15, REAL32, "m/s target airspeed of the auto-throttle modes"),
    ParamDef("AIRSPEED_MIN", 9, INT16, "m/s lowest airspeed the auto-throttle modes fly"),
    ParamDef("AIRSPEED_MAX", 22, INT16, "m/s highest airspeed the auto-throttle modes fly"),
    ParamDef("ARSPD_USE", 1, INT8, "1 = TECS flies on the airspeed sensor, 0 = on a synthetic estimate"),
    ParamDef("MIN_GNDSPD_CM", 0, INT32, "cm/s lowest ground speed the navigation keeps (DO_CHANGE_SPEED type 1)"),
    # Attitude limits and controllers
    ParamDef("LIM_ROLL_CD", 4500, INT16, "cdeg, bank limit"),
    ParamDef("LIM_PITCH_MAX", 2000, INT16, "cdeg, nose-up limit"),
    ParamDef("LIM_PITCH_MIN", -2500, INT16, "cdeg, nose-down limit"),
    ParamDef("RLL2SRV_TCONST", 0.5, REAL32, "s, time constant of the roll angle loop"),
    ParamDef("PTCH2SRV_TCONST", 0.5, REAL32, "s, time constant of the pitch angle loop"),
    ParamDef("STAB_PITCH_DOWN", 2, REAL32, "deg of nose-down trim FBWA adds at zero throttle"),
    ParamDef("FBWB_CLIMB_RATE", 2, REAL32, "m/s climb at full pitch stick in FBWB and CRUISE"),
    ParamDef("KFF_RDDRMIX", 0.5, REAL32, "rudder fed with the aileron, for coordinated turns"),
    # Throttle
    ParamDef("THR_MAX", 100, INT8, "% highest throttle"),
    ParamDef("THR_MIN", 0, INT8, "% lowest throttle in flight"),
    ParamDef("TRIM_THROTTLE", 45, INT8, "% throttle of level flight at cruise airspeed (TECS feed-forward)"),
    ParamDef("THR_SLEWRATE", 100, INT8, "% per second the auto-throttle may change"),
    # TECS
    ParamDef("TECS_CLMB_MAX", 5, REAL32, "m/s highest climb rate"),
    ParamDef("TECS_SINK_MIN", 2, REAL32, "m/s sink rate at idle throttle and cruise airspeed"),
    ParamDef("TECS_SINK_MAX", 5, REAL32, "m/s highest sink rate"),
    ParamDef("TECS_TIME_CONST", 5, REAL32, "s, time constant of the height and speed loops"),
    ParamDef("TECS_PTCH_DAMP", 0.3, REAL32, "pitch damping of the energy-balance loop"),
    ParamDef("TECS_INTEG_GAIN", 0.3, REAL32, "integrator gain of the energy loops"),
    ParamDef("TECS_SPDWEIGHT", 1, REAL32, "0 = pitch holds height only, 2 = speed only, 1 = both"),
    ParamDef("TECS_LAND_ARSPD", -1, REAL32, "m/s approach airspeed, -1 = halfway between AIRSPEED_MIN and _CRUISE"),
    ParamDef("TECS_LAND_SINK", 0.25, REAL32, "m/s sink rate of the flare"),
    # Navigation
    ParamDef("NAVL1_PERIOD", 17, REAL32, "s, L1 period: larger tracks more gently"),
    ParamDef("NAVL1_DAMPING", 0.75, REAL32, "L1 damping ratio"),
    ParamDef("WP_RADIUS", 90, INT16, "m, a waypoint is reached within this distance (or once passed)"),
    ParamDef("WP_LOITER_RAD", 60, INT16, "m, loiter radius; negative loiters anticlockwise"),
    ParamDef("RTL_RADIUS", 0, INT16, "m, loiter radius at home, 0 = WP_LOITER_RAD"),
    ParamDef("ALT_HOLD_RTL", 10000, INT32, "cm above home RTL flies at, -1 = the current altitude"),
    # Take-off
    ParamDef("TKOFF_ALT", 50, REAL32, "m above the start the TAKEOFF mode climbs to"),
    ParamDef("TKOFF_DIST", 200, REAL32, "m ahead of the start where TAKEOFF loiters"),
    ParamDef("TKOFF_LVL_ALT", 10, REAL32, "m below which the wings are held level in take-off"),
    ParamDef("TKOFF_LVL_PITCH", 15, INT8, "deg of pitch of the take-off climb"),
    ParamDef("TKOFF_THR_MAX", 0, INT8, "% throttle of the take-off, 0 = THR_MAX"),
    ParamDef("TKOFF_ROTATE_SPD", 0, REAL32, "m/s airspeed at which the take-off run lifts the nose, 0 = AIRSPEED_MIN"),
    ParamDef("TKOFF_GND_PITCH", 5, REAL32, "deg of pitch demanded during the take-off run"),
    # Landing
    ParamDef("LAND_FLARE_ALT", 3, REAL32, "m above the ground where the flare starts"),
    ParamDef("LAND_FLARE_SEC", 2, REAL32, "s to touch-down at the current sink rate where the flare starts"),
    ParamDef("LAND_PITCH_CD", 157, INT16, "cdeg, lowest pitch of the flare"),
    ParamDef("LAND_DISARMDELAY", 20, INT8, "s on the ground after an automatic landing before disarming, 0 = never"),
    # Ground steering
    ParamDef("GROUND_STEER_ALT", 0, REAL32, "m below which the rudder steers the nose wheel, 0 = on the ground only"),
    ParamDef("STEER2SRV_P", 1.8, REAL32, "nose-wheel heading hold gain of the take-off and landing roll"),
]


def plane_params() -> ParamStore:
    return vehicle_params(PLANE_DEFS, FAULTS)
