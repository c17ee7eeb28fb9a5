"""ArduCopter parameters the simulated copter implements, with ArduPilot's names, units and defaults (Copter 4.5).

Every parameter here changes behaviour; a parameter the simulator would only store is left out, so that a
tester never sets a value that silently does nothing. MAVLink limits names to 16 characters.
"""
from __future__ import annotations

from uav_sim.params import INT8, INT16, INT32, REAL32, ParamDef, ParamStore, vehicle_params
from uav_sim.vehicles.copter.faults import FAULTS

COPTER_DEFS = [
    # Identity and arming
    ParamDef("SYSID_THISMAV", 1, INT16, "MAVLink system id of the vehicle"),
    ParamDef("FRAME_CLASS", 1, INT8, "1 = quad, the only frame simulated: another refuses to arm"),
    ParamDef("FRAME_TYPE", 1, INT8, "1 = X, the only type simulated: another refuses to arm"),
    ParamDef("ARMING_CHECK", 1, INT32, "bitmask of pre-arm checks, 1 = all, 0 = none"),
    ParamDef("DISARM_DELAY", 10, INT8, "s landed with zero throttle before auto-disarm, 0 = never"),
    ParamDef("FS_CRASH_CHECK", 1, INT8, "1 = disarm when a crash is detected"),
    ParamDef("FS_GCS_ENABLE", 0, INT8, "GCS failsafe: 0 off, 1-3 RTL, 4-5 land (no heartbeat for FS_GCS_TIMEOUT)"),
    ParamDef("FS_GCS_TIMEOUT", 5, REAL32, "s without a HEARTBEAT from system 255 before the GCS failsafe"),
    ParamDef("RC_OVERRIDE_TIME", 3, REAL32, "s an RC_CHANNELS_OVERRIDE value stays valid"),
    # Battery monitor and failsafe
    ParamDef("BATT_MONITOR", 4, INT8, "4 = analog voltage and current, 0 = none (no battery telemetry or failsafe)"),
    ParamDef("BATT_CAPACITY", 3300, INT32, "mAh, pack capacity used for the remaining level"),
    ParamDef("BATT_ARM_VOLT", 0, REAL32, "V below which arming is refused, 0 = no check"),
    ParamDef("BATT_LOW_VOLT", 10.5, REAL32, "V, low failsafe threshold (after BATT_LOW_TIMER)"),
    ParamDef("BATT_CRT_VOLT", 0, REAL32, "V, critical failsafe threshold, 0 = off"),
    ParamDef("BATT_LOW_MAH", 0, REAL32, "mAh remaining for the low failsafe, 0 = off"),
    ParamDef("BATT_CRT_MAH", 0, REAL32, "mAh remaining for the critical failsafe, 0 = off"),
    ParamDef("BATT_LOW_TIMER", 10, INT8, "s the voltage must stay low before the failsafe"),
    ParamDef("BATT_FS_LOW_ACT", 0, INT8, "low failsafe action: 0 warn, 1 land, 2 RTL, 3 SmartRTL/RTL, 4 SmartRTL/land"),
    ParamDef("BATT_FS_CRT_ACT", 0, INT8, "critical failsafe action, as BATT_FS_LOW_ACT"),
    # Attitude controller
    ParamDef("ANGLE_MAX", 3000, INT16, "cdeg, maximum lean angle"),
    ParamDef("ATC_ANG_RLL_P", 4.5, REAL32, "roll angle P: rad/s per rad"),
    ParamDef("ATC_ANG_PIT_P", 4.5, REAL32, "pitch angle P"),
    ParamDef("ATC_ANG_YAW_P", 4.5, REAL32, "yaw angle P"),
    ParamDef("ATC_RAT_RLL_P", 0.135, REAL32, "roll rate P: motor output per rad/s"),
    ParamDef("ATC_RAT_RLL_I", 0.135, REAL32, "roll rate I"),
    ParamDef("ATC_RAT_RLL_D", 0.0036, REAL32, "roll rate D"),
    ParamDef("ATC_RAT_RLL_IMAX", 0.5, REAL32, "roll rate I limit"),
    ParamDef("ATC_RAT_PIT_P", 0.135, REAL32, "pitch rate P"),
    ParamDef("ATC_RAT_PIT_I", 0.135, REAL32, "pitch rate I"),
    ParamDef("ATC_RAT_PIT_D", 0.0036, REAL32, "pitch rate D"),
    ParamDef("ATC_RAT_PIT_IMAX", 0.5, REAL32, "pitch rate I limit"),
    ParamDef("ATC_RAT_YAW_P", 0.18, REAL32, "yaw rate P"),
    ParamDef("ATC_RAT_YAW_I", 0.018, REAL32, "yaw rate I"),
    ParamDef("ATC_RAT_YAW_IMAX", 0.5, REAL32, "yaw rate I limit"),
    ParamDef("ATC_RATE_Y_MAX", 0, REAL32, "deg/s yaw rate limit, 0 = none"),
    ParamDef("ATC_SLEW_YAW", 6000, REAL32, "cdeg/s, yaw slew rate of autonomous modes"),
    ParamDef("PILOT_Y_RATE", 202.5, REAL32, "deg/s yaw rate at full yaw stick"),
    # Position controller
    ParamDef("PSC_POSXY_P", 1.0, REAL32, "horizontal position P: m/s per m"),
    ParamDef("PSC_VELXY_P", 2.0, REAL32, "horizontal velocity P: m/s/s per m/s"),
    ParamDef("PSC_VELXY_I", 1.0, REAL32, "horizontal velocity I"),
    ParamDef("PSC_VELXY_D", 0.5, REAL32, "horizontal velocity D"),
    ParamDef("PSC_VELXY_IMAX", 1000, REAL32, "cm/s/s horizontal velocity I limit"),
    ParamDef("PSC_POSZ_P", 1.0, REAL32, "vertical position P"),
    ParamDef("PSC_VELZ_P", 5.0, REAL32, "vertical velocity P"),
    ParamDef("PSC_ACCZ_P", 0.5, REAL32, "vertical acceleration P: throttle per 1000 cm/s/s"),
    ParamDef("PSC_ACCZ_I", 1.0, REAL32, "vertical acceleration I"),
    ParamDef("PSC_ACCZ_IMAX", 800, REAL32, "vertical acceleration I limit, per-mille throttle"),
    ParamDef("MOT_THST_HOVER", 0.35, REAL32, "hover throttle estimate, 0..1"),
    ParamDef("MOT_SPIN_ARM", 0.10, REAL32, "motor output when armed and idle"),
    ParamDef("MOT_SPIN_MIN", 0.15, REAL32, "lowest motor output in flight"),
    ParamDef("MOT_SPIN_MAX", 0.95, REAL32, "highest motor output"),
    ParamDef("MOT_YAW_HEADROOM", 200, INT16, "per-mille motor output kept for yaw"),
    # Navigation speeds
    ParamDef("WPNAV_SPEED", 1000, REAL32, "cm/s horizontal speed of GUIDED/RTL"),
    ParamDef("WPNAV_SPEED_UP", 250, REAL32, "cm/s climb speed of GUIDED/RTL/take-off"),
    ParamDef("WPNAV_SPEED_DN", 150, REAL32, "cm/s descent speed of GUIDED/RTL"),
    ParamDef("WPNAV_ACCEL", 250, REAL32, "cm/s/s horizontal acceleration"),
    ParamDef("WPNAV_ACCEL_Z", 100, REAL32, "cm/s/s vertical acceleration"),
    ParamDef("LOIT_SPEED", 1250, REAL32, "cm/s maximum LOITER speed"),
    ParamDef("LOIT_BRK_ACCEL", 250, REAL32, "cm/s/s LOITER braking acceleration"),
    ParamDef("PILOT_SPEED_UP", 250, INT16, "cm/s climb at full throttle stick"),
    ParamDef("PILOT_SPEED_DN", 0, INT16, "cm/s descent at zero throttle stick, 0 = PILOT_SPEED_UP"),
    ParamDef("PILOT_ACCEL_Z", 250, INT16, "cm/s/s vertical acceleration of pilot-controlled climb"),
    ParamDef("THR_DZ", 100, INT16, "PWM dead zone around mid-throttle"),
    ParamDef("LAND_SPEED", 50, INT16, "cm/s descent speed of the final landing stage"),
    ParamDef("LAND_SPEED_HIGH", 0, INT16, "cm/s descent above LAND_ALT_LOW, 0 = WPNAV_SPEED_DN"),
    ParamDef("LAND_ALT_LOW", 1000, INT16, "cm, altitude where landing slows to LAND_SPEED"),
    ParamDef("RTL_ALT", 1500, INT32, "cm, return altitude, 0 = current"),
    ParamDef("RTL_ALT_FINAL", 0, INT16, "cm, final altitude over home, 0 = land"),
    ParamDef("RTL_CLIMB_MIN", 0, INT16, "cm, minimum climb before returning"),
    ParamDef("RTL_SPEED", 0, INT16, "cm/s return speed, 0 = WPNAV_SPEED"),
    ParamDef("RTL_LOIT_TIME", 5000, INT32, "ms hover over home before descending"),
    ParamDef("CIRCLE_RADIUS", 1000, REAL32, "cm circle radius"),
    ParamDef("CIRCLE_RATE", 20, REAL32, "deg/s circle rate, positive = clockwise"),
    ParamDef("GUID_TIMEOUT", 3, REAL32, "s a GUIDED velocity/attitude target stays valid"),
    # Sensors
    ParamDef("RNGFND1_TYPE", 100, INT8, "100 = SITL rangefinder, 0 = none"),
    ParamDef("RNGFND1_MIN_CM", 20, INT16, "cm, shortest range"),
    ParamDef("RNGFND1_MAX_CM", 4000, INT16, "cm, longest range"),
    ParamDef("RNGFND1_SCALING", 10, REAL32, "m per volt of the analog output"),
    ParamDef("RNGFND1_ORIENT", 25, INT8, "25 = downward"),
]


def copter_params() -> ParamStore:
    return vehicle_params(COPTER_DEFS, FAULTS)
