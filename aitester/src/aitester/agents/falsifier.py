"""A search-based falsifier over event sequences, guided by the margins: the standard falsification baseline
(S-TaLiRo, Breach: minimise the robustness) carried over to event sequences, as a (1+1) evolutionary algorithm.

- **Genome**: one number in [0, 1) per step. At step ``t`` the event is the ``floor(g[t] * k)``-th of the ``k``
  events correct in the current state (the falsifier knows the state machine, like masked Random), so every
  genome is a flyable sequence and a mutation early on re-routes the rest of the flight.
- **Fitness** of a flown sequence (lower is better): the smallest margin it reached over the (state, constraint)
  pairs not yet covered, a pair being covered once any earlier episode of the run violated it. A violation of an
  uncovered pair has a negative margin, so a sequence that finds something new beats one that only comes close;
  once found, the pair is covered and the search turns to the next nearest boundary. Each flown sequence keeps
  its per-pair minima, so the parent is re-scored against the grown archive without flying it again.
- **Search**: the child is the parent with ``max(1, Binomial(n, 1/n))`` genes redrawn among the ``n`` the
  parent's flight used (standard bit-wise mutation; at least one change, so no episode repeats a flight on the
  deterministic simulator); it replaces the parent when its fitness is no worse (neutral moves let it drift
  across plateaus).
- **Evaluation** flies the best sequence (``deterministic``); the saved model is the search state.
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from aitester.agents import register_agent
from aitester.agents.base import Agent

Pair = tuple[str, str]


def fitness(minima: dict[Pair, float], covered: set[Pair]) -> float:
    """The smallest margin reached over the uncovered pairs (inf when the flight neared none)."""
    return min((m for pair, m in minima.items() if pair not in covered), default=math.inf)


@register_agent
class FalsifierAgent(Agent):
    """The (1+1) EA falsifier (module docstring). Hyperparameters: ``sequence_length`` (genes drawn at first,
    default 60; a longer episode extends the genome)."""

    name = "falsifier"
    uses_action_mask = True

    def __init__(self, observation_space, action_space, *, seed: int, hyperparameters: dict | None = None):
        super().__init__(observation_space, action_space, seed=seed, hyperparameters=hyperparameters)
        settings = dict(hyperparameters or {})
        self.sequence_length = int(settings.pop("sequence_length", 60))
        if settings or self.sequence_length < 1:
            raise ValueError(f"the falsifier takes sequence_length >= 1 only, got {hyperparameters}")
        self.rng = np.random.default_rng([seed, 1])
        self.covered: set[Pair] = set()
        self.best: list[float] | None = None
        self.best_minima: dict[Pair, float] = {}
        self.best_used = 0
        self.candidate = self._genes(self.sequence_length)
        self._minima: dict[Pair, float] = {}
        self._violated: set[Pair] = set()
        self._used = 0

    def hyperparameters(self) -> dict:
        return {"sequence_length": self.sequence_length}

    def _genes(self, n: int) -> list[float]:
        return [float(g) for g in self.rng.random(n)]

    @property
    def best_fitness(self) -> float:
        """The best sequence's smallest margin over the pairs still uncovered."""
        return fitness(self.best_minima, self.covered)

    def predict(self, observation, state: Any = None, episode_start=None, deterministic: bool = False,
                action_mask: np.ndarray | None = None):
        if action_mask is None:
            raise ValueError("the falsifier needs the action mask of the current state")
        t = 0 if episode_start or state is None else int(state)
        genome = self.best if deterministic and self.best is not None else self.candidate
        while t >= len(genome):
            genome.extend(self._genes(self.sequence_length))
        correct = np.flatnonzero(action_mask)
        if correct.size == 0:
            return int(genome[t] * self.action_space.n), t + 1
        if not deterministic:
            self._used = t + 1
        return int(correct[int(genome[t] * correct.size)]), t + 1

    def observe(self, state, action, reward, next_observation, terminated, truncated, info) -> dict[str, float]:
        if not info.get("correct"):
            return {}
        where = info["next_state"]
        for result in info.get("results", ()):
            for constraint, margin in (getattr(result, "margins", None) or {}).items():
                if margin is not None:
                    pair = (where, constraint)
                    self._minima[pair] = min(self._minima.get(pair, math.inf), float(margin))
        self._violated.update((where, c) for c in info.get("failed", ()))
        return {}

    def end_episode(self, episode: int) -> dict[str, float]:
        self.episode = episode + 1
        child = fitness(self._minima, self.covered)
        if self.best is None or child <= self.best_fitness:
            self.best, self.best_minima, self.best_used = self.candidate, self._minima, self._used
        self.covered |= self._violated
        self.candidate = self._mutant()
        self._minima, self._violated, self._used = {}, set(), 0
        best = self.best_fitness
        return {"charts/best_margin": best if math.isfinite(best) else float("nan"),
                "charts/covered_pairs": float(len(self.covered))}

    def _mutant(self) -> list[float]:
        child = list(self.best)
        n = max(1, self.best_used)
        for i in self.rng.choice(n, size=min(n, max(1, int(self.rng.binomial(n, 1.0 / n)))), replace=False):
            child[int(i)] = float(self.rng.random())
        return child

    # -- saving: the search state is the model -----------------------------------------------------------

    def _state(self) -> dict:
        return {"agent": self.name, "seed": self.seed, "episode": self.episode,
                "hyperparameters": self.hyperparameters(), "action_space": {"n": int(self.action_space.n)},
                "best": self.best, "best_used": self.best_used,
                "best_minima": [[s, c, m] for (s, c), m in sorted(self.best_minima.items())],
                "covered": sorted(self.covered), "candidate": self.candidate,
                "rng": self.rng.bit_generator.state}

    def save(self, path: Path) -> Path:
        """The search state as one zip archive holding ``data.json``."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("data.json", json.dumps(self._state(), indent=1))
        tmp.replace(path)
        return path

    save_checkpoint = save

    def load_checkpoint(self, path: Path) -> None:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data.json"))
        if data.get("agent") != self.name or data["action_space"]["n"] != self.action_space.n:
            raise ValueError(f"{path} holds a {data.get('agent')!r} search over {data['action_space']['n']} "
                             f"actions, not a falsifier over {self.action_space.n}")
        self.episode = data["episode"]
        self.best, self.best_used = data["best"], data["best_used"]
        self.best_minima = {(s, c): m for s, c, m in data["best_minima"]}
        self.covered = {tuple(p) for p in data["covered"]}
        self.candidate = data["candidate"]
        self.rng.bit_generator.state = data["rng"]

    @classmethod
    def load(cls, path: Path, env: gym.Env | None = None) -> "FalsifierAgent":
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data.json"))
        if env is not None and data["action_space"]["n"] != env.action_space.n:
            raise ValueError(f"Action spaces do not match: Discrete({data['action_space']['n']}) != "
                             f"{env.action_space}")
        agent = cls(env.observation_space if env is not None else gym.spaces.Box(0, 1, (1,)),
                    gym.spaces.Discrete(data["action_space"]["n"]), seed=data["seed"],
                    hyperparameters=data["hyperparameters"])
        agent.load_checkpoint(path)
        return agent
