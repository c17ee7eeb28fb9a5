"""The autopilot's STATUSTEXTs are events of the test: ``aitester`` records them in each step's row of steps.csv
and in run.log, and shows them on the terminal only with ``-v`` (the CLI as a user runs it, on the embedded
simulator with the BATT_CLIFF fault, whose collapsing pack makes the autopilot send a CRITICAL "Battery 1 is
low" about two minutes of vehicle time into a flight); run.json records the settle times the samples were
judged with."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from aitester.config import gateway_constraints, system_files
from aitester.gateway import DEFAULT_JAR, JAR_ENV

pytestmark = pytest.mark.e2e

JAR = Path(os.environ.get(JAR_ENV) or DEFAULT_JAR)
MODEL, CONSTRAINTS = system_files("ArduCopter")
BATTERY_LOW = "CRITICAL: Battery 1 is low"
SCRIPTED_AGENT = '''
from aitester.agents.base import Agent


class Script(Agent):
    """Plays the actions of hyperparameter "opening", then repeats those of "cycle"."""

    name = "script"
    learns = False

    def __init__(self, observation_space, action_space, *, seed, hyperparameters=None):
        super().__init__(observation_space, action_space, seed=seed)
        self.opening, self.cycle = list(hyperparameters["opening"]), list(hyperparameters["cycle"])
        self.k = 0

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        self.k = 0 if episode_start else self.k + 1
        if self.k < len(self.opening):
            return self.opening[self.k], None
        return self.cycle[(self.k - len(self.opening)) % len(self.cycle)], None
'''


@pytest.fixture(scope="module")
def actions():
    """Action numbers of the events the scripted flight uses, in the model's event order."""
    if not JAR.exists():
        pytest.skip(f"{JAR} is not built yet (./build.sh build)")
    from aitester.gateway import ModelGateway
    with ModelGateway(model=str(MODEL), constraints=gateway_constraints(CONSTRAINTS)) as gateway:
        events = [e["name"] for e in gateway.describe()["events"]]
    return {name: events.index(name) for name in ("armUAV", "takeoff", "holdPosition", "startLoiter")}


@pytest.mark.parametrize("verbose", [False, True], ids=["quiet", "verbose"])
def test_autopilot_messages_are_recorded_and_shown_only_with_v(tmp_path, actions, verbose):
    (tmp_path / "scripted_agent.py").write_text(SCRIPTED_AGENT)
    run_dir = tmp_path / "run"
    opening = [actions["armUAV"], actions["takeoff"], actions["holdPosition"]]
    cycle = [actions["startLoiter"], actions["holdPosition"]]
    command = [sys.executable, "-m", "aitester.cli", *(["-v"] if verbose else []), "train",
               "--agent", "scripted_agent:Script", "--hp", f"opening={opening}", "--hp", f"cycle={cycle}",
               "--episodes", "1", "--faults", "BATT_CLIFF", "--max-episode-steps", "60", "--run-dir", str(run_dir),
               "--no-tensorboard", "--no-progress"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=900)
    assert done.returncode == 0, done.stderr
    with (run_dir / "steps.csv").open() as f:
        said = [row["autopilot"] for row in csv.DictReader(f)]
    assert any(BATTERY_LOW in text for text in said), said
    assert any("INFO: Arming motors" in text for text in said)
    assert "CRITICAL autopilot: Battery 1 is low" in (run_dir / "run.log").read_text()
    terminal = done.stdout + done.stderr
    assert ("Battery 1 is low" in terminal) is verbose, terminal
    settle = json.loads((run_dir / "run.json").read_text())["config"]["settle"]
    assert Path(settle["file"]).name == "ArduCopter.settle.json" and settle["seconds"]["PositionHold"] > 0
