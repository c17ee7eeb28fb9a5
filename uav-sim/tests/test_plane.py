"""The embedded ArduPlane (``uav-sim --vehicle plane``) over a real socket: its MAVLink identity, a whole AUTO
mission from take-off to auto-disarm, pitot airspeed in wind, determinism, and each plane fault against the bound
a fault-free flight keeps."""
from __future__ import annotations

import math

import pytest
from uav_sim_testkit import Gcs, mavlink, of

PLANE = ("--vehicle", "plane")
ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
REL_ALT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT


def plane(gcs, *args: str, seed: int = 3) -> Gcs:
    return gcs(*PLANE, *args, seed=seed)


def take_off(g: Gcs, settle: float = 30.0) -> list:
    """TAKEOFF mode from the runway to TKOFF_ALT (50 m), then its loiter."""
    g.advance(5.0)
    assert g.set_mode("TAKEOFF") == ACCEPTED
    assert g.arm() == ACCEPTED
    return g.advance(settle)


def fly(g: Gcs, seconds: float, roll: int = 1500, throttle: int = 1500) -> list:
    """Fly on for ``seconds`` with the sticks held (overrides refreshed within RC_OVERRIDE_TIME)."""
    msgs = []
    for _ in range(int(seconds)):
        g.m.mav.rc_channels_override_send(1, 1, roll, 1500, throttle, 1500, 65535, 65535, 65535, 65535)
        msgs += g.advance(1.0)
    return msgs


def home_of(g: Gcs) -> tuple[float, float]:
    """(lat, lon) of HOME_POSITION, which the simulator sends once it has a position."""
    home = g.last.get("HOME_POSITION") or g.wait(lambda m: m.get_type() == "HOME_POSITION", "HOME_POSITION")
    return home.latitude / 1e7, home.longitude / 1e7


def upload(g: Gcs, items: list[tuple[int, float, float, float, float]]) -> None:
    """Upload (command, param1, lat, lon, alt above home) items after the home item, as a GCS does."""
    rows = [(mavlink.MAV_CMD_NAV_WAYPOINT, 0.0, *home_of(g), 0.0)] + items
    g.m.mav.mission_count_send(1, 1, len(rows))
    for seq, (cmd, p1, lat, lon, alt) in enumerate(rows):
        g.wait(lambda m: m.get_type() == "MISSION_REQUEST" and m.seq == seq, f"MISSION_REQUEST {seq}")
        g.m.mav.mission_item_int_send(1, 1, seq, REL_ALT, cmd, 0, 1, p1, 0, 0, 0, int(lat * 1e7), int(lon * 1e7),
                                      alt)
    ack = g.wait(lambda m: m.get_type() == "MISSION_ACK", "MISSION_ACK")
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED


def offset(lat: float, lon: float, north: float, east: float) -> tuple[float, float]:
    radius = 6378137.0
    return (lat + math.degrees(north / radius),
            lon + math.degrees(east / (radius * math.cos(math.radians(lat)))))


def test_PlaneSpeaksAsArduPlane(gcs):
    g = plane(gcs)
    hb = g.wait(lambda m: m.get_type() == "HEARTBEAT", "HEARTBEAT")
    assert hb.type == mavlink.MAV_TYPE_FIXED_WING and hb.custom_mode == 0  # MANUAL
    assert g.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == ACCEPTED
    version = g.wait(lambda m: m.get_type() == "AUTOPILOT_VERSION", "AUTOPILOT_VERSION").flight_sw_version
    assert version >> 8 == (4 << 16) | (5 << 8) | 7
    assert g.arm() == mavlink.MAV_RESULT_FAILED  # no home yet
    g.advance(1.0)
    assert "Arm: AHRS: waiting for home" in g.texts
    g.advance(5.0)
    assert g.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 3) == mavlink.MAV_RESULT_FAILED  # TRAINING: not simulated
    g.advance(0.1)
    assert "No such mode 3" in g.texts
    assert g.param_set("LIM_ROLL_CD", 200) == 200
    assert g.arm() == mavlink.MAV_RESULT_FAILED
    g.advance(0.1)
    assert "Arm: LIM_ROLL_CD too small (200)" in g.texts
    g.param_set("LIM_ROLL_CD", 4500)
    assert g.arm() == ACCEPTED
    g.advance(0.1)
    assert "Throttle armed" in g.texts
    assert g.command(mavlink.MAV_CMD_DO_CHANGE_SPEED, 0, 18, -1) == mavlink.MAV_RESULT_FAILED  # MANUAL
    assert g.command(mavlink.MAV_CMD_DO_LAND_START) == mavlink.MAV_RESULT_FAILED  # no landing sequence


