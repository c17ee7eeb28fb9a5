"""Export of a recorded test path as a standalone pytest file (end to end: test_replay.py records an episode on
the embedded simulator, exports it and runs the exported file)."""
from __future__ import annotations

import ast
import hashlib
from dataclasses import dataclass
from pathlib import Path

import pytest

from aitester.config import episode_seed
from aitester.export import export_test, vehicle_seed_of
from aitester.results import EpisodeRecord, RunWriter, StepRecord


@dataclass(frozen=True)
class _Evaluation:
    failed: tuple[str, ...]
    undefined: tuple[str, ...] = ()


def _run(tmp_path: Path, *, parts: int = 1) -> Path:
    model = tmp_path / "toy.uml"
    model.write_text("<uml/>")
    files = [tmp_path / "toy.ocl", tmp_path / "toy-faults.ocl"][:parts]
    for k, f in enumerate(files):
        f.write_text(f"-- toy part {k}\n")
    # One file is recorded as a string, as in run.json of runs before several files were accepted.
    constraints = str(files[0]) if parts == 1 else [str(f) for f in files]
    info = {"states": [], "transitions": [], "constraints": [],
            "events": [{"name": "arm", "stereotypes": ["Arm"]}, {"name": "climb", "stereotypes":
                                                                  ["IncreaseAltitude", "Climb"]}]}
    config = {"agent": "random", "seed": 9, "episodes": 1, "phase": "random", "model": str(model),
              "constraints": constraints, "faults": ["BATTERY_DRAIN"], "vehicle": "embedded", "window": 2.5,
              "sample_period": 0.5, "max_episode_steps": 60, "hyperparameters": {}, "model_info": info}
    run_dir = tmp_path / "random-eval"
    seed = episode_seed(9, 0)
    with RunWriter(run_dir, config) as w:
        rows = [("Idle", "arm", True, "Armed", ()), ("Armed", "arm", False, "Armed", ()),
                ("Armed", "climb", True, "Climb", ("C4", "C5")), ("Climb", "climb", True, "Climb", ("C5",))]
        for k, (state, event, correct, next_state, failed) in enumerate(rows):
            w.write_step(StepRecord(0, k, state, ["arm", "climb"].index(event), event, correct, next_state,
                                    1.0 + len(failed), failed, (), "DONE", 2.5 * k, 0.1))
        w.write_episode(EpisodeRecord(0, 7.0, 4, "truncated", ("Idle", "Armed", "Climb"), ("C4", "C5"), 1.0,
                                      seed))
    return run_dir


def _constants(path: Path) -> dict:
    tree = ast.parse(path.read_text())
    return {node.targets[0].id: ast.literal_eval(node.value) for node in tree.body
            if isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name)
            and node.targets[0].id != "MODEL" and node.targets[0].id != "CONSTRAINTS"}


def test_exported_file_flies_the_correct_events_with_the_recorded_violations(tmp_path):
    run_dir = _run(tmp_path)
    out = export_test(run_dir, 0, tmp_path / "tests" / "test_ep0.py")
    assert out == tmp_path / "tests" / "test_ep0.py"
    c = _constants(out)
    assert c["STEPS"] == [(0, "arm", ("Arm",), "Armed", ()),
                          (2, "climb", ("IncreaseAltitude", "Climb"), "Climb", ("C4", "C5")),
                          (3, "climb", ("IncreaseAltitude", "Climb"), "Climb", ("C5",))]
    assert c["SIM_SEED"] == 9
    assert c["VEHICLE_SEED"] == vehicle_seed_of(episode_seed(9, 0))
    assert (c["FAULTS"], c["WINDOW"], c["SAMPLE_PERIOD"]) == (["BATTERY_DRAIN"], 2.5, 0.5)
    assert c["MODEL_SHA256"] == hashlib.sha256(b"<uml/>").hexdigest()
    source = out.read_text()
    assert f"MODEL = resolve_repo_path({str((tmp_path / 'toy.uml').resolve())!r})" in source  # outside the repo
    assert "def test_replay_random_episode_0():" in source
    compile(source, str(out), "exec")


def test_export_up_to_a_step_stops_there(tmp_path):
    out = export_test(_run(tmp_path), 0, tmp_path / "t.py", upto_step=2)
    assert [s[0] for s in _constants(out)["STEPS"]] == [0, 2]
    assert "def test_replay_random_episode_0_to_step_2():" in out.read_text()


def test_export_of_a_missing_episode_or_step_is_a_clear_error(tmp_path):
    run_dir = _run(tmp_path)
    with pytest.raises(KeyError, match="no episode 5 in episodes.csv"):
        export_test(run_dir, 5, tmp_path / "t.py")
    with pytest.raises(ValueError, match="episode 0 has no step 9"):
        export_test(run_dir, 0, tmp_path / "t.py", upto_step=9)


def test_every_constraint_file_is_named_and_checked_against_its_hash(tmp_path):
    out = export_test(_run(tmp_path, parts=2), 0, tmp_path / "t.py")
    source = out.read_text()
    files = [str((tmp_path / n).resolve()) for n in ("toy.ocl", "toy-faults.ocl")]
    assert f"CONSTRAINTS = [resolve_repo_path(p) for p in {files!r}]" in source
    assert _constants(out)["CONSTRAINTS_SHA256"] == [
        hashlib.sha256(f"-- toy part {k}\n".encode()).hexdigest() for k in range(2)]
