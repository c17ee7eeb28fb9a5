"""The ``aitester`` command end to end with tiny budgets, on the real gateway and the embedded simulator; each
test checks the run folder it leaves (Contract 4)."""

import csv
import json
import os
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from aitester.config import REPO_ROOT, system_files
from aitester.gateway import DEFAULT_JAR, JAR_ENV
from aitester.results import read_run

pytestmark = pytest.mark.e2e

# The jar the gateway starts: $UAST_MODEL_HANDLER_JAR, else the repo's Maven build.
JAR = Path(os.environ.get(JAR_ENV) or DEFAULT_JAR)
MODEL, CONSTRAINTS = system_files("ArduCopter")
TINY = ["--max-episode-steps", "4", "--no-progress", "--seed", "3"]

if not JAR.exists() or not MODEL.exists() or not all(c.exists() for c in CONSTRAINTS):
    pytest.skip(f"{JAR} or {MODEL} does not exist yet (./build.sh build)", allow_module_level=True)


def aitester(*args, returncode=0):
    proc = subprocess.run([sys.executable, "-m", "aitester.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=900)
    assert proc.returncode == returncode, proc.stderr[-3000:]
    return proc.stdout.strip().splitlines()[-1] if returncode == 0 else proc.stderr


def test_train_then_eval_then_report(tmp_path):
    run = tmp_path / "train"
    assert aitester("train", "--episodes", 2, "--run-dir", run, *TINY) == str(run)
    r = read_run(run)
    assert [e.episode for e in r.episodes] == [0, 1] and r.config["agent"] == "dqn-lstm"
    assert (run / "model.zip").exists() and (run / "checkpoints" / "resume.zip").exists()
    assert (run / "paths.txt").read_text().count("\n") == 2
    assert any((run / "tensorboard").iterdir())
    assert r.samples, "samples.csv has the evaluated samples"
    for s in r.samples:  # every sample's margins, signed by its verdicts, none where undefined
        assert s.margins, (s.episode, s.step)
        assert {c for c, m in s.margins.items() if m is not None and m < 0} == set(s.failed), s
        assert {c for c, m in s.margins.items() if m is None} == set(s.undefined), s
    evaluation = tmp_path / "eval"
    aitester("eval", "--load", run / "model.zip", "--episodes", 1, "--run-dir", evaluation, *TINY)
    assert len(read_run(evaluation).episodes) == 1
    report = Path(aitester("report", run))
    # the report's configuration table: the run's agent, seed, episodes asked for, ..., episodes flown
    assert report.name == "report.md" and report.is_relative_to(run)
    assert re.search(r"^\| \S+ \| dqn-lstm \| 3 \| 2 \| .* \| 2 \|$", report.read_text(), re.M), report.read_text()


def test_experiment_writes_all_phases_and_the_report(tmp_path):
    out = tmp_path / "exp"
    report = Path(aitester("experiment", "--episodes", 2, "--eval-episodes", 1, "--run-dir", out, *TINY))
    text = report.read_text()
    # the configuration table: agent, seed (evaluation episodes are seeded apart from training's), episodes
    # asked for, ..., episodes flown
    for phase, agent, seed, n in (("aitester-train", "dqn-lstm", 3, 2), ("random-train", "random", 3, 2),
                                  ("aitester-eval", "dqn-lstm", 1003, 1), ("random-eval", "random", 1003, 1)):
        assert re.search(rf"^\| {phase} \| {agent} \| {seed} \| {n} \| .* \| {n} \|$", text, re.M), phase
    meta = json.loads((out / "experiment.json").read_text())
    assert meta["faults"] == ["TAKEOFF_OVERSHOOT", "CIRCLE_YAW_OVERSHOOT", "POSHOLD_ROLL_OSC"]
    for phase, n in (("aitester-train", 2), ("random-train", 2), ("aitester-eval", 1), ("random-eval", 1)):
        assert len(read_run(out / phase).episodes) == n, phase
    assert read_run(out / "random-train").config["agent"] == "random"
    assert (out / "aitester-train" / "model.zip").exists()


def test_experiment_records_every_constraint_file_with_its_hash(tmp_path):
    out = tmp_path / "exp"
    aitester("experiment", "--episodes", 1, "--eval-episodes", 1, "--run-dir", out, "--faults", "none", *TINY)
    meta = json.loads((out / "aitester-train" / "run.json").read_text())
    names = [str(c.relative_to(REPO_ROOT)) for c in CONSTRAINTS]
    assert meta["config"]["constraints"] == names
    assert sorted(meta["sha256"]["constraints"]) == sorted(names)
    assert all(len(h) == 64 for h in meta["sha256"]["constraints"].values())
    # The gateway read every file: the model's constraints are those of all of them together.
    ids = {c["id"] for c in meta["config"]["model_info"]["constraints"]}
    for c in CONSTRAINTS:
        assert set(re.findall(r"^\s*inv\s+(\w+)", c.read_text(), re.M)) <= ids, c


def test_fly_writes_a_log_that_eval_log_reads(tmp_path):
    log = tmp_path / "flight.csv"
    last = aitester("fly", "--events", "armUAV,takeoff,holdPosition,landUAV,disarmUAV", "--seed", "2",
                    "--faults", "POSHOLD_ROLL_OSC", "--csv", log)
    assert "(the flight ended: goal)" in last
    with log.open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[:2] == ["state", "time"]
    times = [float(r["time"]) for r in rows]
    assert times == sorted(times)
    per_state = Counter(r["state"] for r in rows)
    assert list(per_state) == ["Armed", "TakeOff", "PositionHold", "Landing", "Landed"]
    table = subprocess.run(["java", "-jar", str(JAR), "eval-log", "--model", str(MODEL),
                            *[a for c in CONSTRAINTS for a in ("--constraints", str(c))], "--log", str(log)],
                           capture_output=True, text=True, timeout=300, check=True).stdout.splitlines()
    counted = {line.split()[0]: (int(line.split()[1]), line) for line in table[1:] if line.strip()}
    assert {s: n for s, (n, _) in counted.items()} == dict(per_state)
    # The seeded roll oscillation shows in position hold (shared-models/ArduCopter/faults.json).
    assert "C31_poshold_roll" in counted["PositionHold"][1]


def test_fly_refuses_an_event_the_machine_does_not_allow(tmp_path):
    err = aitester("fly", "--events", "armUAV,landUAV", "--csv", tmp_path / "x.csv", returncode=2)
    assert "event 2 (landUAV) is not allowed in state Armed" in err and not (tmp_path / "x.csv").exists()
