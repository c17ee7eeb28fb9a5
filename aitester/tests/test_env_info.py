"""What UASTestEnv reports and refuses, field by field, on the toy system under test (aitester_fakes): the
``info`` of a reset, of an incorrect, a correct and a lost step (the class docstring's "Info"), the samples
judged while an entered state settles, the run configuration it records, the observation's scaling, and the
error naming what is wrong with a bad model, a bad setting or a vehicle that cannot fly an event."""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field

import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils import seeding

from aitester.env import SampleVerdict, UASTestEnv
from aitester.reward import PaperReward, StepTerms
from aitester_fakes import ALT, BATTERY, DISTANCE, ActionResult, FakeGateway, FakeVehicle, Outcome, Result, \
    describe, make_toy_env

ARM, TAKEOFF, CLIMB, DESCEND, LAND, DISARM = range(6)
FLIGHT_EVENTS = {"arm": "Arm", "takeoff": "Takeoff", "climb": "IncreaseAltitude", "descend": "DecreaseAltitude",
                 "land": "Land", "disarm": "Disarm"}


class GatewayOf(FakeGateway):
    """The toy gateway describing another machine."""

    def __init__(self, description: dict):
        super().__init__()
        self.description = description

    def describe(self) -> dict:
        return self.description


@dataclass
class StampedResult(ActionResult):
    """An ActionResult as uav_commands gives it: with the acceptance time and the autopilot's STATUSTEXTs."""
    t_accepted: float = 0.0
    statustexts: list = field(default_factory=list)


class StampingVehicle(FakeVehicle):
    """The fake vehicle whose verbs are accepted 0.25 vehicle s after they were sent, the window's samples a
    period apart from then on; Arm is answered by a STATUSTEXT."""

    def execute(self, event, window):
        r = super().execute(event, window)
        accepted = r.t_start + 0.25
        return StampedResult(r.outcome, r.message, r.samples, r.t_start, r.t_end + 0.25, crashed=r.crashed,
                             sample_times=[accepted + (i + 1) * self.period for i in range(len(r.samples))],
                             t_accepted=accepted,
                             statustexts=[(r.t_start + 0.1, "INFO", "Arming motors")] if event == "Arm" else [])


class Recording(PaperReward):
    """Eq. 1, remembering what each step told it."""

    def __init__(self):
        self.calls, self.resets = [], 0

    def reset(self):
        self.resets += 1

    def step(self, **told):
        self.calls.append(told)
        return super().step(**told)


def test_reset_reports_the_initial_state_its_first_sample_and_the_vehicle_seed_drawn_from_the_seed():
    vehicle = FakeVehicle()
    env = make_toy_env(vehicle=vehicle)
    env.reward_function = reward = Recording()
    obs, info = env.reset(seed=7)
    assert sorted(info) == ["action_mask", "samples", "state", "t_vehicle", "vehicle_seed"]
    for seed in (7, 8):
        assert env.reset(seed=seed)[1]["vehicle_seed"] == int(seeding.np_random(seed)[0].integers(0, 2**31 - 1))
    obs, info = env.reset(seed=7)
    reward.resets = 0
    assert info["state"] == "Idle" and info["t_vehicle"] == 0.0 and reward.resets == 0
    assert info["action_mask"].tolist() == [1, 0, 0, 0, 0, 0] and info["action_mask"].dtype == np.int8
    assert len(info["samples"]) == 1 and info["samples"][0][BATTERY] == 100.0
    assert obs.dtype == np.float32 and obs.shape == env.observation_space.shape
    env.step(ARM)
    resets = vehicle.resets
    assert env.reset(seed=8)[1]["t_vehicle"] == 0.0 and vehicle.resets == resets + 1 and reward.resets == 1


def test_the_constructor_seed_seeds_the_first_reset_only():
    env = make_toy_env(seed=5)
    assert env.state == "Idle"  # before any reset: the initial state
    assert env.observation_space == spaces.Box(0.0, 1.0, (6 + 2 * 9,), np.float32)
    first, second = env.reset()[1]["vehicle_seed"], env.reset()[1]["vehicle_seed"]
    assert first == int(seeding.np_random(5)[0].integers(0, 2**31 - 1))
    assert second != first  # the generator goes on; it is not seeded again


