"""The DQN+LSTM agent's learning rule on small MDPs whose Q-values are known in closed form.

Each MDP is flown through the agent's own interface (``predict`` builds the observation sequence, ``observe``
stores the transition and takes a gradient step, ``end_episode`` updates the target network); actions are
chosen uniformly at random so that every Q-value is learnt (DQN learns off-policy). The fixed points differ
between the correct rule and each way it is commonly broken: bootstrapping through a termination, a discount of
0, a target network that is never refreshed, a next sequence stored as the current one, or an observation
sequence that forgets the episode's history.
"""

from __future__ import annotations

from typing import Callable

import gymnasium as gym
import numpy as np
import pytest
import torch

from aitester.agents.dqn_lstm import DQNLSTMAgent

GAMMA = 0.9
LEARNING = {"batch_size": 32, "learning_starts": 32, "buffer_size": 256, "learning_rate": 0.01, "gamma": GAMMA,
            "target_update": 1, "sequence_length": 2}
"""Small and fast: a high learning rate and a target refreshed every episode, so that the few-step episodes
below converge within seconds; gamma 0.9 keeps 1/(1 - gamma) = 10 far from every correct value."""
TOLERANCE = 0.1

Step = Callable[[int, list[np.ndarray], int], tuple[np.ndarray, float, bool]]
"""(step index, observations so far in the episode, action) -> (next observation, reward, terminated)."""


def one_hot(i: int, n: int) -> np.ndarray:
    v = np.zeros(n, np.float32)
    v[i] = 1.0
    return v


def make_agent(obs_dim: int, n_actions: int, **hyperparameters) -> DQNLSTMAgent:
    torch.set_num_threads(1)
    return DQNLSTMAgent(gym.spaces.Box(0.0, 1.0, (obs_dim,), np.float32), gym.spaces.Discrete(n_actions),
                        seed=0, hyperparameters={**LEARNING, **hyperparameters})


def fly(agent: DQNLSTMAgent, episodes: int, start: Callable[[np.random.Generator], np.ndarray], step: Step,
        *, truncate_after: int | None = None) -> None:
    """Fly ``episodes`` episodes of an MDP with uniformly random actions, the agent learning from each step."""
    rng = np.random.default_rng(1)
    for _ in range(episodes):
        obs = start(rng)
        history, state = [obs], None
        for t in range(100):
            _, state = agent.predict(obs, state, t == 0, deterministic=True)
            action = int(rng.integers(agent.n_actions))
            obs, reward, terminated = step(t, history, action)
            truncated = truncate_after is not None and t + 1 >= truncate_after
            agent.observe(state, action, reward, obs, terminated, truncated, {})
            history.append(obs)
            if terminated or truncated:
                break
        agent.end_episode(agent.episode)


def q_of(agent: DQNLSTMAgent, *observations: np.ndarray) -> np.ndarray:
    """Q-values after the agent has seen ``observations`` from the start of an episode."""
    state = None
    for i, obs in enumerate(observations):
        _, state = agent.predict(obs, state, i == 0, deterministic=True)
    return agent.q_values(state)


# One state A; action 0 pays 1, action 1 pays 0, and both end the episode where it began (the observation after
# the termination is A again). Q(A) = (1, 0); bootstrapping through the termination would instead give
# Q(A, a) = r_a + gamma * max Q(A): (10, 9). The same step merely truncated does bootstrap: (10, 9).
A = one_hot(0, 2)


def pay_and_stop(t, history, action):
    return A, 1.0 if action == 0 else 0.0, True


def pay_and_go_on(t, history, action):
    return A, 1.0 if action == 0 else 0.0, False


def test_a_termination_stops_the_bootstrap():
    agent = make_agent(2, 2)
    fly(agent, 200, lambda rng: A, pay_and_stop)
    np.testing.assert_allclose(q_of(agent, A), [1.0, 0.0], atol=TOLERANCE)


def test_a_truncation_bootstraps_from_the_last_observation():
    agent = make_agent(2, 2)
    fly(agent, 250, lambda rng: A, pay_and_go_on, truncate_after=4)
    expected = 1 / (1 - GAMMA)
    np.testing.assert_allclose(q_of(agent, A), [expected, expected - 1], rtol=0.1)


# A chain A -> B -> end: from A every action leads to B and pays 0; in B action 0 pays 1, action 1 pays 0, and the
# episode terminates. Q(B) = (1, 0) and Q(A, .) = gamma * max Q(B) = 0.9: the reward reaches A only through the
# discount, through the target network's value of B (refreshed every episode), and through the next sequence.
B = one_hot(1, 2)


def chain(t, history, action):
    if t == 0:
        return B, 0.0, False
    return B, 1.0 if action == 0 else 0.0, True


def test_a_delayed_reward_is_discounted_by_gamma_into_earlier_states():
    agent = make_agent(2, 2)
    fly(agent, 250, lambda rng: A, chain)
    np.testing.assert_allclose(q_of(agent, A, B), [1.0, 0.0], atol=TOLERANCE)
    np.testing.assert_allclose(q_of(agent, A), [GAMMA, GAMMA], atol=TOLERANCE)


# A memory task: the first observation is a cue X or Y, the second the same neutral N for both. In N, the action
# that matches the cue (0 for X, 1 for Y) pays 1 and the other 0, and the episode ends. Only the observation
# sequence tells the two N steps apart: Q(X, N) = (1, 0), Q(Y, N) = (0, 1), and Q at either cue = gamma.
X, Y, N = one_hot(0, 3), one_hot(1, 3), one_hot(2, 3)


def cue_then_choose(t, history, action):
    if t == 0:
        return N, 0.0, False
    cue = 0 if history[0][0] == 1.0 else 1
    return N, 1.0 if action == cue else 0.0, True


def test_the_lstm_remembers_a_cue_from_earlier_in_the_episode():
    agent = make_agent(3, 2)
    fly(agent, 600, lambda rng: X if rng.random() < 0.5 else Y, cue_then_choose)
    np.testing.assert_allclose(q_of(agent, X, N), [1.0, 0.0], atol=TOLERANCE)
    np.testing.assert_allclose(q_of(agent, Y, N), [0.0, 1.0], atol=TOLERANCE)
    np.testing.assert_allclose(q_of(agent, X), [GAMMA, GAMMA], atol=TOLERANCE)
    np.testing.assert_allclose(q_of(agent, Y), [GAMMA, GAMMA], atol=TOLERANCE)


@pytest.mark.parametrize("period", [1, 3, 10])
def test_the_target_network_is_the_policy_of_the_last_update_every_period_episodes(period):
    agent = make_agent(2, 2, target_update=period, learning_starts=8, batch_size=8)
    snapshot = {k: v.clone() for k, v in agent.policy.state_dict().items()}
    for episode in range(2 * period + 1):
        fly(agent, 1, lambda rng: A, chain)
        assert agent.episode == episode + 1
        policy, target = agent.policy.state_dict(), agent.target.state_dict()
        if agent.episode % period == 0:
            snapshot = {k: v.clone() for k, v in policy.items()}
        for name, value in target.items():
            torch.testing.assert_close(value, snapshot[name], rtol=0, atol=0,
                                       msg=lambda m: f"after episode {agent.episode}, {name}: {m}")
        # the policy learns every step once the memory holds a batch, so it has moved away from a stale target
        if episode >= 4 and agent.episode % period:
            assert any(not torch.equal(policy[k], target[k]) for k in policy), f"after episode {agent.episode}"
