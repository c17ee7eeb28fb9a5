"""A mode flies within its own speed limits whatever the vehicle did before, as ArduCopter 4.5 does: RTL returns
at RTL_SPEED (else WPNAV_SPEED) after a DO_CHANGE_SPEED given for GUIDED (ModeRTL::init), and a climb or descent
faster than a mode's limits, inherited as the mode is entered, is stopped at the raised acceleration of
AC_PosControl's overspeed gain, so that GUIDED entered in a fast manual-throttle descent stops it in the air
instead of hitting the ground and tipping over (the two fault-free anomalies of docs/AUDIT.md)."""
from __future__ import annotations

import math

from uav_sim_testkit import mavlink, of

POSITION_ONLY = 0b1101_1111_1000  # SET_POSITION_TARGET_LOCAL_NED: position used; velocity, acceleration, yaw ignored
THROTTLE_BELOW_CENTRE = 1300  # PWM, the command layer's DecreaseThrust stick (RC_CENTRE - THROTTLE_STEP)


def test_RtlReturnsAtWpnavSpeedNotAtASpeedChangedForGuided(gcs):
    g = gcs()
    g.takeoff(10.0, settle=12.0)
    assert g.command(mavlink.MAV_CMD_DO_CHANGE_SPEED, 1, 16.0, -1) == mavlink.MAV_RESULT_ACCEPTED
    g.m.mav.set_position_target_local_ned_send(0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, POSITION_ONLY,
                                               150.0, 0.0, -10.0, 0, 0, 0, 0, 0, 0, 0, 0)
    outbound = max(m.groundspeed for m in of(g.advance(20.0), "VFR_HUD"))
    assert outbound > 14.0, f"GUIDED flew out at {outbound:.1f} m/s, not at the changed 16 m/s"
    assert g.set_mode("RTL") == mavlink.MAV_RESULT_ACCEPTED
    back = of(g.advance(40.0), "VFR_HUD")
    fastest = max(m.groundspeed for m in back)
    # WPNAV_SPEED is 10 m/s; its position controller tracks the shaped speed within a few percent
    assert 9.0 < fastest <= 10.5, f"RTL flew home at up to {fastest:.2f} m/s"


def test_GuidedEnteredInAFastDescentStopsItInTheAir(gcs):
    g = gcs()
    g.takeoff(28.0, settle=20.0)
    assert g.set_mode("STABILIZE") == mavlink.MAV_RESULT_ACCEPTED
    position = None
    for _ in range(10):
        g.m.mav.rc_channels_override_send(1, 1, 1500, 1500, THROTTLE_BELOW_CENTRE, 1500, 65535, 65535, 65535, 65535)
        position = of(g.advance(0.5), "GLOBAL_POSITION_INT")[-1]
        if position.vz >= 650:
            break
    descent, height = position.vz / 100, position.relative_alt / 1000
    # WPNAV_ACCEL_Z (1 m/s/s) alone would need descent^2 / 2 (21 m or more) to stop: more than the height left
    assert descent >= 6.5 and height < descent ** 2 / 2, (descent, height)
    g.rc_throttle_mid()
    assert g.set_mode("GUIDED") == mavlink.MAV_RESULT_ACCEPTED
    msgs = g.advance(10.0)
    lowest = min(m.relative_alt / 1000 for m in of(msgs, "GLOBAL_POSITION_INT"))
    steepest = max(max(abs(math.degrees(m.roll)), abs(math.degrees(m.pitch))) for m in of(msgs, "ATTITUDE"))
    assert lowest > 2.0, f"GUIDED entered at {height:.1f} m, descending {descent:.1f} m/s, came down to {lowest:.2f} m"
    assert steepest < 35.0, f"tilted {steepest:.0f} deg"
    assert not [t for t in g.texts if "Crash" in t], g.texts
    assert of(msgs, "HEARTBEAT")[-1].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED


THROTTLE_ABOVE_CENTRE = 1700  # PWM, the command layer's IncreaseThrust stick (RC_CENTRE + THROTTLE_STEP)


def sticks(g, throttle: int) -> None:
    g.m.mav.rc_channels_override_send(1, 1, 1500, 1500, throttle, 1500, 65535, 65535, 65535, 65535)


def test_AltHoldEnteredInAThrottleClimbBrakesItAndDoesNotFlyBackDown(gcs):
    """The throttle take-off (IncreaseThrust from Armed: STABILIZE, 3 s above centre) climbs at 8 m/s; ALT_HOLD
    entered then brakes it along AC_PosControl's shaped path, whose acceleration feeds forward into the throttle
    and which waits while the throttle is at its limit, so the vehicle stops where its setpoint does: it neither
    overshoots it by metres nor flies back down faster than D10_althold_climb_rate's 1 m/s."""
    g = gcs()
    g.advance(5.0)
    assert g.set_mode("STABILIZE") == mavlink.MAV_RESULT_ACCEPTED
    assert g.arm() == mavlink.MAV_RESULT_ACCEPTED
    for _ in range(6):
        sticks(g, THROTTLE_ABOVE_CENTRE)
        entry = of(g.advance(0.5), "GLOBAL_POSITION_INT")[-1]
    assert -entry.vz / 100 > 7.0, f"the throttle climb reached only {-entry.vz / 100:.1f} m/s"
    sticks(g, 1500)
    assert g.set_mode("ALT_HOLD") == mavlink.MAV_RESULT_ACCEPTED
    held = []
    for _ in range(16):
        sticks(g, 1500)
        held += of(g.advance(0.5), "GLOBAL_POSITION_INT")
    peak = max(range(len(held)), key=lambda i: held[i].relative_alt)
    fastest_down = max(m.vz for m in held[peak:]) / 100
    final = held[-1].relative_alt / 1000
    assert fastest_down < 1.0, f"flew back down at {fastest_down:.2f} m/s after its peak"
    assert held[peak].relative_alt / 1000 - final < 0.5, (held[peak].relative_alt / 1000, final)
    assert abs(held[-1].vz) < 30, f"still moving {held[-1].vz / 100:.2f} m/s vertically 8 s after the entry"


def test_DoChangeSpeedIsTakenInAutoGuidedAndRtlOnly(gcs):
    """GCS_MAVLINK_Copter::handle_MAV_CMD_DO_CHANGE_SPEED asks the mode (Mode::set_speed_xy, _up, _down): only
    AUTO, GUIDED and RTL override it; every other mode FAILs the command and keeps its speeds."""
    g = gcs()
    g.takeoff(10.0, settle=12.0)
    for mode in ("ALT_HOLD", "LOITER", "POSHOLD", "STABILIZE"):
        g.rc_throttle_mid()
        assert g.set_mode(mode) == mavlink.MAV_RESULT_ACCEPTED
        for speed_type in (0, 1, 2, 3):
            assert g.command(mavlink.MAV_CMD_DO_CHANGE_SPEED, speed_type, 4.0, -1) == mavlink.MAV_RESULT_FAILED, \
                (mode, speed_type)
    for mode in ("GUIDED", "RTL"):
        assert g.set_mode(mode) == mavlink.MAV_RESULT_ACCEPTED
        assert g.command(mavlink.MAV_CMD_DO_CHANGE_SPEED, 1, 4.0, -1) == mavlink.MAV_RESULT_ACCEPTED, mode