def test_an_incorrect_action_reports_that_nothing_was_flown():
    env = make_toy_env()
    env.reward_function = reward = Recording()
    env.reset(seed=1)
    _, r, terminated, truncated, info = env.step(CLIMB)
    mask = info.pop("action_mask")
    assert info == {"state": "Idle", "event": "climb", "samples": [], "sample_times": [], "results": [],
                    "failed": (), "undefined": (), "message": "", "statustexts": [], "correct": False,
                    "next_state": "Idle", "outcome": "incorrect", "t_vehicle": 0.0,
                    "reward_terms": StepTerms(-1.0)}
    assert mask.tolist() == [1, 0, 0, 0, 0, 0] and (r, terminated, truncated) == (-1.0, False, False)
    assert reward.calls == [{"correct": False, "next_state": "Idle", "failed": (), "margins": {},
                             "terminated": False}]


def test_a_correct_action_reports_its_window_as_the_vehicle_flew_it():
    env = make_toy_env(vehicle=StampingVehicle())
    env.reward_function = reward = Recording()
    env.reset(seed=1)
    _, r, terminated, truncated, info = env.step(ARM)
    samples = info.pop("samples")
    assert info.pop("action_mask").tolist() == [0, 1, 0, 0, 0, 0]
    assert info == {"state": "Idle", "event": "arm", "correct": True, "next_state": "Ready", "outcome": "DONE",
                    "message": "ACCEPTED", "sample_times": [0.75, 1.25, 1.75, 2.25, 2.75, 3.25],
                    "t_accepted": 0.25, "settle": 0.0, "results": [SampleVerdict((), (), {})] * 6,
                    "statustexts": [(0.1, "INFO", "Arming motors")], "failed": (), "undefined": (),
                    "t_vehicle": 3.25, "reward_terms": StepTerms(1.0)}
    assert len(samples) == 6 and all(s[BATTERY] == 99.0 for s in samples)
    assert (r, terminated, truncated) == (1.0, False, False)
    assert reward.calls[-1] == {"correct": True, "next_state": "Ready", "failed": [], "margins": {},
                                "terminated": False}
    obs, *_, info = env.step(TAKEOFF)  # the frame holds the window's last sample (altitude from 0..100 m)
    altitudes = [sample[ALT] for sample in info["samples"]]
    assert obs[len(env.state_names)] == pytest.approx(altitudes[-1] / 100) and altitudes[-1] - altitudes[-2] > 0.5


def test_without_sample_times_the_samples_are_taken_a_period_apart_from_the_start():
    class Unstamped(FakeVehicle):
        def execute(self, event, window):
            r = super().execute(event, window)
            r.sample_times = r.sample_times[:-1]  # one short: not the times of these samples
            return r

    env = make_toy_env(vehicle=Unstamped())
    env.reset(seed=1)
    info = env.step(ARM)[4]
    assert info["sample_times"] is None and info["t_accepted"] == 0.0 and len(info["samples"]) == 6


def test_a_window_without_samples_leaves_every_key_absent_in_the_next_frame():
    class Silent(FakeVehicle):
        def execute(self, event, window):
            r = super().execute(event, window)
            r.samples, r.sample_times = [], []
            return r

    gateway = FakeGateway()
    env = make_toy_env(vehicle=Silent(), gateway=gateway, history=2)
    env.reward_function = reward = Recording()
    first = env.reset(seed=1)[0]
    obs, r, *_, info = env.step(ARM)
    frame = len(obs) // 2
    np.testing.assert_array_equal(obs[:frame], first[frame:])  # the older frame, then the new one
    n = len(env.state_names)
    assert obs[frame:frame + n].tolist() == [0, 1, 0, 0, 0, 0] and not obs[frame + n:].any()
    assert info["results"] == [] and info["failed"] == () and r == 1.0
    assert reward.calls[-1]["margins"] == {}
    assert gateway.calls == 0  # nothing to evaluate: no call to the gateway


def test_a_vehicle_link_giving_only_the_required_fields_is_read_with_their_defaults():
    """A VehicleLink's result needs outcome, samples, t_start and t_end; the rest has defaults (no message, no
    sample times, accepted when sent, no STATUSTEXT, neither crashed nor in failsafe)."""
    from types import SimpleNamespace

    class Plain(FakeVehicle):
        def execute(self, event, window):
            r = super().execute(event, window)
            return SimpleNamespace(outcome=r.outcome, samples=r.samples, t_start=r.t_start, t_end=r.t_end)

    env = make_toy_env(vehicle=Plain())
    env.reset(seed=1)
    _, r, terminated, truncated, info = env.step(ARM)
    assert (info["message"], info["sample_times"], info["t_accepted"], info["statustexts"]) == ("", None, 0.0, [])
    assert (r, terminated, truncated, info["outcome"]) == (1.0, False, False, "DONE")


