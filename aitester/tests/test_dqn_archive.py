"""The DQN+LSTM agent without a training run: the Q-values it gives an observation, and its files. The model
archive (``save``/``load``) holds the policy, the episode count, the spaces and the hyperparameters, and loading
refuses an archive that does not fit; a training checkpoint refuses a run whose spaces or hyperparameters differ,
and a replay memory of another shape."""

from __future__ import annotations

import json
import zipfile

import gymnasium as gym
import numpy as np
import pytest
import torch

from aitester.agents.dqn_lstm import DQNLSTMAgent, ReplayMemory

SMALL = {"batch_size": 4, "learning_starts": 4, "buffer_size": 16, "sequence_length": 2, "target_update": 2}
OBSERVATION = gym.spaces.Box(0.0, 1.0, (3,), np.float32)
ACTIONS = gym.spaces.Discrete(2)


def trained(steps: int = 9, **hyperparameters) -> DQNLSTMAgent:
    """An agent that has taken ``steps`` steps of one-step episodes, learning from the fifth on."""
    torch.set_num_threads(1)
    agent = DQNLSTMAgent(OBSERVATION, ACTIONS, seed=2, hyperparameters={**SMALL, **hyperparameters})
    rng = np.random.default_rng(0)
    for _ in range(steps):
        obs = rng.random(3, dtype=np.float32)
        action, state = agent.predict(obs, None, True)
        agent.observe(state, action, float(action), rng.random(3, dtype=np.float32), True, False, {})
        agent.end_episode(agent.episode)
    return agent


class Env:
    """What ``load`` compares an archive with: an environment's spaces."""

    def __init__(self, observation_space=OBSERVATION, action_space=ACTIONS):
        self.observation_space, self.action_space = observation_space, action_space


def test_the_model_archive_gives_back_the_policy_its_counts_and_its_settings(tmp_path):
    saved = trained()
    path = saved.save(tmp_path / "run" / "models" / "model.zip")  # directories made as needed
    assert path == tmp_path / "run" / "models" / "model.zip"
    assert not (tmp_path / "run" / "models" / "model.zip.tmp").exists()
    with zipfile.ZipFile(path) as z:
        assert sorted(z.namelist()) == ["data.json", "policy.pth"]
        data = json.loads(z.read("data.json"))
    assert data["agent"] == "dqn-lstm" and data["seed"] == 2
    assert (data["episode"], data["global_step"]) == (9, 9)
    assert data["observation_space"] == {"shape": [3], "low": 0.0, "high": 1.0, "dtype": "float32"}
    assert data["action_space"] == {"n": 2}
    assert data["hyperparameters"] == saved.args.to_dict()
    assert set(data["versions"]) == {"aitester", "torch", "gymnasium", "numpy", "python", "format"}
    assert data["versions"]["torch"] == torch.__version__ and data["versions"]["format"] == "1"

    loaded = DQNLSTMAgent.load(path, Env())
    assert (loaded.episode, loaded.global_step, loaded.seed) == (9, 9, 2)
    assert loaded.args == saved.args and loaded.observation_space == OBSERVATION and loaded.n_actions == 2
    for name, weights in saved.policy.state_dict().items():
        assert torch.equal(loaded.policy.state_dict()[name], weights), name
        assert torch.equal(loaded.target.state_dict()[name], weights), f"target {name}"  # the target is the policy
    sequence = np.random.default_rng(5).random((2, 3), dtype=np.float32)
    np.testing.assert_array_equal(loaded.q_values(sequence), saved.q_values(sequence))
    assert DQNLSTMAgent.load(path).episode == 9  # without an environment to check against


