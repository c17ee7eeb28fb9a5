"""Synthetic run directories written through RunWriter, for the report's tests: a toy state machine, an
experiment of four phases whose every count is known by hand."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from aitester.results import EpisodeRecord, RunWriter, StepRecord

MODEL_INFO = {
    "model": "Toy",
    "states": [{"name": n, "path": [n], "stereotypes": [n], "initial": n == "Idle", "final": n == "Landed"}
               for n in ("Idle", "Armed", "Takeoff", "Hover", "Landed")],
    "events": [{"name": e, "stereotypes": [s], "operation": e}
               for e, s in (("arm", "Arm"), ("takeoff", "Takeoff"), ("hold", "HoldPosition"), ("land", "Land"))],
    "transitions": [{"source": s, "event": e, "target": t, "guard": None}
                    for s, e, t in (("Idle", "arm", "Armed"), ("Armed", "takeoff", "Takeoff"),
                                    ("Takeoff", "hold", "Hover"), ("Hover", "hold", "Hover"),
                                    ("Hover", "land", "Landed"))],
    "observations": [],
    "constraints": [{"id": "C1", "states": ["Takeoff"], "text": "self.altitude <= 12", "keys": ["UAV.altitude"]},
                    {"id": "C2", "states": ["Hover"], "text": "", "keys": []},
                    {"id": "C3", "states": [], "text": "", "keys": []}],
}
EVENTS = ["arm", "takeoff", "hold", "land"]


@dataclass(frozen=True)
class _Evaluation:
    failed: tuple[str, ...]
    undefined: tuple[str, ...] = ()


def write_run(run_dir: Path, tmp_path: Path, phase: str, agent: str,
              episodes: list[list[tuple[str, str, str, bool, list[list[str]]]]], returns=None,
              episode_wall: float = 2.0, hyperparameters: dict | None = None) -> None:
    model = tmp_path / "toy.uml"
    model.write_text("<uml/>")
    constraints = tmp_path / "toy.ocl"
    constraints.write_text("-- toy\n")
    config = {"agent": agent, "seed": 5, "episodes": len(episodes), "phase": phase, "model": str(model),
              "constraints": str(constraints), "faults": ["GPS_GLITCH"], "vehicle": "embedded", "window": 3.0,
              "sample_period": 0.5, "max_episode_steps": 60,
              "hyperparameters": {"gamma": 0.999} if hyperparameters is None else hyperparameters,
              "model_info": MODEL_INFO}
    with RunWriter(run_dir, config) as w:
        for e, steps in enumerate(episodes):
            ret = 0.0
            unique: set[str] = set()
            path = ["Idle"]
            for k, (event, state, next_state, correct, samples) in enumerate(steps):
                failed = tuple(sorted({c for s in samples for c in s}))
                reward = 1.0 + len(failed) if correct else -1.0
                ret += reward
                unique.update(failed)
                if correct:
                    path.append(next_state)
                w.write_step(StepRecord(e, k, state, EVENTS.index(event), event, correct, next_state, reward,
                                        failed, (), "DONE" if correct else "incorrect", 3.0 * (k + 1), 0.5))
                if correct:
                    w.write_samples(e, k, next_state, [{"UAV.altitude": 12.5 + j, "UAV.thrust": 0.5}
                                                      for j in range(len(samples))],
                                    [_Evaluation(tuple(s)) for s in samples])
            w.write_episode(EpisodeRecord(e, ret if returns is None else returns[e], len(steps), "truncated",
                                          tuple(path), tuple(sorted(unique)), episode_wall, 1000 + e))


ARM = ("arm", "Idle", "Armed", True, [[], []])


def experiment(tmp_path: Path, exp: Path | None = None, train_returns=((1, 2, 3, 4), (0, 1, 0, 1))) -> Path:
    """The toy experiment in ``exp`` (default ``tmp_path/runs/toy``); the training returns are
    ``train_returns`` (AITester's, Random's), four episodes each."""
    exp = exp or tmp_path / "runs" / "toy"
    write_run(exp / "aitester-eval", tmp_path, "eval", "dqn_lstm", [
        [ARM, ("takeoff", "Armed", "Takeoff", True, [["C1"], ["C1", "C3"]]),
         ("hold", "Takeoff", "Hover", True, [["C2"]])],
        [ARM, ("takeoff", "Armed", "Takeoff", True, [["C1"]]),
         ("hold", "Takeoff", "Hover", True, [["C2", "C3"], ["C2"]]), ("hold", "Hover", "Hover", True, [["C2"]])],
        [ARM, ("land", "Armed", "Armed", False, []), ("takeoff", "Armed", "Takeoff", True, [[]]),
         ("hold", "Takeoff", "Hover", True, [[]]), ("land", "Hover", "Landed", True, [["C3"]])],
    ])
    write_run(exp / "random-eval", tmp_path, "random", "random", [
        [ARM, ("takeoff", "Armed", "Takeoff", True, [[]])],
        [ARM, ("takeoff", "Armed", "Takeoff", True, [["C1"]])],
        [ARM, ("takeoff", "Armed", "Takeoff", True, [["C1"], ["C1"]])],
    ])
    write_run(exp / "aitester-train", tmp_path, "train", "dqn_lstm", [[ARM]] * 4, returns=train_returns[0])
    write_run(exp / "random-train", tmp_path, "random", "random", [[ARM]] * 4, returns=train_returns[1])
    (exp / "experiment.json").write_text(json.dumps({"name": "toy", "seed": 5}))
    return exp


def section(text: str, heading: str) -> str:
    start = text.index(heading)
    end = text.find("\n## ", start + 1)
    return text[start:end if end != -1 else None]