def test_the_reward_is_told_the_window_violations_and_the_last_sample_margins():
    class Margins(FakeGateway):
        def evaluate(self, state, sample):
            r = super().evaluate(state, sample)
            return Result(r.failed, r.undefined, margins={"C1": 12 - sample[ALT]} if state == "High" else {})

    env = make_toy_env(gateway=Margins())
    env.reward_function = reward = Recording()
    env.reset(seed=1)
    for a in (ARM, TAKEOFF, CLIMB, CLIMB):
        info = env.step(a)[4]
    told = reward.calls[-1]
    assert told["failed"] == ["C1"] and told["next_state"] == "High" and told["terminated"] is False
    assert told["margins"] == {"C1": pytest.approx(12 - info["samples"][-1][ALT])}
    assert info["results"][-1].margins == told["margins"]


def test_a_lost_vehicle_truncates_with_the_reason_and_keeps_the_observation(caplog):
    env = make_toy_env(vehicle=FakeVehicle(lose_link_after=2))
    env.reset(seed=1)
    obs_before = env.step(ARM)[0]
    with caplog.at_level(logging.WARNING, logger="aitester.env"):
        obs, r, terminated, truncated, info = env.step(TAKEOFF)
    reason = "vehicle fake vehicle stopped answering during takeoff: no HEARTBEAT for 3 s"
    assert info.pop("action_mask").tolist() == [0, 1, 0, 0, 0, 0]
    assert info == {"state": "Ready", "event": "takeoff", "samples": [], "sample_times": [], "results": [],
                    "failed": (), "undefined": (), "message": "", "statustexts": [], "correct": True,
                    "next_state": "Ready", "outcome": "LINK_LOST", "abort_reason": reason, "t_vehicle": 3.0,
                    "episode_outcome": "link_lost"}
    assert (r, terminated, truncated) == (0.0, False, True) and env.state == "Ready"
    np.testing.assert_array_equal(obs, obs_before)
    assert caplog.messages == [f"{reason}; episode aborted"]
    with pytest.raises(RuntimeError, match=r"^step\(\) called before reset\(\) or after the episode ended$"):
        env.step(TAKEOFF)


def test_a_step_before_reset_or_outside_the_action_space_is_refused():
    env = make_toy_env()
    with pytest.raises(RuntimeError, match=r"^step\(\) called before reset\(\) or after the episode ended$"):
        env.step(ARM)
    env.reset(seed=1)
    with pytest.raises(ValueError, match=r"^action 6 is not in Discrete\(6\)$"):
        env.step(6)


def test_a_failsafe_ends_the_episode_as_a_crash():
    class Failsafe(FakeVehicle):
        def execute(self, event, window):
            r = super().execute(event, window)
            r.failsafe = event == "Takeoff"
            return r

    env = make_toy_env(vehicle=Failsafe())
    env.reward_function = reward = Recording()
    env.reset(seed=1)
    assert env.step(ARM)[2:4] == (False, False)
    _, _, terminated, truncated, info = env.step(TAKEOFF)
    assert terminated and not truncated and info["episode_outcome"] == "crash"
    assert reward.calls[-1]["terminated"] is True


def test_reaching_the_goal_on_the_last_allowed_step_terminates_without_truncating():
    env = make_toy_env(max_episode_steps=4)
    env.reset(seed=1)
    results = [env.step(a) for a in (ARM, TAKEOFF, LAND, DISARM)]
    assert [r[2:4] for r in results] == [(False, False)] * 3 + [(True, False)]
    assert results[-1][4]["episode_outcome"] == "goal"
    one = make_toy_env(max_episode_steps=1)
    one.reset(seed=1)
    assert one.step(ARM)[2:4] == (False, True)


def settling_model(tmp_path, seconds: float) -> dict:
    """The toy machine with its model file in ``tmp_path``, a settle file giving High ``seconds``, and a
    constraint C0 that names no state."""
    d = describe()
    d["model_file"] = str(tmp_path / "toy.uml")
    d["constraints"].insert(0, {"id": "C0", "states": [], "text": "battery < 0", "keys": [BATTERY]})
    (tmp_path / "toy.settle.json").write_text(json.dumps({"settle": {"High": {"seconds": seconds,
                                                                              "why": "the climb's ramp"}}}))
    return d