def test_loading_refuses_an_archive_that_does_not_fit(tmp_path):
    path = trained().save(tmp_path / "model.zip")
    wider = gym.spaces.Box(0.0, 1.0, (4,), np.float32)
    with pytest.raises(ValueError, match=r"^Observation spaces do not match: Box\(0.0, 1.0, \(3,\), float32\) != "
                                         r"Box\(0.0, 1.0, \(4,\), float32\)$"):
        DQNLSTMAgent.load(path, Env(observation_space=wider))
    with pytest.raises(ValueError, match=r"^Action spaces do not match: Discrete\(2\) != Discrete\(3\)$"):
        DQNLSTMAgent.load(path, Env(action_space=gym.spaces.Discrete(3)))
    other = tmp_path / "other.zip"
    with zipfile.ZipFile(path) as z, zipfile.ZipFile(other, "w") as w:
        data = json.loads(z.read("data.json"))
        w.writestr("data.json", json.dumps({**data, "agent": "sb3-dqn"}))
        w.writestr("policy.pth", z.read("policy.pth"))
    with pytest.raises(ValueError, match=rf"^{other} holds a 'sb3-dqn' model, not 'dqn-lstm'$"):
        DQNLSTMAgent.load(other, Env())


def test_a_checkpoint_refuses_a_run_with_other_spaces_or_hyperparameters(tmp_path):
    path = trained().save_checkpoint(tmp_path / "run" / "checkpoints" / "checkpoint.zip")
    assert path == tmp_path / "run" / "checkpoints" / "checkpoint.zip"
    assert not (tmp_path / "run" / "checkpoints" / "checkpoint.zip.tmp").exists()
    with zipfile.ZipFile(path) as z:
        assert sorted(z.namelist()) == ["data.json", "optimizer.pth", "policy.pth", "replay.npz", "rng.pth",
                                        "target.pth"]
    wider = DQNLSTMAgent(gym.spaces.Box(0.0, 1.0, (4,), np.float32), ACTIONS, seed=2, hyperparameters=SMALL)
    with pytest.raises(ValueError, match=r"^Observation spaces do not match: Box\(0.0, 1.0, \(3,\), float32\) != "
                                         r"Box\(0.0, 1.0, \(4,\), float32\)$"):
        wider.load_checkpoint(path)
    slower = DQNLSTMAgent(OBSERVATION, ACTIONS, seed=2, hyperparameters={**SMALL, "learning_rate": 0.5})
    with pytest.raises(ValueError, match=r"^.*checkpoint.zip was trained with hyperparameters \{.*'learning_rate': "
                                         r"0.001.*\}, this run has \{.*'learning_rate': 0.5.*\}$"):
        slower.load_checkpoint(path)
    assert slower.episode == 0 and slower.memory.size == 0  # nothing of the refused checkpoint was taken


def test_a_replay_memory_of_another_shape_is_refused_by_name():
    memory = ReplayMemory(4, (2, 3))
    memory.add(np.ones((2, 3)), 1, 0.5, np.zeros((2, 3)), True)
    arrays = memory.state_dict()
    longer = ReplayMemory(4, (3, 3))
    with pytest.raises(ValueError, match=r"^replay memory sequences has shape \(4, 2, 3\), expected \(4, 3, 3\)$"):
        longer.load_state_dict(arrays)
    restored = ReplayMemory(4, (2, 3))
    restored.load_state_dict(arrays)
    assert (restored.position, restored.size) == (1, 1) and restored.actions[0] == 1 and restored.terminated[0] == 1
    arrays["actions"][0] = 0  # the memory holds copies, not the arrays it was given
    assert restored.actions[0] == 1


def test_action_values_are_the_q_values_of_the_sequence_predict_would_act_on():
    agent = trained()
    rng = np.random.default_rng(3)
    first, second = rng.random(3, dtype=np.float32), rng.random(3, dtype=np.float32)
    values, state = agent.action_values(first, None, True)
    np.testing.assert_array_equal(state, np.stack([first, first]))  # the first observation repeated
    np.testing.assert_array_equal(values, agent.q_values(state))
    values, state = agent.action_values(second, state, False)
    np.testing.assert_array_equal(state, np.stack([first, second]))
    action, predicted = agent.predict(second, agent.action_values(first, None, True)[1], False, deterministic=True)
    assert action == int(np.argmax(values))
    np.testing.assert_array_equal(predicted, state)
