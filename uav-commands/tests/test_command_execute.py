"""CommandSet's generic entry and its waits on the embedded simulator, in vehicle seconds, each test on a vehicle
of its own (so that any of them runs alone): an unknown event or an empty window is refused before anything is
sent; a refused verb is reported with the vehicle's answer; a verb's window lasts at least ``window`` and until
the verb completes or its own timeout passes, and ends on a sample; ``wait_for`` returns once its condition has
held for the minimum duration and otherwise fails after its timeout, saying what it reached;
``delay_sim_time`` lets exactly the time asked for pass."""

from __future__ import annotations

import logging
import random

import pytest
from pymavlink import mavutil
from uast_testsupport import Flight, first_free_instance, start_flight

from uav_commands import Outcome
from uav_commands.commands import WAIT_STEP, Completion, flight_event
from uav_commands.copter import CopterCommands
from uav_commands.errors import ActionError, WaitAltitudeTimeout, WaitTimeout
from uav_commands.vehicles import EmbeddedVehicle

pytestmark = pytest.mark.e2e
mavlink = mavutil.mavlink
EXACT = 1e-6
"""Vehicle seconds: the embedded simulator runs in lockstep, so time advances exactly as granted."""


class CopterWithTestVerbs(CopterCommands):
    """ArduCopter's verbs and one more, ``Await``, that sends nothing and completes as the test says; with
    :attr:`refreshing` it has a setpoint to re-send (it counts the re-sends), as most verbs do, else none, as Arm,
    Takeoff and Land."""

    def __init__(self, vehicle):
        super().__init__(vehicle)
        self.completion: Completion | None = None
        self.refreshing = True
        self.refreshes: list[float] = []

    @flight_event("Await")
    def await_completion(self) -> Completion:
        completion = self.completion
        refresh = lambda: self.refreshes.append(self.vehicle.time_or_zero())  # noqa: E731
        return Completion(completion.description, completion.done, completion.timeout,
                          refresh=refresh if self.refreshing else None)

    @flight_event("EnterAuto")
    def enter_auto(self) -> Completion:
        """AUTO, which ArduCopter refuses when armed without a mission, explaining why in two STATUSTEXTs."""
        self.set_mode("EnterAuto", "AUTO")
        return Completion("in AUTO", lambda: self.mode_name() == "AUTO", 1.0)


class FlightWithTestVerbs(Flight):
    def __init__(self, simulator, vehicle):
        super().__init__(simulator, vehicle)
        self.commands = CopterWithTestVerbs(vehicle)


@pytest.fixture
def flight():
    # a simulator per test: the free instances in random order, so that test sessions starting simulators at the
    # same moment (mutation testing runs several) seldom race for the same port
    instances = random.sample(range(20, 200), 180)
    simulator = EmbeddedVehicle(instance=first_free_instance(instances), speedup=0, seed=7)
    f = start_flight(simulator, FlightWithTestVerbs)
    yield f
    f.vehicle.close()
    f.simulator.stop()


def await_until(flight, description: str, done_after: float, timeout: float, window: float):
    """Fly ``Await`` completing ``done_after`` vehicle seconds after it was sent."""
    start = flight.vehicle.vehicle_time()
    flight.commands.completion = Completion(description, lambda: flight.vehicle.time_or_zero() >= start + done_after
                                            - EXACT, timeout)
    return flight.execute("Await", window=window)


def assert_sampled_every_period_from(result, first: float, last: float) -> None:
    expected = [first + 0.5 * k for k in range(round((last - first) / 0.5) + 1)]
    assert result.sample_times == pytest.approx(expected, abs=EXACT)
    assert len(result.samples) == len(expected)


def test_an_unknown_event_or_an_empty_window_is_refused_before_anything_is_sent(flight):
    before = flight.vehicle.vehicle_time()
    with pytest.raises(ValueError) as refused:
        flight.execute("Hover")
    assert str(refused.value) == f"ArduCopter has no flight event 'Hover'; it has {sorted(flight.commands.events)}"
    for window in (0.0, -1.0):
        with pytest.raises(ValueError) as refused:
            flight.execute("Arm", window=window)
        assert str(refused.value) == f"window must be > 0 vehicle seconds, got {window}"
    assert flight.vehicle.vehicle_time() == before and not flight.vehicle.armed


def test_a_refused_verb_is_reported_with_the_vehicle_s_answer_and_its_window_still_sampled(flight, caplog):
    with caplog.at_level(logging.INFO, logger="uav_commands.commands"):
        result = flight.execute("Takeoff", window=1.0)  # disarmed on the ground: ArduCopter refuses
    assert result.outcome is Outcome.REFUSED
    assert result.message == "FAILED", result.message
    assert [r.getMessage() for r in caplog.records if r.name == "uav_commands.commands"] == [
        "Takeoff refused: Takeoff(altitude=10.0) refused with FAILED"]
    # the observer's samples of the vehicle as it stayed: on the ground
    assert all(sample["LocationGlobalRelative.altitude_AGL"] < 0.5 for sample in result.samples)
    # the refusal's reason may follow the ACK: the verb waited one check for it
    assert result.t_accepted == pytest.approx(result.t_start + WAIT_STEP, abs=EXACT)
    assert_sampled_every_period_from(result, result.t_accepted + 0.5, result.t_accepted + 1.0)
    assert result.t_end == pytest.approx(result.t_accepted + 1.0, abs=EXACT)
    assert (result.mode, result.armed, result.crashed) == ("GUIDED", False, False)  # Takeoff's mode was taken