class FailingInHigh(GatewayOf):
    """In High every sample breaks C0 (no state) and C1 (High's), and C3 (a state's) cannot be evaluated."""

    def evaluate(self, state, sample):
        if state != "High":
            return super().evaluate(state, sample)
        return Result(("C0", "C1"), ("C3",), margins={"C0": -1.0, "C1": -2.0, "C3": None})


def test_while_an_entered_state_settles_only_constraints_that_name_no_state_are_judged(tmp_path):
    env = make_toy_env(gateway=FailingInHigh(settling_model(tmp_path, 1.0)))
    env.reset(seed=1)
    env.step(ARM)
    env.step(TAKEOFF)
    info = env.step(CLIMB)[4]  # Low -> High: t_accepted 6.0, samples at 6.5 (settling), 7.0, ... (judged)
    assert info["settle"] == 1.0 and info["sample_times"][:2] == [6.5, 7.0]
    settled = SampleVerdict(("C0", "C1"), ("C3",), {"C0": -1.0, "C1": -2.0, "C3": None})
    assert info["results"] == [SampleVerdict(("C0",), (), {"C0": -1.0})] + [settled] * 5
    assert info["failed"] == ("C0", "C1") and info["undefined"] == ("C3",)
    again = env.step(CLIMB)[4]  # High -> High enters nothing: judged from the first sample on
    assert again["settle"] == 0.0 and again["results"] == [settled] * 6
    assert env.describe_config()["settle"] == {"file": str(tmp_path / "toy.settle.json"),
                                               "seconds": {"High": 1.0}}


def test_without_sample_times_the_settle_time_counts_from_the_start_a_period_per_sample(tmp_path):
    class Unstamped(FakeVehicle):
        def execute(self, event, window):
            r = super().execute(event, window)
            r.sample_times = []
            return r

    env = make_toy_env(gateway=FailingInHigh(settling_model(tmp_path, 1.5)), vehicle=Unstamped())
    env.reset(seed=1)
    env.step(ARM)
    env.step(TAKEOFF)
    info = env.step(CLIMB)[4]  # taken at 6.5, 7.0, 7.5, ...: the first two within 1.5 s of 6.0
    assert info["sample_times"] is None
    assert [r.failed for r in info["results"]] == [("C0",)] * 2 + [("C0", "C1")] * 4


def test_a_constraint_undefined_in_one_sample_and_failed_in_another_is_reported_failed_only():
    class Flickering(FakeGateway):
        def evaluate(self, state, sample):
            if state != "High":
                return super().evaluate(state, sample)
            return Result(("C1",), ()) if sample[ALT] > 9 else Result((), ("C1",))

    env = make_toy_env(gateway=Flickering())
    env.reset(seed=1)
    for a in (ARM, TAKEOFF):
        env.step(a)
    info = env.step(CLIMB)[4]  # 5 -> 10 m
    assert info["failed"] == ("C1",) and info["undefined"] == ()


def test_the_run_configuration_records_every_setting_of_the_environment():
    env = make_toy_env(window=2.0, sample_period=0.25, max_episode_steps=9, history=2, faults=["GPS_GLITCH"])
    assert env.describe_config() == {
        "window": 2.0, "sample_period": 0.25, "max_episode_steps": 9, "history": 2,
        "observation_keys": ["LocationGlobalRelative.altitude_AGL", "UAV.airspeed", "UAV.groundspeed",
                             "Attitude.roll", "Attitude.pitch", "Attitude.yaw", "UAV.heading", "Battery.level",
                             "RangeFinder.distance"],
        "faults": ["GPS_GLITCH"], "vehicle": "fake vehicle", "settle": {"file": None, "seconds": {}},
        "flight_events": FLIGHT_EVENTS}
    defaults = make_toy_env().describe_config()
    assert (defaults["window"], defaults["sample_period"], defaults["max_episode_steps"], defaults["history"],
            defaults["faults"]) == (3.0, 0.5, 60, 1, [])


def test_an_event_flies_the_first_of_its_stereotypes_the_vehicle_implements():
    d = describe()
    d["events"][0]["stereotypes"] = ["Flip", "Arm", "Takeoff"]
    env = make_toy_env(gateway=GatewayOf(d))
    assert env.describe_config()["flight_events"]["arm"] == "Arm"


def test_closing_closes_the_vehicle_and_leaves_a_gateway_it_was_given_open():
    vehicle, gateway = FakeVehicle(), FakeGateway()
    env = make_toy_env(vehicle=vehicle, gateway=gateway)
    env.close()
    assert vehicle.closed and not gateway.closed
    env.close()  # twice is harmless


