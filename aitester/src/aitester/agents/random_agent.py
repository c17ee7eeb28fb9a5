"""Random: the paper's baseline, every event drawn uniformly from the whole action space (correct or not), and
masked Random, drawn uniformly from the events correct in the current state."""

from __future__ import annotations

from typing import Any

import numpy as np

from aitester.agents import register_agent
from aitester.agents.base import Agent


@register_agent
class RandomAgent(Agent):
    """Uniform over all actions, as the paper's Random baseline (section "Experiments Execution"): it knows
    nothing of the state machine, so it picks incorrect events as often as the machine makes them."""

    name = "random"
    learns = False

    def __init__(self, observation_space, action_space, *, seed: int, hyperparameters: dict | None = None):
        super().__init__(observation_space, action_space, seed=seed, hyperparameters=hyperparameters)
        if hyperparameters:
            raise ValueError(f"the random agent takes no hyperparameters, got {sorted(hyperparameters)}")
        self._rng = np.random.default_rng([seed, 0])

    def predict(self, observation, state: Any = None, episode_start=None, deterministic: bool = False):
        if episode_start:
            # One stream per (seed, episode): a resumed run draws what the uninterrupted one would have.
            self._rng = np.random.default_rng([self.seed, self.episode])
        return int(self._rng.integers(self.action_space.n)), None


@register_agent
class MaskedRandomAgent(RandomAgent):
    """Uniform over the events correct in the current state: Random that knows the state machine, as the
    learning agents can learn it (a baseline a reviewer asks for beside the paper's)."""

    name = "masked-random"
    uses_action_mask = True

    def predict(self, observation, state: Any = None, episode_start=None, deterministic: bool = False,
                action_mask: np.ndarray | None = None):
        if action_mask is None:
            raise ValueError("the masked-random agent needs the action mask of the current state")
        if episode_start:
            self._rng = np.random.default_rng([self.seed, self.episode])
        return int(self._rng.choice(np.flatnonzero(action_mask))), None