def test_a_refusal_the_vehicle_explains_names_the_result_and_every_reason(flight):
    assert flight.execute("Arm", window=0.5).outcome is Outcome.DONE
    result = flight.execute("EnterAuto", window=0.5)
    reasons = "Auto: Missing Takeoff Cmd; Mode change to AUTO failed: init failed"
    assert (result.outcome, result.message) == (Outcome.REFUSED, f"FAILED: {reasons}")
    assert [(severity, text) for _, severity, text in result.statustexts] == [
        ("CRITICAL", "Auto: Missing Takeoff Cmd"), ("WARNING", "Mode change to AUTO failed: init failed")]
    with pytest.raises(ActionError) as refused:
        flight.commands.command("Probe", {"fence": 1}, mavlink.MAV_CMD_DO_FENCE_ENABLE, 1)
    assert (refused.value.result, refused.value.verb, refused.value.statustext) == ("UNSUPPORTED", "Probe", "")
    assert str(refused.value) == "Probe(fence=1) refused with UNSUPPORTED"


def test_the_result_names_its_event_and_the_vehicle_s_armed_and_failsafe_state_at_the_window_s_end(flight):
    armed = flight.execute("Arm", window=0.5)
    assert (armed.event, armed.outcome, armed.armed, armed.failsafe) == ("Arm", Outcome.DONE, True, False)
    # less charge left than BATT_LOW_MAH: the battery failsafe, which the vehicle reports as system status CRITICAL
    flight.vehicle.parameters["BATT_LOW_MAH"] = flight.vehicle.parameters["BATT_CAPACITY"] + 1
    flight.commands.completion = Completion("at once", lambda: True, 1.0)
    result = flight.execute("Await", window=0.5)
    assert (result.event, result.outcome, result.armed, result.failsafe) == ("Await", Outcome.DONE, True, True)
    assert flight.observer.reason == "HEARTBEAT.system_status MAV_STATE_CRITICAL"


def test_speed_events_step_from_the_last_accepted_target(flight):
    flight.commands.set_mode("Probe", "GUIDED")  # ArduCopter takes DO_CHANGE_SPEED in AUTO, GUIDED and RTL only
    messages = [flight.execute(event, window=0.5).message
                for event in ("IncreaseGroundspeed", "IncreaseGroundspeed", "DecreaseAirspeed")]
    # WPNAV_SPEED (10 m/s) before any, then 2 m/s from the last target while the vehicle has not rebooted
    assert messages == ["speed target 12.0 m/s accepted", "speed target 14.0 m/s accepted",
                        "speed target 12.0 m/s accepted"]


def test_a_verb_done_within_the_window_ends_with_the_window(flight, caplog):
    with caplog.at_level(logging.DEBUG, logger="uav_commands.commands"):
        result = await_until(flight, "the clock passed 1.2 s", done_after=1.2, timeout=10.0, window=3.0)
    assert (result.outcome, result.message) == (Outcome.DONE, "the clock passed 1.2 s")
    done_at = result.t_accepted + 1.2
    assert [r.getMessage() for r in caplog.records if r.name == "uav_commands.commands"] == [
        f"Await done at {done_at:.2f} s: the clock passed 1.2 s"]
    assert result.t_accepted == pytest.approx(result.t_start, abs=EXACT)  # Await sends nothing
    assert_sampled_every_period_from(result, result.t_accepted + 0.5, result.t_accepted + 3.0)
    assert result.t_end == pytest.approx(result.t_accepted + 3.0, abs=EXACT)


def test_a_window_lasts_three_vehicle_seconds_unless_told(flight):
    start = flight.vehicle.vehicle_time()
    flight.commands.completion = Completion("at once", lambda: True, 1.0)
    result = flight.commands.execute("Await", flight.observer)
    assert result.t_end == pytest.approx(start + 3.0, abs=EXACT) and len(result.samples) == 6


def test_a_verb_done_after_the_window_extends_it_to_the_next_sample(flight):
    result = await_until(flight, "the clock passed 4.2 s", done_after=4.2, timeout=10.0, window=3.0)
    assert result.outcome is Outcome.DONE
    assert_sampled_every_period_from(result, result.t_accepted + 0.5, result.t_accepted + 4.5)
    assert result.t_end == pytest.approx(result.t_accepted + 4.5, abs=EXACT)


