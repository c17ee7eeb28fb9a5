"""Evaluation samples from the trained policy: a seed fixes the evaluation, another seed flies other paths."""

import numpy as np
import pytest

from aitester.agents import make_agent
from aitester.config import RunConfig
from aitester.evaluate import evaluate
from aitester.policy import EvaluationPolicy
from aitester.results import read_run
from aitester.train import train
from aitester_fakes import make_toy_env

FAST = {"batch_size": 32, "learning_starts": 32, "epsilon_decay": 2.0}


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    run = train(RunConfig(run_dir=tmp_path_factory.mktemp("train") / "run", episodes=4, seed=2,
                          max_episode_steps=20, progress=False, tensorboard=False, hyperparameters=FAST),
                env=make_toy_env(max_episode_steps=20))
    return run / "model.zip"


def _paths(model, tmp_path, name, seed, policy):
    cfg = RunConfig(run_dir=tmp_path / name, phase="eval", episodes=8, seed=seed, max_episode_steps=20,
                    progress=False, tensorboard=False, load=model, eval_policy=policy)
    run = read_run(evaluate(cfg, env=make_toy_env(max_episode_steps=20)))
    assert run.config["eval_policy"] == policy and run.config["eval_epsilon"] == 0.05
    return [[(s.state, s.action) for s in run.steps_of(e.episode)] for e in run.episodes]


@pytest.mark.parametrize("policy", ["epsilon", "softmax"])
def test_a_stochastic_evaluation_flies_other_paths_for_other_seeds_and_the_same_for_the_same_seed(
        model, tmp_path, policy):
    first = _paths(model, tmp_path, "a", 7, policy)
    assert _paths(model, tmp_path, "b", 7, policy) == first
    other = _paths(model, tmp_path, "c", 8, policy)
    assert other != first
    assert len({tuple(p) for p in first + other}) > 1


def test_greedy_evaluation_flies_the_agents_arg_max(model, tmp_path):
    paths = _paths(model, tmp_path, "greedy", 7, "greedy")
    assert len({tuple(a for _, a in p) for p in paths}) == 1  # the toy vehicle's noise moves no arg-max


def test_epsilon_replaces_the_greedy_action_at_its_rate():
    env = make_toy_env()
    try:
        agent = make_agent("dqn-lstm", env.observation_space, env.action_space, seed=0)
        obs, info = env.reset(seed=0)
        greedy, _ = agent.act(obs, None, True, deterministic=True, action_mask=info["action_mask"])
        policy = EvaluationPolicy("epsilon", seed=3, epsilon=0.3)
        policy.start_episode(0)
        actions = np.array([policy.act(agent, obs, None, True, info["action_mask"])[0] for _ in range(3000)])
        # A random action is the greedy one with chance 1/6: 0.3 * 5/6 = 0.25 of the actions differ.
        assert np.mean(actions != greedy) == pytest.approx(0.25, abs=0.03)
    finally:
        env.close()
