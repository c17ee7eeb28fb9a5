"""Replay: record an episode through UASTestEnv + RunRecorder, fly it again, compare the violations.

Unit tests use a deterministic fake vehicle link and a fake gateway (the environment is real); the end-to-end
test uses the real gateway jar and the embedded simulator.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from aitester.config import episode_seed
from aitester.env import UASTestEnv
from aitester.export import export_test, vehicle_seed_of
from aitester.recording import RunRecorder
from aitester.replay import replay
from aitester.results import RunWriter

REPO = Path(__file__).resolve().parents[2]

MODEL_INFO = {
    "model": "Toy", "model_file": "toy.uml", "constraints_file": "toy.ocl",
    "states": [{"name": n, "path": [n], "stereotypes": [n], "initial": n == "Idle", "final": n == "Landed"}
               for n in ("Idle", "Armed", "Takeoff", "Landed")],
    "events": [{"name": e, "stereotypes": [s], "operation": e}
               for e, s in (("arm", "Arm"), ("takeoff", "Takeoff"), ("land", "Land"))],
    "transitions": [{"source": s, "event": e, "target": t, "guard": None}
                    for s, e, t in (("Idle", "arm", "Armed"), ("Armed", "takeoff", "Takeoff"),
                                    ("Takeoff", "land", "Landed"))],
    "observations": [{"key": "UAV.thrust", "class": "Toy", "property": "thrust", "type": "Real"}],
    "constraints": [{"id": "C1", "states": ["Takeoff"], "text": "self.thrust < 0.6", "keys": ["UAV.thrust"]}],
}


@dataclass(frozen=True)
class _Evaluation:
    failed: tuple[str, ...]
    undefined: tuple[str, ...] = ()
    micros: float = 1.0
    margins: dict = field(default_factory=dict)


class _Gateway:
    """C1 fails in Takeoff when the thrust is at least 0.6."""

    def describe(self):
        return MODEL_INFO

    def evaluate_batch(self, state, samples):
        return [_Evaluation(("C1",) if state == "Takeoff" and s["UAV.thrust"] >= 0.6 else ()) for s in samples]

    def resolve(self, state, event, sample):
        raise AssertionError("the toy model has no guards")

    def close(self):
        pass


@dataclass
class _Result:
    samples: list
    t_start: float
    t_end: float
    outcome: str = "DONE"
    message: str = ""
    crashed: bool = False
    failsafe: bool = False


@dataclass
class _Link:
    """A deterministic vehicle: the take-off thrust depends on the seed of the reset."""

    events: frozenset = frozenset({"Arm", "Takeoff", "Land"})
    description: str = "fake"
    resets: list = field(default_factory=list)

    def reset(self, seed):
        self.resets.append(seed)
        self._seed, self._t = seed, 0.0
        return {"UAV.thrust": 0.0}, 0.0

    def execute(self, event, window):
        thrust = {"Arm": 0.1, "Takeoff": 0.5 + (self._seed % 3) * 0.1, "Land": 0.2}[event]
        samples = [{"UAV.thrust": thrust}, {"UAV.thrust": thrust}]
        self._t += window
        return _Result(samples, self._t - window, self._t)

    def close(self):
        pass


def _record(run_dir: Path, episodes: int = 3) -> None:
    config = {"agent": "scripted", "seed": 11, "episodes": episodes, "phase": "random", "model": "toy.uml",
              "constraints": "toy.ocl", "faults": [], "vehicle": "embedded", "window": 3.0,
              "sample_period": 0.5, "max_episode_steps": 10, "hyperparameters": {}, "model_info": MODEL_INFO}
    env = UASTestEnv("toy.uml", "toy.ocl", vehicle=_Link(), seed=11, gateway=_Gateway(), max_episode_steps=10)
    with RunWriter(run_dir, config) as writer:
        recorder = RunRecorder(env, writer, seed=11)
        for _ in range(episodes):
            recorder.reset()
            for event in ("arm", "land", "takeoff", "land"):  # "land" in Armed is incorrect
                recorder.step(env.event_names.index(event))
    env.close()


def test_replay_reproduces_the_recorded_violations(tmp_path):
    run_dir = tmp_path / "run"
    _record(run_dir)
    lines: list[str] = []
    link = _Link()
    for episode in range(3):
        result = replay(run_dir, episode, vehicle=link, gateway=_Gateway(), printer=lines.append)
        assert result.matches, lines
        assert [s.event for s in result.steps] == ["arm", "land", "takeoff", "land"]
        assert [s.replayed_failed for s in result.steps] == [s.original_failed for s in result.steps]
    # the replay resets the vehicle exactly as the run did (and as the exported test will)
    assert link.resets == [vehicle_seed_of(episode_seed(11, e)) for e in range(3)]
    violating = [e for e in range(3) if vehicle_seed_of(episode_seed(11, e)) % 3 >= 1]
    assert violating, "the fixture needs at least one episode that violates C1"
    assert any("C1" in line and line.endswith("ok") for line in lines)


def test_replay_reports_a_violation_that_does_not_come_back(tmp_path):
    run_dir = tmp_path / "run"
    _record(run_dir, episodes=1)
    steps = run_dir / "steps.csv"
    lines = steps.read_text().splitlines()
    # pretend the recorded take-off (step 2) also violated C7
    fields = lines[3].split(",")
    fields[8] = ";".join(filter(None, [fields[8], "C7"]))
    lines[3] = ",".join(fields)
    steps.write_text("\n".join(lines) + "\n")
    printed: list[str] = []
    result = replay(run_dir, 0, vehicle=_Link(), gateway=_Gateway(), printer=printed.append)
    assert not result.matches
    assert [s.match for s in result.steps] == [True, True, False, True]
    assert "C7" in printed[3] and printed[3].endswith("MISMATCH")
    assert printed[-1] == "NOT all reproduced: 3/4 steps match"


def _e2e_ready() -> str | None:
    if not (REPO / "model-handler/target/model-handler.jar").is_file():
        return "model-handler/target/model-handler.jar is not built (./build.sh)"
    if not (REPO / "shared-models/ArduCopter/ArduCopter.uml").is_file():
        return "shared-models/ArduCopter/ArduCopter.uml does not exist yet"
    try:
        from uav_commands.vehicles import EmbeddedVehicle  # noqa: F401
        from aitester.gateway import ModelGateway  # noqa: F401
    except ImportError as e:
        return f"the embedded simulator or the gateway client is not importable yet: {e}"
    if shutil.which("java") is None and not os.environ.get("JAVA_HOME"):
        return "no java on PATH"
    return None


@pytest.mark.e2e
def test_recorded_episode_replays_and_exports_on_the_embedded_simulator(tmp_path):
    """Record a short episode that violates a constraint (the seeded roll oscillation in position hold) on the
    real gateway + embedded simulator; replay it in-process and compare; export it and run the exported pytest
    file."""
    reason = _e2e_ready()
    if reason:
        pytest.skip(reason)
    from aitester.config import relative_to_repo

    model = REPO / "shared-models/ArduCopter/ArduCopter.uml"
    constraints = REPO / "shared-models/ArduCopter/ArduCopter.ocl"
    run_dir = tmp_path / "run"
    faults = ["POSHOLD_ROLL_OSC"]
    env = UASTestEnv(model, constraints, seed=3, max_episode_steps=4, faults=faults)
    try:
        config = {"agent": "scripted", "seed": 3, "episodes": 1, "phase": "random",
                  "model": relative_to_repo(model), "constraints": relative_to_repo(constraints), "faults": faults,
                  "vehicle": "embedded", "window": 3.0, "sample_period": 0.5, "max_episode_steps": 4,
                  "hyperparameters": {}, "model_info": env.model_info}
        with RunWriter(run_dir, config) as writer:
            recorder = RunRecorder(env, writer, seed=3)
            recorder.reset()
            for event in ("armUAV", "takeoff", "holdPosition", "landUAV"):
                recorder.step(env.event_names.index(event))
    finally:
        env.close()
    result = replay(run_dir, 0, printer=None)
    assert [s.replayed_next_state for s in result.steps] == [s.original_next_state for s in result.steps]
    assert "C31_poshold_roll" in result.steps[2].original_failed
    assert result.matches, [(s.step, s.original_failed, s.replayed_failed) for s in result.steps]
    assert [s.replayed_failed for s in result.steps] == [s.original_failed for s in result.steps]
    exported = export_test(run_dir, 0, tmp_path / "exported" / "test_exported.py")
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(exported)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