@pytest.mark.parametrize("settings, message", [
    ({"window": 0.0}, "need 0 < sample_period <= window, got sample_period=0.5, window=0.0"),
    ({"window": 0.25, "sample_period": 0.25 + 1e-9}, "need 0 < sample_period <= window, got "
                                                      "sample_period=0.250000001, window=0.25"),
    ({"sample_period": 0.0}, "need 0 < sample_period <= window, got sample_period=0.0, window=3.0"),
    ({"max_episode_steps": 0}, "max_episode_steps and history must be >= 1, got 0, 1"),
    ({"history": 0}, "max_episode_steps and history must be >= 1, got 60, 0"),
    ({"unflown_events": "skip"}, "unflown_events must be 'error' or 'mask', got 'skip'"),
])
def test_bad_settings_are_refused_naming_them(settings, message):
    with pytest.raises(ValueError) as refused:
        make_toy_env(**settings)
    assert str(refused.value) == message


def test_the_smallest_good_settings_are_taken():
    env = make_toy_env(window=0.25, sample_period=0.25, max_episode_steps=1, history=1)
    assert (env.window, env.sample_period, env.max_episode_steps, env.history) == (0.25, 0.25, 1, 1)
    assert make_toy_env(unflown_events="mask").unflown_events == ()


def test_an_environment_without_a_gateway_needs_its_model_and_constraints():
    with pytest.raises(ValueError) as refused:
        UASTestEnv(model="toy.uml", constraints=[], vehicle=FakeVehicle())
    assert str(refused.value) == "UASTestEnv needs model and constraints files, or an open gateway"
    with pytest.raises(ValueError, match="^UASTestEnv needs model and constraints files"):
        UASTestEnv(constraints="toy.ocl", vehicle=FakeVehicle())


def machine_error(change) -> str:
    d = describe()
    change(d)
    with pytest.raises(ValueError) as refused:
        make_toy_env(gateway=GatewayOf(d))
    return str(refused.value)


def test_a_machine_the_environment_cannot_fly_is_refused_naming_the_model_and_what_is_wrong():
    assert machine_error(lambda d: d.update(states=[])) == (
        "toy.uml: the flight state machine has 0 states and 6 events; the environment needs at least one of each")
    assert machine_error(lambda d: d.update(events=[])).startswith("toy.uml: the flight state machine has 6 states "
                                                                   "and 0 events")
    assert machine_error(lambda d: d.pop("model_file") and d.update(events=[])).startswith(
        "?: the flight state machine")
    assert machine_error(lambda d: d["states"][0].update(initial=False)) == (
        "toy.uml: the flattened state machine must have exactly one initial state, has none")
    assert machine_error(lambda d: d["transitions"][1].update(target="Hover")) == (
        "toy.uml: transition Ready --takeoff--> Hover names unknown target state 'Hover'")
    assert machine_error(lambda d: d["transitions"][1].update(source="Parked")) == (
        "toy.uml: transition Parked --takeoff--> Low names unknown source state 'Parked'")
    assert machine_error(lambda d: d["transitions"][1].update(event="jump")) == (
        "toy.uml: transition Ready --jump--> Low names unknown event 'jump'")


def test_the_errors_name_the_model_file_given_else_the_one_described_else_a_question_mark():
    d = describe()
    d["states"][0]["initial"] = False
    with pytest.raises(ValueError, match=r"^Copter.uml: the flattened state machine must have exactly one"):
        UASTestEnv(model="Copter.uml", gateway=GatewayOf(d), vehicle=FakeVehicle())

    class Grounded(FakeVehicle):
        events = frozenset(FLIGHT_EVENTS.values()) - {"Disarm", "Land"}

    with pytest.raises(ValueError, match=r"^Copter.uml: events with no flight-event stereotype that fake vehicle "
                                         r"implements: land \['Land'\], disarm \['Disarm'\] \(it implements"):
        UASTestEnv(model="Copter.uml", gateway=FakeGateway(), vehicle=Grounded())
    anonymous = describe()
    del anonymous["model_file"]
    with pytest.raises(ValueError, match=r"^\?: events with no flight-event stereotype"):
        make_toy_env(gateway=GatewayOf(anonymous), vehicle=Grounded())


