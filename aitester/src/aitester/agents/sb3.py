"""Stable-Baselines3 agents on the same environment: SB3's DQN, sb3-contrib's QR-DQN and RecurrentPPO.

They own their learning loop (``model.learn``), so they set ``drives_env``; the training loop hands them the
environment wrapped in the recorder, which writes every step and episode to the run directory as for any other
agent. Training stops after the requested number of episodes. Models are saved in SB3's own zip format, and
SB3's ``load`` checks the spaces ("Observation spaces do not match: X != Y"). A checkpoint adds what SB3's model
file leaves out: the replay buffer (SB3's ``save_replay_buffer``), the episodes completed and the random
generators' states (SB3's ``load`` seeds them again with the run's seed).
"""

from __future__ import annotations

import io
import json
import pickle
import random
import zipfile
from pathlib import Path
from typing import Any, Callable, ClassVar

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit

from aitester.agents import register_agent
from aitester.agents.base import Agent


_LAST_STEP = ("buffer_actions", "new_obs", "rewards", "dones", "infos")
"""The locals of an off-policy algorithm's ``collect_rollouts`` that it stores after the callback of a step."""


class _StopAfterEpisodes(BaseCallback):
    """Counts episodes, calls ``on_episode`` after each, stops after ``episodes``. An episode ends inside the
    callback of its last step, before SB3 stores that step: the agent keeps it for a checkpoint (see
    :meth:`SB3Agent.load_checkpoint`)."""

    def __init__(self, agent: "SB3Agent", episodes: int, on_episode: Callable[[int], None]):
        super().__init__()
        self.agent = agent
        self.episodes = episodes
        self.on_episode = on_episode
        self.train_freq: TrainFreq | None = None

    def _on_training_start(self) -> None:
        self.train_freq = self.agent.catch_up()

    def _on_rollout_end(self) -> None:
        if self.train_freq is not None:
            self.model.train_freq, self.train_freq = self.train_freq, None

    def _on_step(self) -> bool:
        for done in self.locals["dones"]:
            if done:
                self.agent.episode += 1
                if isinstance(self.model, OffPolicyAlgorithm):
                    self.agent.last_step = {k: self.locals[k] for k in _LAST_STEP}
                self.on_episode(self.agent.episode - 1)
        return self.agent.episode < self.episodes


