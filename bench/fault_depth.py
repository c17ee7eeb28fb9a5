"""The chance per episode that the paper's Random agent finds each fault of shared-models/ArduCopter/faults.json:
a Monte Carlo run of Random episodes on the embedded simulator through the real model gateway, as ``aitester
train --agent random`` flies them (60 steps, 3 s windows, the default constraint files and deep-faults.ocl).

Two arms fly the same episodes (same run seed, so the same reset seeds and the same stream of Random's actions):
``--arm faults`` with the faults switched on (default: every deep fault, their constraints are distinct) and
``--arm fault-free`` with none. Each arm appends one JSON line per episode (episode number, outcome, the
constraints that failed in it) to its ``--out`` file and continues after the last episode already there, so a
run can be interrupted, resumed, and the two arms run side by side (one process each, on two cores).

``--report FAULTS_FILE FREE_FILE`` prints per fault the faults arm had on: the episodes both arms have flown, in how many of them the
fault was *found*, and the chance with its 95 % Wilson interval. A fault is found in an episode when one of the
constraints faults.json lists for it fails in the episode with the faults on and does not fail in the same
episode flown fault-free (so the fault, not the flight, broke it). The fault-free failure count of the listed
constraints is printed beside it. The last line is ``faults_found_per_episode=<mean over the faults>``.

    nice .venv/bin/python bench/fault_depth.py --arm faults --episodes 300 --out /tmp/deep-on.jsonl
    nice .venv/bin/python bench/fault_depth.py --arm fault-free --episodes 300 --out /tmp/deep-off.jsonl
    .venv/bin/python bench/fault_depth.py --report /tmp/deep-on.jsonl /tmp/deep-off.jsonl
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from aitester.agents.random_agent import RandomAgent
from aitester.config import SHARED_MODELS, episode_seed, gateway_constraints, system_files
from aitester.env import UASTestEnv
from aitester.gateway import ModelGateway
from uav_sim.vehicles.copter.faults import DEEP_FAULTS

DEEP_CONSTRAINTS = SHARED_MODELS / "ArduCopter" / "deep-faults.ocl"
TABLE = json.loads((SHARED_MODELS / "ArduCopter" / "faults.json").read_text())["faults"]


def flown(path: Path) -> dict[int, dict]:
    """The episodes already in an arm's file, by number."""
    if not path.exists():
        return {}
    return {r["episode"]: r for r in map(json.loads, path.read_text().splitlines()) if r}


def fly(args) -> int:
    faults = [f.name for f in DEEP_FAULTS] if args.faults is None else [f for f in args.faults.split(",") if f]
    faults = faults if args.arm == "faults" else []
    done = flown(args.out)
    model, constraints = system_files("ArduCopter")
    constraints = (*constraints, DEEP_CONSTRAINTS)
    with ModelGateway(model, gateway_constraints(constraints)) as gateway:
        env = UASTestEnv(model, constraints, gateway=gateway, seed=args.seed, faults=faults,
                         max_episode_steps=args.steps, instance=args.instance)
        agent = RandomAgent(env.observation_space, env.action_space, seed=args.seed)
        try:
            with args.out.open("a") as out:
                for episode in range(args.episodes):
                    if episode in done:
                        continue
                    agent.episode = episode
                    obs, info = env.reset(seed=episode_seed(args.seed, episode))
                    failed: set[str] = set()
                    start, finished, steps = True, False, 0
                    while not finished:
                        action, _ = agent.predict(obs, None, start)
                        obs, _, terminated, truncated, info = env.step(action)
                        failed.update(info["failed"])
                        start, finished, steps = False, terminated or truncated, steps + 1
                    record = {"episode": episode, "faults": faults, "outcome": info.get("episode_outcome"),
                              "steps": steps, "failed": sorted(failed)}
                    out.write(json.dumps(record) + "\n")
                    out.flush()
                    print(f"{args.arm} episode {episode}: {info.get('episode_outcome')}, "
                          f"{len(failed)} constraints failed", flush=True)
        finally:
            env.close()
    return 0


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return 0.0, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def report(on_path: Path, off_path: Path) -> int:
    on, off = flown(on_path), flown(off_path)
    both = sorted(set(on) & set(off))
    n = len(both)
    print(f"episodes flown by both arms: {n} ({on_path}, {off_path})")
    print(f"{'fault':24} {'found':>6} {'chance':>7} {'95% interval':>15} {'fault-free fails':>17}")
    chances = []
    switched = {f for e in both for f in on[e]["faults"]}
    for fault in (f.name for f in DEEP_FAULTS if f.name in switched):
        listed = set(TABLE[fault]["constraints"])
        found = sum(1 for e in both if (set(on[e]["failed"]) - set(off[e]["failed"])) & listed)
        free = sum(1 for e in both if set(off[e]["failed"]) & listed)
        lo, hi = wilson(found, n)
        chance = found / n if n else 0.0
        chances.append(chance)
        print(f"{fault:24} {found:6d} {chance:7.3f}   [{lo:.3f}, {hi:.3f}] {free:17d}")
    print(f"faults_found_per_episode={sum(chances) / max(len(chances), 1):.3f}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--arm", choices=("faults", "fault-free"))
    parser.add_argument("--faults", help="comma-separated fault names of the faults arm (default: every deep fault)")
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--steps", type=int, default=60, help="steps per episode (DESIGN.md: 60)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--instance", type=int, help="embedded-simulator instance (default: a free one)")
    parser.add_argument("--out", type=Path, help="the arm's JSON-lines file (appended, resumed)")
    parser.add_argument("--report", type=Path, nargs=2, metavar=("FAULTS_FILE", "FREE_FILE"))
    args = parser.parse_args(argv)
    if args.report:
        return report(*args.report)
    if not args.arm or not args.out:
        parser.error("give --arm and --out to fly, or --report FAULTS_FILE FREE_FILE")
    return fly(args)


if __name__ == "__main__":
    sys.exit(main())
