"""The falsifier and masked Random end to end: ``aitester train --agent ...`` on the real gateway and the embedded
simulator, the falsifier reading the margins Eclipse OCL computed, under the guided reward."""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from aitester.config import system_files
from aitester.gateway import DEFAULT_JAR, JAR_ENV
from aitester.results import read_run

pytestmark = pytest.mark.e2e

JAR = Path(os.environ.get(JAR_ENV) or DEFAULT_JAR)
MODEL, CONSTRAINTS = system_files("ArduCopter")

if not JAR.exists() or not MODEL.exists():
    pytest.skip(f"{JAR} or {MODEL} does not exist yet (./build.sh build)", allow_module_level=True)


def aitester(*args):
    proc = subprocess.run([sys.executable, "-m", "aitester.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout.strip().splitlines()[-1]


def test_the_falsifier_searches_the_embedded_simulator_guided_by_its_margins(tmp_path):
    run_dir = tmp_path / "falsifier"
    aitester("train", "--agent", "falsifier", "--reward", "novelty", "--episodes", 3, "--max-episode-steps", 5,
             "--seed", 3, "--run-dir", run_dir, "--no-progress", "--no-tensorboard")
    run = read_run(run_dir)
    assert run.config["agent"] == "falsifier" and run.config["reward"] == "novelty"
    assert run.config["reward_settings"] == {"name": "novelty", "gamma": 0.999, "margin_scale": 0.2}
    assert len(run.episodes) == 3 and all(s.correct for s in run.steps)
    with zipfile.ZipFile(run_dir / "model.zip") as z:
        search = json.loads(z.read("data.json"))
    # The best sequence's per-pair minima are the margins of the samples it flew.
    flown = {(s.state, c): m for s in run.samples for c, m in s.margins.items() if m is not None}
    assert search["best_minima"] and all((state, c) in flown for state, c, _ in search["best_minima"])
    assert {tuple(p) for p in search["covered"]} == {(s.next_state, c) for s in run.steps for c in s.failed}


def test_masked_random_flies_only_correct_events(tmp_path):
    run_dir = tmp_path / "masked"
    aitester("train", "--agent", "masked-random", "--episodes", 2, "--max-episode-steps", 5, "--seed", 3,
             "--run-dir", run_dir, "--no-progress", "--no-tensorboard")
    run = read_run(run_dir)
    assert len(run.episodes) == 2 and all(s.correct for s in run.steps)