def test_AutoMissionTakesOffFliesLandsAndDisarms(gcs):
    g = plane(gcs)
    g.advance(5.0)
    lat, lon = home_of(g)
    upload(g, [(mavlink.MAV_CMD_NAV_TAKEOFF, 10.0, 0.0, 0.0, 40.0),
               (mavlink.MAV_CMD_NAV_WAYPOINT, 0.0, *offset(lat, lon, 500.0, 0.0), 40.0),
               (mavlink.MAV_CMD_NAV_LOITER_TURNS, 1.0, *offset(lat, lon, 500.0, 300.0), 40.0),
               (mavlink.MAV_CMD_DO_LAND_START, 0.0, 0.0, 0.0, 0.0),
               (mavlink.MAV_CMD_NAV_WAYPOINT, 0.0, *offset(lat, lon, 300.0, 200.0), 30.0),
               (mavlink.MAV_CMD_NAV_LAND, 0.0, lat, lon, 0.0)])
    assert g.set_mode("AUTO") == ACCEPTED
    assert g.arm() == ACCEPTED
    msgs = []
    for _ in range(30):
        msgs += g.advance(10.0)
        if not g.last["HEARTBEAT"].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
            break
    texts = " | ".join(g.texts)
    assert "Takeoff to" in texts and "Reached waypoint #2" in texts and "Flare" in texts, texts
    assert texts.index("waypoint #2") < texts.index("Reached waypoint #5"), "after one turn round #3, on to #5"
    assert g.texts[-2:] == ["Throttle disarmed", "Auto disarmed"]  # Plane::disarm_if_autoland_complete
    gpi = of(msgs, "GLOBAL_POSITION_INT")
    assert max(m.relative_alt for m in gpi) / 1000 > 38.0
    last = gpi[-1]
    assert abs(last.relative_alt) < 200  # mm: on the runway
    north = math.radians(last.lat / 1e7 - lat) * 6378137.0
    east = math.radians(last.lon / 1e7 - lon) * 6378137.0 * math.cos(math.radians(lat))
    assert math.hypot(north, east) < 150.0, "landed near the land point (after its roll-out)"
    assert g.last["HEARTBEAT"].system_status == mavlink.MAV_STATE_STANDBY


def test_TaxiSteersWithTheRudderAndBrakesAtIdle(gcs):
    g = plane(gcs)
    g.advance(5.0)
    assert g.arm() == ACCEPTED  # MANUAL
    rolled = fly(g, 6, throttle=1300)
    start = of(rolled, "VFR_HUD")[0].heading
    for _ in range(6):
        g.m.mav.rc_channels_override_send(1, 1, 1500, 1500, 1300, 1800, 65535, 65535, 65535, 65535)
        rolled += g.advance(1.0)
    turned = (of(rolled, "VFR_HUD")[-1].heading - start) % 360
    assert 20 < turned < 180, f"right rudder turned the nose wheel {turned} deg"
    assert max(m.relative_alt for m in of(rolled, "GLOBAL_POSITION_INT")) < 100  # mm: still on the wheels
    stopped = fly(g, 5, throttle=1000)
    last = of(stopped, "GLOBAL_POSITION_INT")[-1]
    assert math.hypot(last.vx, last.vy) == 0, "the brakes hold it at idle"


def test_PitotReadsAirspeedNotGroundspeedInWind(gcs):
    g = plane(gcs, seed=5)
    g.param_set("SIM_WIND_SPD", 6.0)
    take_off(g)
    assert g.set_mode("LOITER") == ACCEPTED
    hud = of(fly(g, 40), "VFR_HUD")[40:]
    ground = [m.groundspeed for m in hud]
    assert max(ground) - min(ground) > 8.0, "a loiter in 6 m/s of wind flies 12 m/s faster downwind"
    assert all(abs(m.airspeed - 15.0) < 3.0 for m in hud), "TECS holds AIRSPEED_CRUISE through the air"


