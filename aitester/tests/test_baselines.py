"""The baselines of issue 9: masked Random and the margin-guided falsifier ((1+1) EA over event sequences)."""

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
import pytest

from aitester.agents import agent_class, make_agent
from aitester.config import RunConfig
from aitester.evaluate import evaluate
from aitester.results import read_run
from aitester.train import train
from aitester_fakes import make_toy_env


@dataclass(frozen=True)
class Verdict:
    failed: tuple = ()
    undefined: tuple = ()
    margins: dict = field(default_factory=dict)


class WalkEnv:
    """An analytic margin landscape: a walk on the integers from 0, ten steps of +1, -1 or 0 (event 3 is never
    correct). C1's margin is ``|x - 7| / 10 + 0.05`` (never violated: the best reachable is 0.05, at x = 7);
    C2 is violated below x = -3 (margin ``(x + 3) / 10``)."""

    action_space = gym.spaces.Discrete(4)
    observation_space = gym.spaces.Box(0, 1, (1,))
    mask = np.array([1, 1, 1, 0], np.int8)

    def reset(self):
        self.x, self.t = 0, 0
        return np.zeros(1, np.float32), {"action_mask": self.mask}

    def step(self, action):
        assert self.mask[action], "the falsifier picks correct events only"
        self.x += {0: 1, 1: -1, 2: 0}[action]
        self.t += 1
        c2 = (self.x + 3) / 10
        failed = ("C2",) if c2 < 0 else ()
        info = {"correct": True, "next_state": "Walk", "failed": failed, "action_mask": self.mask,
                "results": [Verdict(failed, (), {"C1": abs(self.x - 7) / 10 + 0.05, "C2": c2})]}
        return np.zeros(1, np.float32), 0.0, False, self.t >= 10, info


def _fly(agent, env, episode, deterministic=False):
    obs, info = env.reset()
    state, start, done = None, True, False
    while not done:
        action, state = agent.act(obs, state, start, deterministic=deterministic, action_mask=info["action_mask"])
        obs, reward, terminated, truncated, info = env.step(action)
        if not deterministic:
            agent.observe(state, action, reward, obs, terminated, truncated, info)
        start, done = False, terminated or truncated
    return agent.end_episode(episode) if not deterministic else env.x


def test_the_falsifier_improves_its_best_margin_to_the_optimum_of_an_analytic_landscape():
    agent = make_agent("falsifier", WalkEnv.observation_space, WalkEnv.action_space, seed=4,
                       hyperparameters={"sequence_length": 10})
    env = WalkEnv()
    scalars = [_fly(agent, env, e) for e in range(200)]
    best = [s["charts/best_margin"] for s in scalars]
    covered = [s["charts/covered_pairs"] for s in scalars]
    # While the archive stays the same, the (1+1) EA never loses its best; covering a pair moves it on.
    assert all(b <= a for a, b, ca, cb in zip(best, best[1:], covered, covered[1:]) if ca == cb)
    assert best[covered.index(1.0) - 1] < best[0]
    # C2 (x < -3) is the nearer boundary at first; once violated it is covered and C1 remains, whose optimum
    # 0.05 (x = 7 in ten steps) the search reaches; the best sequence flown again ends there.
    assert ("Walk", "C2") in agent.covered
    assert best[-1] == pytest.approx(0.05)
    assert _fly(agent, env, 200, deterministic=True) == 7


def test_the_falsifier_search_state_round_trips(tmp_path):
    agent = make_agent("falsifier", WalkEnv.observation_space, WalkEnv.action_space, seed=1)
    env = WalkEnv()
    for e in range(5):
        _fly(agent, env, e)
    loaded = agent_class("falsifier").load(agent.save(tmp_path / "model.zip"), env=env)
    assert (loaded.best, loaded.best_minima, loaded.covered, loaded.candidate, loaded.episode) == \
        (agent.best, agent.best_minima, agent.covered, agent.candidate, agent.episode)
    assert _fly(loaded, WalkEnv(), 5) == _fly(agent, WalkEnv(), 5)
    assert loaded.candidate == agent.candidate, "the search goes on as if never stopped"


def test_masked_random_picks_only_correct_events_uniformly():
    agent = make_agent("masked-random", WalkEnv.observation_space, WalkEnv.action_space, seed=2)
    mask = np.array([1, 0, 1, 1], np.int8)
    counts = np.bincount([agent.act(None, None, False, deterministic=False, action_mask=mask)[0]
                          for _ in range(3000)], minlength=4)
    assert counts[1] == 0 and all(abs(c / 3000 - 1 / 3) < 0.03 for c in counts[[0, 2, 3]])


def test_masked_random_and_the_falsifier_fly_only_correct_events_in_the_loop(tmp_path):
    for name in ("masked-random", "falsifier"):
        run = read_run(train(RunConfig(run_dir=tmp_path / name, agent=name, episodes=3, seed=1,
                                       max_episode_steps=12, progress=False, tensorboard=False),
                             env=make_toy_env(max_episode_steps=12)))
        assert run.config["agent"] == name and len(run.episodes) == 3
        assert all(s.correct for s in run.steps)
    evaluation = evaluate(RunConfig(run_dir=tmp_path / "eval", phase="eval", episodes=1, seed=1,
                                    max_episode_steps=12, progress=False, tensorboard=False,
                                    load=tmp_path / "falsifier" / "model.zip", eval_policy="greedy"),
                          env=make_toy_env(max_episode_steps=12))
    flown = read_run(evaluation)
    assert flown.config["agent"] == "falsifier" and all(s.correct for s in flown.steps)
