"""The DQN+LSTM agent's bookkeeping of one step, exactly: what a transition stores in the replay memory (the
next sequence is the current one shifted by the next observation, never the current one or a history
forgotten), when gradient steps start and how often they follow, and what an episode's end reports."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from aitester.agents.dqn_lstm import DQNLSTMAgent, ReplayMemory

OBSERVATION = gym.spaces.Box(0.0, 1.0, (2,), np.float32)


def agent(**hyperparameters) -> DQNLSTMAgent:
    torch.set_num_threads(1)
    return DQNLSTMAgent(OBSERVATION, gym.spaces.Discrete(2), seed=1,
                        hyperparameters={"batch_size": 2, "buffer_size": 8, "sequence_length": 3, **hyperparameters})


def observation(i: int) -> np.ndarray:
    return np.array([i / 10, 1 - i / 10], np.float32)


def test_a_transition_stores_the_next_sequence_as_the_current_one_shifted_by_the_next_observation():
    a = agent(learning_starts=100)
    _, first = a.predict(observation(0), None, True)
    a.observe(first, 1, 0.5, observation(1), False, False, {})
    _, second = a.predict(observation(1), first, False)
    a.observe(second, 0, -1.0, observation(2), True, False, {})
    m = a.memory
    np.testing.assert_array_equal(m.sequences[0], np.stack([observation(0)] * 3))
    np.testing.assert_array_equal(m.next_sequences[0], np.stack([observation(0), observation(0), observation(1)]))
    np.testing.assert_array_equal(m.sequences[1], m.next_sequences[0])
    np.testing.assert_array_equal(m.next_sequences[1], np.stack([observation(0), observation(1), observation(2)]))
    assert m.actions[:2].tolist() == [1, 0] and m.rewards[:2].tolist() == [0.5, -1.0]
    assert m.terminated[:2].tolist() == [0.0, 1.0] and (m.position, m.size, a.global_step) == (2, 2, 2)


@pytest.mark.parametrize("learning_starts, first_step", [(3, 3), (1, 1), (0, 1)])
def test_gradient_steps_start_once_the_memory_holds_learning_starts_transitions(learning_starts, first_step):
    a = agent(learning_starts=learning_starts)
    state = None
    for step in range(1, 5):
        before = [p.clone() for p in a.policy.parameters()]
        _, state = a.predict(observation(step), state, step == 1)
        losses = a.observe(state, 0, 1.0, observation(step + 1), False, False, {})
        moved = any(not torch.equal(p, q) for p, q in zip(before, a.policy.parameters()))
        if step < first_step:
            assert losses == {} and not moved, f"step {step}"
        else:
            assert sorted(losses) == ["losses/q_values", "losses/td_loss"] and moved, f"step {step}"


def test_gradient_steps_follow_every_train_frequency_transitions():
    a = agent(learning_starts=1, train_frequency=3)
    state, trained = None, []
    for step in range(1, 8):
        _, state = a.predict(observation(step), state, step == 1)
        if a.observe(state, 0, 1.0, observation(step + 1), False, False, {}):
            trained.append(step)
    assert trained == [3, 6]


def test_an_episode_s_end_reports_the_exploration_rate_of_the_next():
    a = agent()
    assert a.end_episode(0) == {"charts/epsilon": a.args.epsilon(1)} and a.episode == 1


def test_a_memory_of_one_transition_samples_that_transition():
    memory = ReplayMemory(4, (1, 2))
    memory.add(np.ones((1, 2)), 1, 0.5, np.zeros((1, 2)), True)
    sequences, actions, rewards, next_sequences, terminated = memory.sample(np.random.default_rng(0), 3)
    assert actions.tolist() == [1, 1, 1] and rewards.tolist() == [0.5] * 3 and terminated.tolist() == [1.0] * 3
    assert sequences.shape == next_sequences.shape == (3, 1, 2)
