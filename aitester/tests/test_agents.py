"""The agents on the toy system under test: the paper's DQN+LSTM (schedule, saving, learning), Random, and the
Stable-Baselines3 adapters through the same training loop."""

import math
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from aitester.agents import agent_names, make_agent
from aitester.agents.dqn_lstm import DQNLSTMAgent, LSTMQNetwork
from aitester.config import DQNArgs, RunConfig
from aitester.evaluate import evaluate
from aitester.results import read_run
from aitester.train import MODEL_FILE, train
from aitester_fakes import make_toy_env

TESTS = Path(__file__).resolve().parent

FAST = {"batch_size": 32, "learning_starts": 32, "epsilon_decay": 15.0, "target_update": 5}


def toy_cfg(tmp_path, name, **kw):
    base = dict(run_dir=tmp_path / name, episodes=5, seed=3, max_episode_steps=20, tensorboard=False,
                progress=False)
    base.update(kw)
    return RunConfig(**base)


def test_registry_lists_the_builtin_agents():
    assert {"dqn-lstm", "random", "sb3-dqn", "sb3-qrdqn", "sb3-recurrentppo"} <= set(agent_names())
    with pytest.raises(ValueError, match="unknown agent 'nope'; registered: "):
        make_agent("nope", gym.spaces.Box(0, 1, (3,)), gym.spaces.Discrete(2), seed=0)


def test_paper_hyperparameters_and_epsilon_schedule():
    a = DQNArgs()
    assert (a.learning_rate, a.batch_size, a.buffer_size, a.target_update, a.gamma) == (0.001, 128, 1024, 10, 0.999)
    assert a.epsilon(0) == 1.0
    assert a.epsilon(100) == pytest.approx(0.01 + 0.99 * math.exp(-1))
    assert a.epsilon(1000) == pytest.approx(0.01, abs=1e-4)
    with pytest.raises(ValueError, match=r"unknown DQN hyperparameters \['lr'\]"):
        DQNArgs.from_dict({"lr": 1})


def test_q_network_is_three_lstm_layers_of_ten_with_one_output_per_action():
    net = LSTMQNetwork(obs_dim=24, n_actions=6)
    assert net.lstm.num_layers == 3 and net.lstm.hidden_size == 10
    assert net(torch.zeros(5, 4, 24)).shape == (5, 6)


def test_dqn_feeds_the_lstm_the_last_k_observations():
    env = make_toy_env()
    agent = DQNLSTMAgent(env.observation_space, env.action_space, seed=0, hyperparameters={"sequence_length": 3})
    o0, _ = env.reset(seed=1)
    _, seq = agent.predict(o0, None, True)
    assert seq.shape == (3, 24) and all((row == o0).all() for row in seq)
    o1, *_ = env.step(0)
    _, seq = agent.predict(o1, seq, False)
    np.testing.assert_array_equal(seq, np.stack([o0, o0, o1]))


def test_dqn_learns_the_toy_system_better_than_random(tmp_path):
    env = make_toy_env(max_episode_steps=20)  # learning and judged by Eq. 1's return
    dqn = train(toy_cfg(tmp_path, "dqn", episodes=120, hyperparameters=FAST, reward="paper"), env=env)
    evaluate(toy_cfg(tmp_path, "dqn-eval", episodes=10, phase="eval", load=dqn / MODEL_FILE, reward="paper"), env=env)
    evaluate(toy_cfg(tmp_path, "random-eval", episodes=10, phase="eval", agent="random", reward="paper"), env=env)
    dqn_return = np.mean([e.ret for e in read_run(tmp_path / "dqn-eval").episodes])
    random_return = np.mean([e.ret for e in read_run(tmp_path / "random-eval").episodes])
    assert dqn_return > random_return + 5, (dqn_return, random_return)


