"""Samples judged against the state they were flown in, through the real gateway (Eclipse OCL) on the embedded
simulator: every window's samples start after its command was accepted and are later than the previous window's
last one, and a state the step entered is judged by its invariants only once it has settled, as the model's
settle file (shared-models/ArduCopter/ArduCopter.settle.json) says (docs/INTERFACES.md "Samples and windows")."""

import json
import os
from pathlib import Path

import pytest

from aitester.config import gateway_constraints, system_files
from aitester.gateway import DEFAULT_JAR, JAR_ENV
from aitester.settle import settle_file

pytestmark = pytest.mark.e2e

JAR = Path(os.environ.get(JAR_ENV) or DEFAULT_JAR)
MODEL, CONSTRAINTS = system_files("ArduCopter")
PROBES = """package ArduCopter

context ArduCopter

-- Both fail on every sample, so that the verdicts show which samples each kind of constraint judged.
inv S01_poshold_probe: self.oclIsInState(PositionHold) implies self.attitude.roll > 1000
inv S02_everywhere_probe: self.attitude.roll > 1000
inv S03_climb_probe: self.oclIsInState(Climb) implies self.attitude.roll > 1000
inv S04_turning_left_probe: self.oclIsInState(TurningLeft) implies self.attitude.roll > 1000

endpackage
"""
FLIGHT = ("armUAV", "takeoff", "increaseAlt", "turnLeft", "holdPosition")
"""Up, a turn, then a position hold: the boundary where the turn's roll was judged as PositionHold."""


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """The info of each step of FLIGHT, flown once with the project's constraints and the probes."""
    if not JAR.exists():
        pytest.skip(f"{JAR} is not built yet (./build.sh build)")
    from aitester.env import UASTestEnv
    from aitester.gateway import ModelGateway
    probes = tmp_path_factory.mktemp("probes") / "probes.ocl"
    probes.write_text(PROBES)
    with ModelGateway(model=str(MODEL), constraints=gateway_constraints([*CONSTRAINTS, probes])) as gateway:
        env = UASTestEnv(MODEL, [*CONSTRAINTS, probes], gateway=gateway, seed=1, max_episode_steps=len(FLIGHT))
        try:
            env.reset(seed=1)
            infos = [env.step(env.event_names.index(event))[-1] for event in FLIGHT]
            yield env, infos
        finally:
            env.close()


def test_every_window_is_sampled_after_its_command_and_after_the_previous_window(flown):
    _, infos = flown
    assert [i["outcome"] for i in infos] == ["DONE"] * len(FLIGHT), [i["message"] for i in infos]
    for earlier, later in zip(infos, infos[1:]):
        assert later["sample_times"][0] > later["t_accepted"]
        assert later["sample_times"][0] > earlier["sample_times"][-1], (earlier["event"], later["event"])
        assert later["samples"][0] != earlier["samples"][-1]
    for info in infos:
        times = info["sample_times"]
        assert times == sorted(set(times)), f"{info['event']}: a sample time repeats: {times}"


def test_a_state_is_judged_by_its_invariants_once_it_settled(flown):
    """After turnLeft, holdPosition enters PositionHold, which settles for the time its settle file gives: its
    first samples count only the constraints that name no state, the later ones PositionHold's too."""
    env, infos = flown
    hold = infos[FLIGHT.index("holdPosition")]
    assert hold["next_state"] == "PositionHold"
    assert hold["settle"] == env._settle.seconds["PositionHold"] > 0
    settling = [t - hold["t_accepted"] < hold["settle"] for t in hold["sample_times"]]
    assert any(settling) and not all(settling)
    for t, still, verdict in zip(hold["sample_times"], settling, hold["results"]):
        assert "S02_everywhere_probe" in verdict.failed, t
        assert ("S01_poshold_probe" in verdict.failed) is not still, (t, hold["t_accepted"], verdict)
    assert "S01_poshold_probe" in hold["failed"]


STATE_PROBES = {"S01_poshold_probe": "PositionHold", "S03_climb_probe": "Climb", "S04_turning_left_probe": "TurningLeft"}
"""Each probe that names a state, and the state (a part of a flattened state's path) it names."""


@pytest.mark.parametrize("event", FLIGHT)
def test_every_boundary_judges_the_entered_state_once_the_settle_file_says_it_settled(flown, event):
    """At each boundary of the flight the step settles for the longest settle time of the parts of the next
    state that the previous one has not (read here from the settle file itself); its samples taken earlier are
    judged by no constraint that names a state, the later ones by those of the next state only."""
    env, infos = flown
    k = FLIGHT.index(event)
    info = infos[k]
    parts = {s["name"]: {*s["path"], *s["stereotypes"]} for s in env.model_info["states"]}
    before = parts[infos[k - 1]["next_state"] if k else "Disarmed"]
    entered = parts[info["next_state"]] - before
    seconds = {name: entry["seconds"] for name, entry in json.loads(settle_file(MODEL).read_text())["settle"].items()}
    assert info["settle"] == max((seconds.get(p, 0.0) for p in entered), default=0.0)
    for t, verdict in zip(info["sample_times"], info["results"]):
        settled = t - info["t_accepted"] >= info["settle"]
        assert "S02_everywhere_probe" in verdict.failed, t
        for probe, state in STATE_PROBES.items():
            applies = state in parts[info["next_state"]]
            assert (probe in verdict.failed) is (applies and settled), (event, t, info["t_accepted"], probe)


def test_the_samples_of_a_turn_are_never_judged_as_the_hold_that_follows(flown):
    _, infos = flown
    turn = infos[FLIGHT.index("turnLeft")]
    assert turn["next_state"] == "Climb_TurningLeft"
    assert all("S01_poshold_probe" not in verdict.failed for verdict in turn["results"])


def test_a_state_without_a_settle_time_is_judged_from_the_first_sample(flown):
    """takeoff enters TakeOff, which the settle file does not list: judged from the first sample."""
    _, infos = flown
    takeoff = infos[FLIGHT.index("takeoff")]
    assert takeoff["settle"] == 0.0
    assert all("S02_everywhere_probe" in verdict.failed for verdict in takeoff["results"])
