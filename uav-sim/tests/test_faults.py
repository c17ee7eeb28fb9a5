"""Each fault drives its quantity out of the bound of its constraint; the same flight without it stays inside."""
from __future__ import annotations

import math

import pytest
from uav_sim_testkit import mavlink, of, yaw_rates_deg


def hover(g, seconds: float, mode: str = "GUIDED") -> list:
    if mode != "GUIDED":
        assert g.set_mode(mode) == mavlink.MAV_RESULT_ACCEPTED
    msgs = []
    for _ in range(int(seconds)):
        g.rc_throttle_mid()
        msgs += g.advance(1.0)
    return msgs


def takeoff_max_alt(g) -> float:
    return max(m.relative_alt / 1000 for m in of(g.takeoff(10.0, settle=15.0), "GLOBAL_POSITION_INT"))


def circle_max_yaw_rate(g) -> float:
    g.takeoff(10.0)
    return max(abs(r) for r in yaw_rates_deg(hover(g, 12, "CIRCLE")[-200:]))


def poshold_max_roll(g) -> float:
    g.takeoff(10.0)
    return max(abs(math.degrees(m.roll)) for m in of(hover(g, 8, "POSHOLD"), "ATTITUDE"))


def rangefinder_error(g) -> float:
    """|rangefinder - altitude| in level hover at 10 m (the sensor sits 0.1 m above the ground contact)."""
    msgs = g.takeoff(10.0) + hover(g, 3)
    rf = of(msgs, "DISTANCE_SENSOR")[-1].current_distance / 100
    alt = of(msgs, "GLOBAL_POSITION_INT")[-1].relative_alt / 1000
    return abs(rf - alt)


def battery_voltage_at_high_level(g) -> float:
    """Lowest voltage while the reported level is still above 50%."""
    msgs = g.takeoff(10.0) + hover(g, 90)
    volts = [m.voltage_battery / 1000 for m in of(msgs, "SYS_STATUS") if m.battery_remaining > 50]
    return min(volts)


def hover_max_groundspeed(g) -> float:
    g.takeoff(10.0)
    return max(m.groundspeed for m in of(hover(g, 30), "VFR_HUD"))


def hover_thrust(g) -> float:
    g.takeoff(10.0)
    return max(m.throttle for m in of(hover(g, 3), "VFR_HUD")) / 100


def hover_max_tilt(g) -> float:
    g.takeoff(10.0, settle=10.0)
    msgs = hover(g, 20, "POSHOLD")
    return max(max(abs(math.degrees(m.roll)), abs(math.degrees(m.pitch))) for m in of(msgs, "ATTITUDE"))


# fault, measured quantity, bound a fault-free flight keeps (and the fault breaks), and its sense
CASES = [
    ("TAKEOFF_OVERSHOOT", takeoff_max_alt, 11.0, "max"),
    ("CIRCLE_YAW_OVERSHOOT", circle_max_yaw_rate, 30.0, "max"),
    ("POSHOLD_ROLL_OSC", poshold_max_roll, 10.0, "max"),
    ("RNGFND_STUCK", rangefinder_error, 1.0, "max"),
    ("RNGFND_LIE", rangefinder_error, 1.0, "max"),
    ("BATT_CLIFF", battery_voltage_at_high_level, 10.5, "min"),
    ("GPS_GLITCH", hover_max_groundspeed, 3.0, "max"),
    ("MOTOR_WEAK", hover_thrust, 0.5, "max"),
    ("GUST", hover_max_tilt, 10.0, "max"),
]


@pytest.mark.parametrize("fault,measure,bound,sense", CASES, ids=[c[0] for c in CASES])
def test_FaultLeavesBoundAndFaultFreeStaysInside(gcs, fault, measure, bound, sense):
    clean = measure(gcs(seed=3))
    faulty = measure(gcs("--fault", fault, seed=3))
    inside = clean <= bound if sense == "max" else clean >= bound
    outside = faulty > bound if sense == "max" else faulty < bound
    assert inside, f"fault-free {measure.__name__} = {clean:.2f}, bound {sense} {bound}"
    assert outside, f"{fault}: {measure.__name__} = {faulty:.2f} stays inside {sense} {bound}"


def test_FaultSwitchesAtRunTimeByParameter(gcs):
    g = gcs(seed=3)
    g.takeoff(10.0)
    assert g.param_set("SIM_FLT_RF_LIE", 1) == 1
    g.advance(1.0)
    assert abs(g.last["DISTANCE_SENSOR"].current_distance / 100 - 8.0) < 0.5  # 0.5 * 10 m + 3 m


def test_BattVoltDriftReadsLowInDipsTheBatteryFailsafeFilters(gcs):
    """BATT_VOLT_DRIFT's readings break F03's 10.5 V once 3 % is drawn, in dips shorter than BATT_LOW_TIMER: the
    flight goes on without the low-battery failsafe (which would end a tester's episode)."""
    g = gcs("--fault", "BATT_VOLT_DRIFT", seed=3)
    msgs = g.takeoff(10.0) + hover(g, 60)
    volts = [m.voltage_battery / 1000 for m in of(msgs, "SYS_STATUS")]
    assert min(volts) < 10.5 < max(volts[-10:])
    assert not [t for t in g.texts if "Battery 1 is" in t]
    assert g.last["HEARTBEAT"].system_status == mavlink.MAV_STATE_ACTIVE
