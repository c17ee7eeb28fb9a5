"""One sample per period, from the moment the event acted: the samples of a window start after its command was
accepted (a blocking verb included), are strictly later one after the other by the observer's period, and never
repeat the previous window's last sample (docs/INTERFACES.md "Samples and windows"). One flight, in file order,
on the module's vehicle (the embedded simulator; real SITL too when ARDUPILOT_SITL is set)."""

from __future__ import annotations

import pytest

from uav_commands import Outcome
from uav_commands.vehicles import SitlVehicle

PERIOD = 0.5
"""The observer's period in the shared test support (uast_testsupport.Flight)."""
WINDOW = 3.0
EXACT = 1e-6
"""Vehicle seconds: a lockstep simulator samples exactly on the period."""
FLIGHT = ("Arm", "Takeoff", "TurnLeft", "HoldPosition", "IncreaseAltitude", "TurnRight", "Loiter", "Land")
"""The events flown, in order; TurnLeft then HoldPosition is the boundary where a turn's roll used to be judged
as PositionHold."""


def flown(flight) -> list:
    """The ActionResult of each event of FLIGHT flown so far on this module's ``flight``."""
    return vars(flight).setdefault("sampling_results", [])


def spacing_tolerance(flight) -> float:
    """A lockstep vehicle is sampled exactly on the period; a free-running one (SITL) when its telemetry
    reaches the instant, up to one telemetry interval (0.1 vehicle s) late."""
    return EXACT if flight.vehicle.lockstep else 0.1 + EXACT


@pytest.mark.parametrize("event", FLIGHT)
def test_each_window_is_sampled_once_per_period_after_its_command_acted(flight, event):
    result = flight.execute(event, window=WINDOW)
    flown(flight).append(result)
    assert result.outcome is Outcome.DONE, f"{event}: {result.message}"
    times = result.sample_times
    tolerance = spacing_tolerance(flight)
    assert len(times) == len(result.samples) >= WINDOW / PERIOD - 1
    assert times[0] > result.t_accepted >= result.t_start, (result.t_start, result.t_accepted, times[:2])
    assert abs(times[0] - (result.t_accepted + PERIOD)) <= tolerance
    gaps = [later - earlier for earlier, later in zip(times, times[1:])]
    assert all(gap > 0 for gap in gaps), f"{event}: a sample time repeats: {times}"
    assert all(abs(gap - PERIOD) <= tolerance for gap in gaps), f"{event}: samples {times} are not {PERIOD} s apart"
    assert times[-1] >= result.t_accepted + WINDOW - tolerance


def test_arm_blocked_for_its_health_check_and_yet_no_sample_repeats(flight):
    """Arm waits for the vehicle to become armable (a position estimate) before it asks: the vehicle time it
    blocked through is not sampled, instead of being sampled once per missed period at one instant. SITL's
    launcher returns only once SITL is armable (one boot per command), so there Arm has nothing to wait for."""
    arm = flown(flight)[FLIGHT.index("Arm")]
    if not isinstance(flight.simulator, SitlVehicle):
        assert arm.t_accepted - arm.t_start > PERIOD, "the first Arm of a flight waits for the EKF"
    assert len(set(arm.sample_times)) == len(arm.sample_times)
    assert arm.sample_times[0] > arm.t_accepted


def test_a_window_starts_after_the_previous_one_ended(flight):
    """At each boundary the first sample is later than the previous window's last, which belongs to the
    previous event."""
    results = flown(flight)
    for earlier, later in zip(results, results[1:]):
        assert later.t_start >= earlier.t_end
        assert later.sample_times[0] > earlier.sample_times[-1], (earlier.event, later.event)
        assert later.samples[0] != earlier.samples[-1], (earlier.event, later.event)


def test_hold_position_after_a_turn_is_sampled_from_the_hold_on(flight):
    """The turnLeft -> holdPosition boundary: the first sample of the hold is taken after POSHOLD was
    accepted, a period after the turn's last sample, in POSHOLD."""
    turn, hold = flown(flight)[FLIGHT.index("TurnLeft")], flown(flight)[FLIGHT.index("HoldPosition")]
    assert hold.t_accepted >= turn.t_end
    assert hold.sample_times[0] >= turn.sample_times[-1] + PERIOD - spacing_tolerance(flight)
    assert hold.mode == "POSHOLD"
