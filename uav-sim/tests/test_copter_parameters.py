"""Copter parameters that change behaviour beyond flight control: the GCS failsafe, the battery monitor and the
frame."""
from __future__ import annotations

import pytest
from uav_sim_testkit import mavlink, of

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED


def heartbeat(g) -> None:
    g.m.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def hover_with_heartbeats(g, seconds: int, every: int) -> list:
    """Hover in GUIDED, the ground station sending a HEARTBEAT every ``every`` vehicle s (0: never)."""
    msgs = []
    for i in range(seconds):
        if every and i % every == 0:
            heartbeat(g)
        msgs += g.advance(1.0)
    return msgs


def test_GcsFailsafeReturnsHomeWhenTheGroundStationFallsSilent(gcs):
    g = gcs(seed=3)
    g.takeoff(10.0, settle=8.0)
    heartbeat(g)
    assert g.param_set("FS_GCS_ENABLE", 1) == 1
    hover_with_heartbeats(g, 10, every=1)
    assert g.last["HEARTBEAT"].custom_mode == 4, "heartbeats within FS_GCS_TIMEOUT keep GUIDED"
    assert "GCS Failsafe" not in g.texts
    hover_with_heartbeats(g, 8, every=0)
    assert "GCS Failsafe" in g.texts
    assert g.last["HEARTBEAT"].custom_mode == 6  # RTL
    heartbeat(g)
    g.advance(1.0)
    assert "GCS Failsafe Cleared" in g.texts


def test_GcsFailsafeOffOrLandAsFsGcsEnableSays(gcs):
    quiet = gcs(seed=3)
    heartbeat(quiet)
    quiet.takeoff(10.0, settle=8.0)
    hover_with_heartbeats(quiet, 8, every=0)
    assert "GCS Failsafe" not in quiet.texts and quiet.last["HEARTBEAT"].custom_mode == 4  # FS_GCS_ENABLE 0
    land = gcs(seed=3)
    land.takeoff(10.0, settle=8.0)
    heartbeat(land)
    land.param_set("FS_GCS_ENABLE", 5)
    hover_with_heartbeats(land, 8, every=0)
    assert land.last["HEARTBEAT"].custom_mode == 9  # LAND


def test_BattMonitorZeroReportsNoBattery(gcs):
    g = gcs(seed=3)
    g.advance(2.0)
    assert g.last["SYS_STATUS"].battery_remaining >= 90
    assert g.param_set("BATT_MONITOR", 0) == 0
    msgs = g.advance(2.0)
    status = of(msgs, "SYS_STATUS")[-1]
    assert status.battery_remaining == -1 and status.voltage_battery == 0
    assert not status.onboard_control_sensors_present & mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
    assert not of(msgs[len(msgs) // 2:], "BATTERY_STATUS")
    g.param_set("BATT_MONITOR", 4)
    assert of(g.advance(2.0), "SYS_STATUS")[-1].battery_remaining >= 90


@pytest.mark.parametrize("name, other, quad_x", [("FRAME_TYPE", 0, 1),    # plus
                                                  ("FRAME_CLASS", 2, 1)])  # hexa
def test_OnlyTheQuadXFrameArms(gcs, name, other, quad_x):
    g = gcs(seed=3)
    g.advance(5.0)
    assert g.set_mode("GUIDED") == ACCEPTED
    assert g.param_set(name, other) == other
    assert g.arm() == mavlink.MAV_RESULT_FAILED
    g.advance(0.1)
    assert "Arm: Check firmware or FRAME_CLASS" in g.texts
    g.param_set(name, quad_x)
    assert g.arm() == ACCEPTED


def test_GcsFailsafeWaitsForFsGcsTimeout(gcs):
    g = gcs(seed=3)
    g.takeoff(10.0, settle=8.0)
    heartbeat(g)
    g.param_set("FS_GCS_ENABLE", 1)
    assert g.param_set("FS_GCS_TIMEOUT", 12) == 12
    hover_with_heartbeats(g, 10, every=0)
    assert "GCS Failsafe" not in g.texts, "10 s of silence is within a 12 s FS_GCS_TIMEOUT"
    assert g.last["HEARTBEAT"].custom_mode == 4
    hover_with_heartbeats(g, 4, every=0)
    assert "GCS Failsafe" in g.texts and g.last["HEARTBEAT"].custom_mode == 6  # RTL



def test_ParametersTheSimulatorWouldNotActOnAreNotServed(gcs):
    """FS_THR_ENABLE (the simulated RC link never fails) and PILOT_TKOFF_ALT (no pilot take-off) are refused
    like any unknown parameter, rather than accepted and ignored (uav-sim/README.md)."""
    g = gcs(seed=3)
    for name in ("FS_THR_ENABLE", "PILOT_TKOFF_ALT"):
        g.m.mav.param_set_send(1, 1, name.encode(), 1, mavlink.MAV_PARAM_TYPE_REAL32)
        g.advance(0.1)
        assert f"Param write denied ({name})" in g.texts