class SB3Agent(Agent):
    """An agent backed by a Stable-Baselines3 algorithm.

    :param hyperparameters: keyword arguments of the algorithm's constructor (its own defaults otherwise),
        plus ``policy`` (default ``MlpPolicy``, or ``MlpLstmPolicy`` for RecurrentPPO).
    """

    drives_env = True
    algorithm: ClassVar[Any]
    default_policy: ClassVar[str] = "MlpPolicy"

    def __init__(self, observation_space, action_space, *, seed: int, hyperparameters: dict | None = None):
        super().__init__(observation_space, action_space, seed=seed, hyperparameters=hyperparameters)
        self._kwargs = dict(hyperparameters or {})
        self._policy = self._kwargs.pop("policy", self.default_policy)
        self.model: Any = None
        self.last_step: dict[str, Any] | None = None
        """The locals of the step that ended the last episode, which SB3 had not stored yet."""
        self._resumed = False

    def hyperparameters(self) -> dict:
        return {"policy": self._policy, **self._kwargs}

    def learn(self, env: gym.Env, episodes: int, on_episode: Callable[[int], None]) -> None:
        if self.model is None:
            self.model = self.algorithm(self._policy, env, seed=self.seed, verbose=0, **self._kwargs)
        else:
            self.model.set_env(env)
        limit = getattr(env.unwrapped, "max_episode_steps", 1000)
        # SB3 adds the steps already taken to the total: a resumed run keeps the schedules (exploration,
        # learning rate) of the run without the stop, which planned episodes * limit steps.
        self.model.learn(total_timesteps=episodes * limit - self.model.num_timesteps, reset_num_timesteps=False,
                         callback=_StopAfterEpisodes(self, episodes, on_episode))

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False):
        if self.model is None:
            raise RuntimeError(f"{self.name}: learn() or load() before predict()")
        starts = np.array([bool(episode_start) if episode_start is not None else state is None])
        action, state = self.model.predict(observation, state=state, episode_start=starts,
                                           deterministic=deterministic)
        return int(np.asarray(action).reshape(-1)[0]), state

    def save(self, path: Path) -> Path:
        if self.model is None:
            raise RuntimeError(f"{self.name}: nothing learnt to save")
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.model.save(path)
        return path

    @classmethod
    def load(cls, path: Path, env: gym.Env | None = None) -> "SB3Agent":
        model = cls.algorithm.load(path, env=env)
        agent = cls(model.observation_space, model.action_space, seed=int(model.seed or 0))
        agent.model = model
        return agent

    def save_checkpoint(self, path: Path) -> Path:
        """One zip: ``model.zip`` (SB3's), ``replay_buffer.pkl`` (off-policy algorithms), ``training.json``
        (episodes completed) and ``rng.pkl`` (Python, NumPy, torch and action-space generator states)."""
        if self.model is None:
            raise RuntimeError(f"{self.name}: nothing learnt to save")
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        model = io.BytesIO()
        self.model.save(model)
        rng = {"random": random.getstate(), "numpy": np.random.get_state(), "torch": torch.get_rng_state(),
               "action_space": self.model.action_space.np_random.bit_generator.state}
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("model.zip", model.getvalue())
            if isinstance(self.model, OffPolicyAlgorithm):
                buffer = io.BytesIO()
                self.model.save_replay_buffer(buffer)
                z.writestr("replay_buffer.pkl", buffer.getvalue())
                z.writestr("last_step.pkl", pickle.dumps(self.last_step))
            z.writestr("training.json", json.dumps({"agent": self.name, "episode": self.episode}))
            z.writestr("rng.pkl", pickle.dumps(rng))
        tmp.replace(path)
        return path

    def load_checkpoint(self, path: Path) -> None:
        with zipfile.ZipFile(path) as z:
            training = json.loads(z.read("training.json"))
            if training["agent"] != self.name:
                raise ValueError(f"{path} holds a {training['agent']!r} checkpoint, not {self.name!r}")
            self.model = self.algorithm.load(io.BytesIO(z.read("model.zip")))
            if "replay_buffer.pkl" in z.namelist():
                self.model.load_replay_buffer(io.BytesIO(z.read("replay_buffer.pkl")))
                self.last_step = pickle.loads(z.read("last_step.pkl"))
            rng = pickle.loads(z.read("rng.pkl"))
        random.setstate(rng["random"])
        np.random.set_state(rng["numpy"])
        torch.set_rng_state(rng["torch"])
        self.model.action_space.np_random.bit_generator.state = rng["action_space"]
        self.episode = training["episode"]
        if self.last_step is not None:
            self._store_last_step()

    def _store_last_step(self) -> None:
        """Store the step that ended the checkpoint's episode, from the observation before it (which the
        checkpoint holds), as SB3's off-policy loop does after that step's callback. SB3 has no API for
        resuming mid-rollout (its own checkpoints are taken between rollouts); this and :meth:`catch_up` follow
        ``OffPolicyAlgorithm.collect_rollouts`` and ``learn`` of stable-baselines3 2.x."""
        m, step = self.model, self.last_step
        m._store_transition(m.replay_buffer, step["buffer_actions"], step["new_obs"], step["rewards"],
                            step["dones"], step["infos"])
        self._resumed = True

    def catch_up(self) -> TrainFreq | None:
        """At the start of a resumed ``learn`` (SB3's logger set up): the rest of what SB3 does after the
        checkpoint's step (the schedules, the episode count, the gradient steps of a rollout that ended with
        it), or else a first rollout shortened to end where the run without the stop ends it; returns the
        rollout length to restore after that first rollout."""
        m = self.model
        if not self._resumed:
            return None
        self._resumed = False
        m._update_current_progress_remaining(m.num_timesteps, m._total_timesteps)
        m._on_step()
        m._episode_num += 1
        freq = m.train_freq
        done = m.num_timesteps if freq.unit == TrainFrequencyUnit.STEP else m._episode_num
        if done % freq.frequency:
            m.train_freq = TrainFreq(freq.frequency - done % freq.frequency, freq.unit)
            return freq
        if m.num_timesteps > m.learning_starts:
            gradient_steps = m.gradient_steps if m.gradient_steps >= 0 else freq.frequency
            if gradient_steps > 0:
                m.train(batch_size=m.batch_size, gradient_steps=gradient_steps)
        return None


@register_agent
class SB3DQNAgent(SB3Agent):
    """Stable-Baselines3 DQN (``stable_baselines3.DQN``)."""

    name = "sb3-dqn"
    from stable_baselines3 import DQN as algorithm


@register_agent
class QRDQNAgent(SB3Agent):
    """sb3-contrib Quantile Regression DQN (``sb3_contrib.QRDQN``)."""

    name = "sb3-qrdqn"
    from sb3_contrib import QRDQN as algorithm


@register_agent
class RecurrentPPOAgent(SB3Agent):
    """sb3-contrib PPO with an LSTM policy (``sb3_contrib.RecurrentPPO``)."""

    name = "sb3-recurrentppo"
    default_policy = "MlpLstmPolicy"
    from sb3_contrib import RecurrentPPO as algorithm
