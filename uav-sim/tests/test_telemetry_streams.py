"""Telemetry is an observation, never an input: the flight, the sensor noise and the rangefinder do not depend on
which messages a client asked for or how often (lockstep, over a real socket)."""
from __future__ import annotations

import math

from pymavlink import mavutil
from uav_sim_testkit import Gcs, of

mavlink = mavutil.mavlink
TURBULENCE = 3.0  # m/s, SIM_WIND_TURB: turbulence draws from the vehicle's RNG at every step


def _set_interval(g: Gcs, name: str, hz: float) -> None:
    msg_id = getattr(mavlink, f"MAVLINK_MSG_ID_{name}")
    result = g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz if hz > 0 else -1)
    assert result == mavlink.MAV_RESULT_ACCEPTED


def _fly(sim, rates: dict[str, float], *faults: str) -> list:
    """A take-off and a POSHOLD in turbulence and gusts (seed 7), with the sensor streams at ``rates`` (Hz, 0 off)
    and GLOBAL_POSITION_INT, ATTITUDE and HEARTBEAT at 10 Hz; every message received."""
    p = sim("--fault", "GUST", *[a for f in faults for a in ("--fault", f)], seed=7)
    g = Gcs(p.port, rate_hz=10)
    try:
        g.param_set("SIM_WIND_SPD", 4.0)
        g.param_set("SIM_WIND_TURB", TURBULENCE)
        for name, hz in rates.items():
            _set_interval(g, name, hz)
        msgs = g.takeoff(10.0, settle=8.0)
        g.rc_throttle_mid()
        g.set_mode("POSHOLD")
        return msgs + g.advance(4.0)
    finally:
        g.close()


def _states(msgs: list) -> dict[int, tuple]:
    """Vehicle state by time_boot_ms: position, velocity and attitude."""
    pos = {m.time_boot_ms: (m.lat, m.lon, m.relative_alt, m.vx, m.vy, m.vz) for m in of(msgs, "GLOBAL_POSITION_INT")}
    att = {m.time_boot_ms: (m.roll, m.pitch, m.yaw) for m in of(msgs, "ATTITUDE")}
    return {t: pos[t] + att[t] for t in pos.keys() & att.keys()}


def _by_time(msgs: list, kind: str) -> dict[int, object]:
    stamp = "time_usec" if kind == "GPS_RAW_INT" else "time_boot_ms"
    return {getattr(m, stamp) // (1000 if kind == "GPS_RAW_INT" else 1): m.to_dict() for m in of(msgs, kind)}


SENSORS = ("SCALED_IMU", "SCALED_PRESSURE", "GPS_RAW_INT", "RANGEFINDER", "DISTANCE_SENSOR")
TIMED_SENSORS = ("SCALED_IMU", "SCALED_PRESSURE", "GPS_RAW_INT", "DISTANCE_SENSOR")  # RANGEFINDER has no stamp


def test_SameSeedSameFlightAndSensorNoiseWhateverStreamsAreRequested(sim):
    """Turbulence and gusts on: a client streaming the sensors at 10 Hz, one at 50 Hz and one with them off fly the
    same flight bit for bit, and the sensor messages the first two both got at an instant are equal, noise and all."""
    ten = _fly(sim, {name: 10 for name in SENSORS})
    fifty = _fly(sim, {name: 50 for name in SENSORS})
    off = _fly(sim, {name: 0 for name in SENSORS})
    assert not any(of(off, name) for name in SENSORS)
    a, b, c = _states(ten), _states(fifty), _states(off)
    assert len(a) >= 100 and a.keys() <= b.keys() and a.keys() <= c.keys()
    assert all(a[t] == b[t] == c[t] for t in a)
    assert max(abs(s[0] - a[min(a)][0]) for s in a.values()) > 20  # it was blown about (lat, 1e-7 deg)
    for name in TIMED_SENSORS:
        at_ten, at_fifty = _by_time(ten, name), _by_time(fifty, name)
        assert len(at_ten) >= 100 and at_ten.keys() <= at_fifty.keys(), name
        assert all(at_ten[t] == at_fifty[t] for t in at_ten), name
    imu = [m.xacc for m in of(ten, "SCALED_IMU")]
    assert len(set(imu)) > 10  # noisy, not a constant


def test_StuckRangefinderReadsWhatItReadWhenSwitchedOnWhetherOrNotAnyoneListened(sim):
    """RNGFND_STUCK from boot: a client that asks for the rangefinder (RANGEFINDER, DISTANCE_SENSOR) only once the
    copter hovers at 10 m gets the reading on the ground, as one that listened all along does."""
    listened = _fly(sim, {"RANGEFINDER": 10}, "RNGFND_STUCK")
    p = sim("--fault", "GUST", "--fault", "RNGFND_STUCK", seed=7)
    g = Gcs(p.port, rate_hz=10)
    try:
        g.param_set("SIM_WIND_SPD", 4.0)
        g.param_set("SIM_WIND_TURB", TURBULENCE)
        _set_interval(g, "RANGEFINDER", 0)
        _set_interval(g, "DISTANCE_SENSOR", 0)
        g.takeoff(10.0, settle=8.0)
        assert g.last["GLOBAL_POSITION_INT"].relative_alt > 8000
        _set_interval(g, "RANGEFINDER", 10)
        late = of(g.advance(1.0), "RANGEFINDER")
    finally:
        g.close()
    on_ground = of(listened, "RANGEFINDER")[0].distance
    assert late and all(m.distance == on_ground for m in late)
    assert math.isclose(on_ground, 0.2, abs_tol=0.05)  # RNGFND1_MIN_CM


def test_StreamSetAgainWhilePausedFallsDueOneIntervalLaterAndANewOneAtOnce(sim):
    """Paused, a client sets the interval of ATTITUDE, which streams already, to 0.5 s (uav_commands does so at a
    sample instant, for the samples that follow): its next message is the one 0.5 s later, not one of the next
    physics step, which no sample reads. LOCAL_POSITION_NED, switched off and on again, starts with that step."""
    p = sim(seed=1)
    g = Gcs(p.port, rate_hz=10)
    try:
        _set_interval(g, "SYSTEM_TIME", 0)  # only the grants' own, which end them after every other message
        g.advance(1.0)
        _set_interval(g, "LOCAL_POSITION_NED", 0)
        g.advance(0.3)
        t0 = g.boot_ms()
        _set_interval(g, "ATTITUDE", 2)
        _set_interval(g, "LOCAL_POSITION_NED", 10)
        msgs = g.advance(1.0)
    finally:
        g.close()
    assert [m.time_boot_ms - t0 for m in of(msgs, "ATTITUDE")] == [500, 1000]
    local = [m.time_boot_ms - t0 for m in of(msgs, "LOCAL_POSITION_NED")]
    assert local == [round(1000 * 0.005)] + list(range(100, 1001, 100)), local
