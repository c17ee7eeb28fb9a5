"""The DQN+LSTM agent's share of a training step, alone, in CPU time: what ``aitester train`` asks of the agent per
step (``predict`` for the epsilon-greedy action, ``observe``: store the transition and take the gradient step) and
per episode (``end_episode``, then ``checkpoints/resume.zip`` and every 10th episode a named checkpoint, as
:func:`aitester.train.save_checkpoints` writes them), on a seeded stream of observations of the deep benchmark's
shapes (36 observation values, 23 events, 60 steps an episode) with the paper's hyperparameters (Table 3). No
vehicle and no gateway: the agent's cost does not depend on the values it reads, only on the shapes.

    nice -n 15 .venv/bin/python bench/agent_step.py [--episodes 8] [--against OLD/aitester/src] [--rounds 3]

Measured with ``time.process_time`` of a process of its own per measurement (load-independent, unlike wall time;
one torch thread, as ``aitester train`` sets). ``--against DIR`` also measures the agent of another checkout
(``DIR`` = its ``aitester/src``, e.g. ``git archive <commit> aitester/src | tar -x -C /tmp/old``), old and new
alternately, ``--rounds`` times each, and prints both medians side by side, the ratio new/old and
``same_weights=`` (the policy network after the run bit for bit equal: the same learning). The last line is
``ms_per_step=<n>``, this checkout's median CPU milliseconds per step.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OBS_DIM, N_ACTIONS, EPISODE_STEPS = 36, 23, 60
EPISODE = 100
"""Episodes before the measured ones (epsilon 0.37 with the paper's decay of 100): greedy steps run the acting
forward pass, exploring ones do not, and both kinds occur."""


def measure(episodes: int, seed: int) -> dict:
    """One run of the agent alone in this process: CPU seconds of acting, learning and episode ends, and a
    digest of the policy network's weights after it."""
    import gymnasium as gym
    import numpy as np
    import torch

    from aitester.agents.dqn_lstm import DQNLSTMAgent
    from aitester.train import save_checkpoints, seed_everything

    seed_everything(seed)
    agent = DQNLSTMAgent(gym.spaces.Box(0.0, 1.0, (OBS_DIM,), np.float32), gym.spaces.Discrete(N_ACTIONS),
                         seed=seed)
    stream = np.random.default_rng(seed)
    observations = stream.random((episodes, EPISODE_STEPS + 1, OBS_DIM), dtype=np.float32)
    rewards = stream.choice(np.array([-1.0, 1.0, 5.0], np.float32), size=(episodes, EPISODE_STEPS))
    spent = {"act": 0.0, "learn": 0.0, "episode_end": 0.0}
    clock = time.process_time
    with tempfile.TemporaryDirectory() as folder:
        for e in range(episodes):
            episode = EPISODE + e
            agent.episode = episode
            state = None
            for t in range(EPISODE_STEPS):
                t0 = clock()
                action, state = agent.predict(observations[e, t], state, t == 0)
                t1 = clock()
                agent.observe(state, action, float(rewards[e, t]), observations[e, t + 1],
                              False, t == EPISODE_STEPS - 1, {})
                t2 = clock()
                spent["act"] += t1 - t0
                spent["learn"] += t2 - t1
            t0 = clock()
            agent.end_episode(episode)
            save_checkpoints(agent, Path(folder), e + 1, every=10)
            spent["episode_end"] += clock() - t0
    weights = b"".join(v.numpy().tobytes() for v in agent.policy.state_dict().values())
    return {"steps": episodes * EPISODE_STEPS, **spent, "threads": torch.get_num_threads(),
            "weights": hashlib.sha256(weights).hexdigest()[:16]}


def measure_in_process(src: Path, episodes: int, seed: int) -> dict:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, __file__, "--child", "--episodes", str(episodes), "--seed", str(seed)],
                         env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def ms_per_step(result: dict) -> float:
    return 1e3 * (result["act"] + result["learn"] + result["episode_end"]) / result["steps"]


def summary(name: str, results: list[dict]) -> str:
    def median_ms(part: str) -> float:
        return statistics.median(1e3 * r[part] / r["steps"] for r in results)
    return (f"{name}: {statistics.median(map(ms_per_step, results)):.3f} ms CPU per step (act "
            f"{median_ms('act'):.3f}, learn {median_ms('learn'):.3f}, episode end {median_ms('episode_end'):.3f}), "
            f"torch threads {results[0]['threads']}, weights {results[0]['weights']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--against", type=Path, help="another checkout's aitester/src to measure alternately")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(measure(args.episodes, args.seed)))
        return
    here = REPO / "aitester" / "src"
    new, old = [], []
    for r in range(args.rounds):
        order = [(new, here), (old, args.against)] if r % 2 == 0 else [(old, args.against), (new, here)]
        for results, src in order:
            if src is not None:
                results.append(measure_in_process(src, args.episodes, args.seed))
    print(f"{args.episodes} episodes of {EPISODE_STEPS} steps, {args.rounds} rounds, load average "
          f"{os.getloadavg()[0]:.1f}")
    print(summary("this checkout", new))
    if old:
        print(summary(f"against {args.against}", old))
        ratio = statistics.median(map(ms_per_step, new)) / statistics.median(map(ms_per_step, old))
        print(f"ratio_new_over_old={ratio:.3f} same_weights={new[0]['weights'] == old[0]['weights']}")
    print(f"ms_per_step={statistics.median(map(ms_per_step, new)):.3f}")


if __name__ == "__main__":
    main()
