"""A verb that keeps the mode (the speed events) keeps the setpoint the vehicle held: RC overrides and GUIDED
targets lapse 3 s after the last one is sent, so without it a speed event longer than that lets go of the sticks
or the target mid-window, and a copter in ALT_HOLD descends at PILOT_SPEED_DN (a fault-free D10 failure)."""

from __future__ import annotations

from uav_commands import Outcome

ALT = "LocationGlobalRelative.altitude_AGL"
CLIMB = "Barometer.climb_rate"


def take_off(flight):
    for event in ("Arm", "Takeoff"):
        result = flight.execute(event, window=1.0)
        assert result.outcome is Outcome.DONE, (event, result.message)


def test_a_speed_event_refused_in_alt_hold_keeps_the_throttle_centred(own_flight):
    """ArduCopter FAILs DO_CHANGE_SPEED in ALT_HOLD (only AUTO, GUIDED and RTL take it); the vehicle stays in
    ALT_HOLD, and so do the pilot's centred sticks."""
    take_off(own_flight)
    hold = own_flight.execute("HoldAltitude", window=3.0)
    assert hold.outcome is Outcome.DONE, hold.message
    held = hold.samples[-1][ALT]
    # two windows of 4 s: past the override's 3 s both times, and the second event holds what the first held
    for event in ("IncreaseGroundspeed", "DecreaseGroundspeed"):
        result = own_flight.execute(event, window=4.0)
        assert (result.outcome, result.message) == (Outcome.REFUSED, "FAILED"), result
        assert result.mode == "ALT_HOLD"
        assert min(s[ALT] for s in result.samples) >= held - 0.5, (event, [s[ALT] for s in result.samples])


def test_a_speed_event_keeps_a_guided_climb_going(own_flight):
    take_off(own_flight)
    climb = own_flight.execute("IncreaseAltitude", window=3.0)
    assert climb.outcome is Outcome.DONE, climb.message
    result = own_flight.execute("IncreaseGroundspeed", window=5.0)
    assert result.mode == "GUIDED"
    late = [s[CLIMB] for t, s in zip(result.sample_times, result.samples) if t >= result.t_accepted + 3.5]
    assert late and min(late) >= 0.8, late


def test_a_mode_change_lets_go_of_the_held_setpoint(own_flight):
    """After a hold, a GUIDED climb, then a speed event: the speed event re-sends the climb, not the sticks of the
    hold before it (which in GUIDED would mean nothing, and the climb would lapse)."""
    take_off(own_flight)
    assert own_flight.execute("Loiter", window=3.0).outcome is Outcome.DONE
    descent = own_flight.execute("DecreaseAltitude", window=3.0)
    assert descent.outcome is Outcome.DONE, descent.message
    result = own_flight.execute("DecreaseGroundspeed", window=5.0)
    late = [s[CLIMB] for t, s in zip(result.sample_times, result.samples) if t >= result.t_accepted + 3.5]
    assert late and max(late) <= -0.8, late
