"""How evaluation picks actions from an agent that no longer learns.

On the deterministic embedded simulator a greedy policy is one path: a hundred evaluation episodes would fly it a
hundred times. So evaluation samples from the policy by default:

- ``epsilon`` (default): the agent's greedy action, replaced with probability ``epsilon`` (default 0.05, the
  evaluation epsilon of Mnih et al. 2015 and Stable-Baselines3's ``evaluate_policy`` convention of a small
  residual exploration) by an action drawn uniformly from all actions;
- ``softmax``: an action drawn with probability proportional to ``exp(Q(s, a) / temperature)`` over the agent's
  action values (agents that have them: DQN+LSTM);
- ``greedy``: the agent's deterministic action, as the paper evaluated.

The draws of episode ``i`` come from their own stream, seeded from (run seed, ``i``): the same seed flies the same
evaluation, another seed another one, and a resumed evaluation draws what the uninterrupted one would have.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from aitester.agents.base import Agent

EVAL_POLICIES = ("greedy", "epsilon", "softmax")


class EvaluationPolicy:
    """Picks an evaluation action from ``agent``.

    :param kind: one of :data:`EVAL_POLICIES`.
    :param seed: the evaluation run's seed.
    :param epsilon: the random-action chance of ``epsilon``.
    :param temperature: the temperature of ``softmax``.
    """

    def __init__(self, kind: str, *, seed: int, epsilon: float = 0.05, temperature: float = 1.0):
        if kind not in EVAL_POLICIES:
            raise ValueError(f"unknown evaluation policy {kind!r}; known: {', '.join(EVAL_POLICIES)}")
        if not 0.0 <= epsilon <= 1.0 or not temperature > 0.0:
            raise ValueError(f"need 0 <= epsilon <= 1 and temperature > 0, got {epsilon}, {temperature}")
        self.kind = kind
        self.seed = seed
        self.epsilon = epsilon
        self.temperature = temperature
        self._rng = np.random.default_rng([seed, 0])

    def start_episode(self, episode: int) -> None:
        self._rng = np.random.default_rng([self.seed, episode])

    def act(self, agent: Agent, observation: np.ndarray, state: Any, episode_start: bool,
            action_mask: np.ndarray) -> tuple[int, Any]:
        if self.kind == "softmax":
            values, state = agent.action_values(observation, state, episode_start)
            logits = (np.asarray(values, np.float64) - np.max(values)) / self.temperature
            p = np.exp(logits)
            return int(self._rng.choice(len(p), p=p / p.sum())), state
        action, state = agent.act(observation, state, episode_start, deterministic=True, action_mask=action_mask)
        if self.kind == "epsilon" and self._rng.random() < self.epsilon:
            action = int(self._rng.integers(agent.action_space.n))
        return action, state

    def describe(self) -> dict:
        return {"eval_policy": self.kind, "eval_epsilon": self.epsilon, "eval_temperature": self.temperature}