def test_an_event_the_vehicle_does_not_fly_is_refused_or_masked_as_asked(caplog):
    class NoDisarm(FakeVehicle):
        events = frozenset(FLIGHT_EVENTS.values()) - {"Disarm"}

    with pytest.raises(ValueError) as refused:
        make_toy_env(vehicle=NoDisarm())
    assert str(refused.value) == (
        "toy.uml: events with no flight-event stereotype that fake vehicle implements: disarm ['Disarm'] (it "
        "implements ['Arm', 'DecreaseAltitude', 'IncreaseAltitude', 'Land', 'Takeoff'])")
    with caplog.at_level(logging.WARNING, logger="aitester.env"):
        env = make_toy_env(vehicle=NoDisarm(), unflown_events="mask")
    assert caplog.messages == ["fake vehicle does not fly disarm ['Disarm']: never allowed"]
    assert env.unflown_events == ("disarm",) and "disarm" not in env.describe_config()["flight_events"]
    assert all(env.action_mask(state)[DISARM] == 0 for state in env.state_names)
    assert env.action_mask("Landed").tolist() == [0, 0, 0, 0, 0, 0]
    assert env.action_mask("Low").tolist() == [0, 0, 1, 0, 1, 0]  # the other events as the machine has them


def test_a_single_guarded_transition_is_taken_only_when_its_guard_holds():
    d = describe()
    d["transitions"] = [t for t in d["transitions"] if (t["source"], t["event"]) != ("Low", "climb")]
    d["transitions"].append({"source": "Low", "event": "climb", "target": "High", "guard": "altitude >= 12"})

    class Guarded(GatewayOf):
        def resolve(self, state, event, sample):
            self.calls += 1
            return "High" if sample[ALT] >= 12 else None

    env = make_toy_env(gateway=Guarded(d))
    env.reset(seed=1)
    env.step(ARM)
    env.step(TAKEOFF)
    assert env.step(CLIMB)[4]["next_state"] == "Low"  # at 10 m: no guard holds, the state stays
    assert env.step(CLIMB)[4]["next_state"] == "High"  # at 15 m it holds


def test_a_target_outside_the_machine_is_refused_by_name():
    class Lost(FakeGateway):
        def resolve(self, state, event, sample):
            return "Orbit"

    env = make_toy_env(gateway=Lost())
    env.reset(seed=1)
    for a in (ARM, TAKEOFF, CLIMB):
        env.step(a)
    with pytest.raises(ValueError) as refused:
        env.step(DESCEND)
    assert str(refused.value) == "gateway resolved High --descend--> to unknown state 'Orbit'"


def test_observations_are_scaled_from_their_ranges_and_clipped():
    env = make_toy_env(observation_keys={"altitude": ALT, "battery": BATTERY},
                       key_ranges={ALT: (10.0, 30.0), BATTERY: (50.0, 100.0)})
    assert env.observation_keys == [ALT, BATTERY] and env.observation_space.shape == (6 + 4,)
    frame = env._frame("Low", {ALT: 15.0, BATTERY: 20.0})
    assert frame.dtype == np.float32
    assert frame.tolist() == [0, 0, 1, 0, 0, 0, 0.25, 0.0, 1, 1]
    assert env._frame("Low", {ALT: 45.0, BATTERY: 75.0}).tolist()[6:] == [1.0, 0.5, 1, 1]
    assert env._frame("Low", {ALT: float("nan")}).tolist()[6:] == [0, 0, 0, 0]


def test_the_model_s_own_keys_or_a_list_of_keys_are_observed():
    assert make_toy_env(observation_keys="model").observation_keys == sorted([ALT, BATTERY, DISTANCE])
    assert make_toy_env(observation_keys=[BATTERY, ALT]).observation_keys == [BATTERY, ALT]


def test_a_key_with_an_empty_range_is_refused():
    with pytest.raises(ValueError) as refused:
        make_toy_env(observation_keys=[ALT], key_ranges={ALT: (5.0, 5.0)})
    assert str(refused.value) == f"observation keys ['{ALT}'] have empty ranges [(5.0, 5.0)]"


def test_the_outcome_is_named_by_the_vehicle_s_outcome_name():
    class Refusing(FakeVehicle):
        def execute(self, event, window):
            r = super().execute(event, window)
            r.outcome = Outcome.REFUSED if event == "Arm" else "timed out"
            return r

    env = make_toy_env(vehicle=Refusing())
    env.reset(seed=1)
    assert env.step(ARM)[4]["outcome"] == "REFUSED"
    assert env.step(TAKEOFF)[4]["outcome"] == "timed out"
