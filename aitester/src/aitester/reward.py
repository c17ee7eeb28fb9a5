"""What a step pays: the paper's Eq. 1, or the guided reward that pays for finding new things.

``paper`` (Eq. 1, the published method): ``1 + m`` for a correct event, ``m`` the distinct constraints that failed
in its window, ``-1`` for an incorrect one. Every correct event pays, so arming and disarming on the ground for a
whole episode is a safe +60, and a violation repeated at every step pays as much as a new one.

``novelty`` (the guided reward), the sum of three terms:

- **novelty**: each (state, constraint) pair the window violates pays ``1 / sqrt(1 + n)``, ``n`` the earlier
  episodes of the run that violated that pair (1 the first time in the run, then 0.71, 0.58, ...: the count-based
  bonus of Bellemare et al. 2016 and Strehl & Littman 2008); a pair already violated in this episode pays 0.
- **shaping** from the margins (docs/INTERFACES.md "Margins"), potential-based (Ng, Harada & Russell 1999):
  ``F = gamma * Phi(s') - Phi(s)``, which leaves the optimal policy unchanged. ``Phi(s')`` is
  ``max(0, 1 - m / margin_scale)`` maximised over the constraints whose (state, constraint) pair is not yet
  covered (violated in an earlier episode of the run or earlier in this one), ``m`` each one's margin in the last
  sample of the window: 1 on the boundary of an uncovered constraint, falling linearly to 0 at ``margin_scale``
  (a fraction of the key's constrained range; the margins are normalised per key) and beyond. ``Phi`` is 0 at the
  start of an episode and in a final (terminated) state, so an episode's discounted shaping telescopes to
  ``gamma^T Phi(s_T) - Phi(s_0)``: bounded, whatever the episode's length. The covered set grows only within an
  episode from the episode's own history (the earlier episodes' part is fixed while it runs), so ``Phi`` is a
  function of the history the agent's state is made of.
- ``-1`` for an incorrect event, as in Eq. 1.

A correct event that neither violates nor nears anything earns nothing, so the ground arm/disarm loop pays 0.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections import Counter
from dataclasses import dataclass
from typing import ClassVar, Iterable, Mapping, Sequence

__all__ = ["REWARDS", "DEFAULT_REWARD", "NoveltyReward", "PaperReward", "Reward", "StepTerms", "make_reward"]

INCORRECT_EVENT = -1.0
"""What an event without a transition from the current state pays, in both rewards (Eq. 1)."""


@dataclass(frozen=True)
class StepTerms:
    """The parts of one step's reward (``info["reward_terms"]``); ``total`` is the reward."""

    base: float
    novelty: float = 0.0
    shaping: float = 0.0

    @property
    def total(self) -> float:
        return self.base + self.novelty + self.shaping


class Reward(ABC):
    """The reward of a run: told of every episode start and every step by the environment."""

    name: ClassVar[str]

    def reset(self) -> None:
        """A new episode starts."""

    @abstractmethod
    def step(self, *, correct: bool, next_state: str, failed: Sequence[str],
             margins: Mapping[str, float | None], terminated: bool) -> StepTerms:
        """The reward of one step: ``failed`` the constraints violated in the window (evaluated in
        ``next_state``), ``margins`` those of the window's last sample (empty for an incorrect event)."""

    def describe(self) -> dict:
        """The settings ``run.json`` records."""
        return {"name": self.name}

    def restore(self, episodes: Iterable[Iterable[tuple[str, str]]]) -> None:
        """Continue a run: the (state, constraint) pairs each of its completed episodes violated."""


class PaperReward(Reward):
    """Eq. 1 of the paper."""

    name = "paper"

    def step(self, *, correct, next_state, failed, margins, terminated) -> StepTerms:
        return StepTerms(1.0 + len(set(failed)) if correct else INCORRECT_EVENT)


class NoveltyReward(Reward):
    """The guided reward (module docstring).

    :param gamma: the discount of the shaping term: the agent's (DQN+LSTM: ``DQNArgs.gamma``).
    :param margin_scale: the margin at which the potential reaches 0.
    """

    name = "novelty"

    def __init__(self, gamma: float, margin_scale: float = 0.2):
        if not 0.0 < gamma <= 1.0 or not margin_scale > 0.0:
            raise ValueError(f"need 0 < gamma <= 1 and margin_scale > 0, got gamma={gamma}, "
                             f"margin_scale={margin_scale}")
        self.gamma = float(gamma)
        self.margin_scale = float(margin_scale)
        self.episodes_violating: Counter[tuple[str, str]] = Counter()
        """(state, constraint) -> completed episodes of the run that violated it."""
        self.episode_pairs: set[tuple[str, str]] = set()
        self.potential = 0.0
        """Phi of the current state."""

    def describe(self) -> dict:
        return {"name": self.name, "gamma": self.gamma, "margin_scale": self.margin_scale}

    def reset(self) -> None:
        self.episodes_violating.update(self.episode_pairs)
        self.episode_pairs = set()
        self.potential = 0.0

    def restore(self, episodes: Iterable[Iterable[tuple[str, str]]]) -> None:
        self.episodes_violating = Counter(pair for pairs in episodes for pair in set(pairs))
        self.episode_pairs = set()
        self.potential = 0.0

    def covered(self, pair: tuple[str, str]) -> bool:
        return pair in self.episode_pairs or self.episodes_violating[pair] > 0

    def step(self, *, correct, next_state, failed, margins, terminated) -> StepTerms:
        if not correct:
            return self._shaped(INCORRECT_EVENT, 0.0, self.potential)  # the state is unchanged
        novelty = 0.0
        for constraint in sorted(set(failed)):
            pair = (next_state, constraint)
            if pair not in self.episode_pairs:
                novelty += 1.0 / math.sqrt(1.0 + self.episodes_violating[pair])
                self.episode_pairs.add(pair)
        potential = 0.0 if terminated else self.state_potential(next_state, margins)
        return self._shaped(0.0, novelty, potential)

    def state_potential(self, state: str, margins: Mapping[str, float | None]) -> float:
        """Phi: how near the sample is to the boundary of a constraint not yet covered in ``state``."""
        nearest = 0.0
        for constraint, margin in margins.items():
            if margin is None or self.covered((state, constraint)):
                continue
            nearest = max(nearest, 1.0 - max(margin, 0.0) / self.margin_scale)
        return nearest

    def _shaped(self, base: float, novelty: float, potential: float) -> StepTerms:
        shaping = self.gamma * potential - self.potential
        self.potential = potential
        return StepTerms(base, novelty, shaping)


REWARDS = ("paper", "novelty")
DEFAULT_REWARD = "novelty"
"""The guided reward: on the deep fault benchmark it found more distinct violations than Eq. 1 in 10 of 10 seeds
(docs/results/deep-benchmark/). ``paper`` keeps Eq. 1 exactly (aitester/README.md, "Rewards"); a run recorded
before ``reward`` was recorded paid Eq. 1."""


def make_reward(name: str, *, gamma: float) -> Reward:
    """The reward called ``name`` (one of :data:`REWARDS`); ``gamma`` is the agent's discount."""
    if name == "paper":
        return PaperReward()
    if name == "novelty":
        return NoveltyReward(gamma)
    raise ValueError(f"unknown reward {name!r}; known: {', '.join(REWARDS)}")