def test_a_verb_never_done_times_out_at_its_own_timeout_with_its_setpoint_re_sent_before_every_check(flight):
    result = await_until(flight, "the impossible", done_after=1e9, timeout=4.0, window=3.0)
    assert (result.outcome, result.message) == (Outcome.TIMED_OUT, "Failed to attain the impossible within 4.0 s")
    assert_sampled_every_period_from(result, result.t_accepted + 0.5, result.t_accepted + 4.0)
    assert result.t_end == pytest.approx(result.t_accepted + 4.0, abs=EXACT)
    assert len(flight.commands.refreshes) == round(4.0 / WAIT_STEP)  # before each check of the whole window


def test_a_pending_verb_is_checked_on_the_telemetry_of_each_check_not_only_of_the_samples(flight):
    # a completion that holds only between two sample instants: the ATTITUDE the check reads is of 1.1-1.3 s after
    # the verb (the samples are at 0.5, 1.0, 1.5, ...), with a setpoint to re-send and without one
    for refreshing in (True, False):
        flight.commands.refreshing = refreshing
        start_ms = round(flight.vehicle.vehicle_time() * 1000)
        flight.commands.completion = Completion(
            "ATTITUDE of 1.1-1.3 s", lambda: 1100 <= flight.vehicle.latest("ATTITUDE").time_boot_ms - start_ms <= 1300,
            timeout=3.0)
        result = flight.execute("Await", window=2.0)
        assert (result.outcome, result.message) == (Outcome.DONE, "ATTITUDE of 1.1-1.3 s"), refreshing
        assert result.t_end == pytest.approx(result.t_accepted + 2.0, abs=EXACT)


def clock(flight):
    """Vehicle seconds since the call, rounded to the millisecond."""
    start = flight.vehicle.vehicle_time()
    return lambda: round(flight.vehicle.vehicle_time() - start, 3)


def test_wait_for_returns_once_the_condition_held_for_the_minimum_duration(flight):
    commands = flight.commands
    assert commands.wait_for("clock", "0.5 s", clock(flight), lambda t: t >= 0.5, timeout=5.0) == 0.5
    assert commands.wait_for("clock", "0.5 s held 0.3 s", clock(flight), lambda t: t >= 0.5, timeout=5.0,
                             minimum_duration=0.3) == 0.8
    # a condition that stops holding starts its minimum duration again
    assert commands.wait_for("clock", "an odd tenth held 0.2 s", clock(flight),
                             lambda t: round(t * 10) % 2 == 1 or t >= 1.0, timeout=5.0,
                             minimum_duration=0.2) == 1.2
    assert commands.wait_for("clock", "no value yet", lambda: None if flight.vehicle.vehicle_time() < 0 else 1,
                             lambda v: v == 1, timeout=1.0) == 1


def test_wait_for_fails_after_its_timeout_saying_what_it_reached_and_logs_its_progress(flight, caplog):
    refreshed = []
    with caplog.at_level(logging.DEBUG, logger="uav_commands.commands"), pytest.raises(WaitAltitudeTimeout) as e:
        flight.commands.wait_for("the clock", "forever", clock(flight), lambda t: False, timeout=2.0,
                                 error=WaitAltitudeTimeout, refresh=lambda: refreshed.append(1))
    assert str(e.value) == "Failed to attain the clock want forever, reached 2.1"
    assert len(refreshed) == 21  # once per check, up to the one past the timeout
    assert [r.getMessage() for r in caplog.records if r.name == "uav_commands.commands"] == [
        "Wait the clock: want forever got 1.0 (1.0/2.0 s)", "Wait the clock: want forever got 2.0 (2.0/2.0 s)"]
    with pytest.raises(WaitTimeout, match=r"^Failed to attain the clock want forever, reached 0.6$"):
        flight.commands.wait_for("the clock", "forever", clock(flight), lambda t: False, timeout=0.5)


def test_wait_for_refuses_a_minimum_duration_it_could_never_see(flight):
    for minimum in (2.0, 3.0):
        with pytest.raises(ValueError) as refused:
            flight.commands.wait_for("clock", "x", clock(flight), lambda t: True, timeout=2.0,
                                     minimum_duration=minimum)
        assert str(refused.value) == f"minimum_duration ({minimum}) must be less than timeout (2.0)"


def test_delay_sim_time_lets_exactly_that_much_vehicle_time_pass(flight, caplog):
    start = flight.vehicle.vehicle_time()
    with caplog.at_level(logging.DEBUG, logger="uav_commands.commands"):
        flight.commands.delay_sim_time(1.5, "the EKF settles")
        flight.commands.delay_sim_time(0.5)
    assert flight.vehicle.vehicle_time() == pytest.approx(start + 2.0, abs=EXACT)
    assert [r.getMessage() for r in caplog.records if r.name == "uav_commands.commands"] == [
        "delaying 1.5 vehicle s (the EKF settles)", "delaying 0.5 vehicle s"]