def test_save_load_gives_identical_actions_and_checks_spaces(tmp_path):
    env = make_toy_env(max_episode_steps=20)
    run = train(toy_cfg(tmp_path, "dqn", episodes=8, hyperparameters=FAST), env=env)
    with zipfile.ZipFile(run / MODEL_FILE) as z:
        assert {"data.json", "policy.pth"} <= set(z.namelist())
    loaded = DQNLSTMAgent.load(run / MODEL_FILE, env)
    again = DQNLSTMAgent.load(run / MODEL_FILE, env)
    for name, p in loaded.policy.state_dict().items():
        torch.testing.assert_close(p, again.policy.state_dict()[name])
    obs, _ = env.reset(seed=5)
    s1 = s2 = None
    for i in range(15):
        a1, s1 = loaded.predict(obs, s1, i == 0, deterministic=True)
        a2, s2 = again.predict(obs, s2, i == 0, deterministic=True)
        assert a1 == a2, f"step {i}"
        obs, _, te, tr, _ = env.step(a1)
        if te or tr:
            break
    other = make_toy_env(history=2)
    with pytest.raises(ValueError, match=r"Observation spaces do not match: Box\(0.0, 1.0, \(24,\), float32\) != "
                                         r"Box\(0.0, 1.0, \(48,\), float32\)"):
        DQNLSTMAgent.load(run / MODEL_FILE, other)


def test_checkpoint_restores_the_training_state_exactly(tmp_path):
    env = make_toy_env(max_episode_steps=20)
    run = train(toy_cfg(tmp_path, "dqn", episodes=10, checkpoint_every=5, hyperparameters=FAST), env=env)
    names = sorted(p.name for p in (run / "checkpoints").iterdir())
    assert names == ["aitester_10_episodes.zip", "aitester_5_episodes.zip", "resume.zip"]
    a = DQNLSTMAgent(env.observation_space, env.action_space, seed=3, hyperparameters=FAST)
    a.load_checkpoint(run / "checkpoints" / "aitester_10_episodes.zip")
    b = DQNLSTMAgent(env.observation_space, env.action_space, seed=99, hyperparameters=FAST)
    b.load_checkpoint(run / "checkpoints" / "resume.zip")
    assert a.episode == b.episode == 10 and a.memory.size == b.memory.size > 0
    np.testing.assert_array_equal(a.memory.sequences, b.memory.sequences)
    assert a.rng.random() == b.rng.random() and a.epsilon == b.epsilon
    assert a.optimizer.state_dict()["state"].keys() == b.optimizer.state_dict()["state"].keys()


def test_random_agent_is_uniform_over_all_actions():
    env = make_toy_env()
    agent = make_agent("random", env.observation_space, env.action_space, seed=0)
    counts = np.bincount([agent.predict(None)[0] for _ in range(6000)], minlength=6)
    assert counts.min() > 900 and counts.max() < 1100


@pytest.mark.parametrize("name, hyperparameters", [
    ("sb3-dqn", {"learning_starts": 50, "buffer_size": 1000}),
    ("sb3-qrdqn", {"learning_starts": 50, "buffer_size": 1000}),
    ("sb3-recurrentppo", {"n_steps": 64, "batch_size": 32}),
])
def test_sb3_agents_train_on_the_environment_unmodified(tmp_path, name, hyperparameters):
    env = make_toy_env(max_episode_steps=20)
    run = train(toy_cfg(tmp_path, name, agent=name, episodes=15, hyperparameters=hyperparameters), env=env)
    result = read_run(run)
    assert [e.episode for e in result.episodes] == list(range(15))
    assert sum(e.length for e in result.episodes) >= 15 and len(result.steps) == sum(e.length for e in result.episodes)
    assert (run / MODEL_FILE).exists()
    evaluate(toy_cfg(tmp_path, name + "-eval", agent=name, episodes=2, phase="eval", load=run / MODEL_FILE), env=env)
    assert len(read_run(tmp_path / (name + "-eval")).episodes) == 2


def test_the_readme_agent_example_trains_through_the_loop(tmp_path):
    readme = (TESTS.parent / "README.md").read_text()
    source = readme.split("# my_agents.py\n", 1)[1].split("```", 1)[0]
    namespace = {}
    exec(compile(source, "README.md:my_agents.py", "exec"), namespace)
    cls = namespace["BestPathAgent"]
    from aitester.agents import agent_class
    assert agent_class("best-path") is cls
    run = train(toy_cfg(tmp_path, "best", agent="best-path", episodes=12), env=make_toy_env(max_episode_steps=20))
    assert len(read_run(run).episodes) == 12