def _trajectory(g: Gcs) -> list[tuple]:
    g.param_set("SIM_WIND_SPD", 3.0)
    g.param_set("SIM_WIND_TURB", 2.0)  # seeded turbulence
    msgs = take_off(g, settle=20.0)
    assert g.set_mode("CIRCLE") == ACCEPTED
    msgs += fly(g, 5)
    return [(m.time_boot_ms, m.lat, m.lon, m.relative_alt, m.vx, m.vy) for m in of(msgs, "GLOBAL_POSITION_INT")]


def test_SameSeedSameFlightAcrossProcessesAndReboots(gcs):
    first = plane(gcs, seed=7)
    a = _trajectory(first)
    assert first.command(mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1) == ACCEPTED
    del first.last["SYSTEM_TIME"]  # vehicle time restarted at zero
    again = _trajectory(first)
    b = _trajectory(plane(gcs, seed=7))
    c = _trajectory(plane(gcs, seed=8))
    assert len(a) > 200
    assert a == again == b
    assert a != c


def airspeed_error_loitering(g: Gcs) -> float:
    """Largest |pitot airspeed - ground speed| in calm air over a loiter and a speed change."""
    take_off(g, settle=35.0)
    assert g.set_mode("GUIDED") == ACCEPTED
    assert g.command(mavlink.MAV_CMD_DO_CHANGE_SPEED, 0, 20, -1) == ACCEPTED
    return max(abs(m.airspeed - m.groundspeed) for m in of(fly(g, 25), "VFR_HUD"))


def fbwa_max_roll(g: Gcs) -> float:
    take_off(g)
    assert g.set_mode("FBWA") == ACCEPTED
    return max(abs(math.degrees(m.roll)) for m in of(fly(g, 6, roll=2000), "ATTITUDE"))


def touchdown_sink_rate(g: Gcs) -> float:
    """Highest sink rate (m/s) in the last 0.3 m above the runway of an automatic landing: the touch-down."""
    g.advance(5.0)
    lat, lon = home_of(g)
    upload(g, [(mavlink.MAV_CMD_DO_LAND_START, 0.0, 0.0, 0.0, 0.0),
               (mavlink.MAV_CMD_NAV_WAYPOINT, 0.0, *offset(lat, lon, 350.0, 0.0), 30.0),
               (mavlink.MAV_CMD_NAV_LAND, 0.0, lat, lon, 0.0)])
    assert g.set_mode("TAKEOFF") == ACCEPTED and g.arm() == ACCEPTED
    g.advance(25.0)
    assert g.command(mavlink.MAV_CMD_DO_LAND_START) == ACCEPTED
    msgs = g.advance(120.0)
    near = [m.vz / 100 for m in of(msgs, "GLOBAL_POSITION_INT") if 0 < m.relative_alt < 300]
    assert near, "the plane never came down"
    return max(near)


def loiter_max_pitch(g: Gcs) -> float:
    take_off(g)
    assert g.set_mode("LOITER") == ACCEPTED
    return max(abs(math.degrees(m.pitch)) for m in of(fly(g, 20), "ATTITUDE")[60:])


# fault, measured quantity, bound a fault-free flight keeps (and the fault breaks)
CASES = [
    ("PITOT_BIAS", airspeed_error_loitering, 3.0),
    ("PITOT_BLOCKED", airspeed_error_loitering, 3.0),
    ("FBWA_ROLL_LIMIT", fbwa_max_roll, 47.0),
    ("LATE_FLARE", touchdown_sink_rate, 0.6),
    ("TECS_PITCH_OSC", loiter_max_pitch, 8.0),
]


@pytest.mark.parametrize("fault,measure,bound", CASES, ids=[c[0] for c in CASES])
def test_PlaneFaultLeavesBoundAndFaultFreeStaysInside(gcs, fault, measure, bound):
    clean = measure(plane(gcs))
    faulty = measure(plane(gcs, "--fault", fault))
    assert clean <= bound, f"fault-free {measure.__name__} = {clean:.2f}, bound {bound}"
    assert faulty > bound, f"{fault}: {measure.__name__} = {faulty:.2f} stays inside {bound}"
