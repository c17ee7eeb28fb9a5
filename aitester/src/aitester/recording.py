"""A Gymnasium wrapper that writes every step and episode to a run directory as it happens (Contract 4).

Every agent is recorded the same way, including Stable-Baselines3 agents that step the environment themselves.
The wrapper also owns the seeding of episodes: episode i is reset with ``config.episode_seed(seed, i)``,
whoever calls ``reset``, so that a run, its resumption and a replay fly the same episodes.
"""

from __future__ import annotations

import time

import gymnasium as gym

from aitester.config import episode_seed
from aitester.results import EpisodeRecord, RunWriter, StepRecord, format_statustexts


class RunRecorder(gym.Wrapper):
    """Records the wrapped :class:`aitester.env.UASTestEnv` into ``writer``.

    :param env: the environment.
    :param writer: the run directory's writer.
    :param seed: the run's base seed.
    :param first_episode: number of the first episode flown (after a resume: the number of completed ones).
    """

    def __init__(self, env: gym.Env, writer: RunWriter, *, seed: int, first_episode: int = 0):
        super().__init__(env)
        self.writer = writer
        self.seed = seed
        self.next_episode = first_episode
        self.episode = -1
        self.last_episode: EpisodeRecord | None = None
        """The record of the episode that ended last."""
        self._in_episode = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start episode ``options["episode"]`` (default: the next one). A ``seed`` argument is ignored: the
        episode's seed is derived from the run seed and the episode number."""
        self.episode = int((options or {}).get("episode", self.next_episode))
        self.next_episode = self.episode + 1
        self._episode_seed = episode_seed(self.seed, self.episode)
        self._t_start = time.monotonic()
        obs, info = self.env.reset(seed=self._episode_seed)
        self._step = 0
        self._return = 0.0
        self._path = [info["state"]]
        self._violations: dict[str, None] = {}
        self._in_episode = True
        return obs, info

    def step(self, action):
        t0 = time.monotonic()
        obs, reward, terminated, truncated, info = self.env.step(action)
        t_step = time.monotonic() - t0
        self._return += float(reward)
        self._violations.update(dict.fromkeys(info["failed"]))
        if info["correct"] and info["next_state"] != self._path[-1]:
            self._path.append(info["next_state"])
        self.writer.write_step(StepRecord(
            episode=self.episode, step=self._step, state=info["state"], action=int(action), event=info["event"],
            correct=bool(info["correct"]), next_state=info["next_state"], reward=float(reward),
            failed=tuple(info["failed"]), undefined=tuple(info["undefined"]), outcome=info["outcome"],
            t_vehicle=float(info["t_vehicle"]), t_wall=t_step, message=str(info.get("message", "")),
            autopilot=format_statustexts(info.get("statustexts", ()))))
        if info["samples"]:
            self.writer.write_samples(self.episode, self._step, info["next_state"], info["samples"],
                                      info["results"], t_vehicle=info.get("sample_times"))
        self._step += 1
        if "episode_outcome" in info:
            self.last_episode = EpisodeRecord(
                episode=self.episode, ret=self._return, length=self._step, outcome=info["episode_outcome"],
                path=tuple(self._path), unique_violations=tuple(sorted(self._violations)),
                t_wall=time.monotonic() - self._t_start, seed=self._episode_seed)
            self.writer.write_episode(self.last_episode)
            self._in_episode = False
        return obs, reward, terminated, truncated, info
