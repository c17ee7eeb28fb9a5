"""AITester's agent: DQN (Mnih et al. 2015) with an LSTM Q-network, as the paper gives it, done properly.

- The Q-network is three stacked LSTM layers of 10 tanh units and a linear output with one value per action
  (paper, "Determining LSTM Architecture"); it reads a real sequence, the last ``sequence_length`` observations
  of the episode (the first observation repeated before the start), and the Q-values come from the last step.
- Replay memory of 1024 transitions, batches of 128, Adam at 0.001, SmoothL1Loss, gamma 0.999, a hard target
  update every 10 episodes, epsilon from 1 to 0.01 decaying exponentially per episode with constant 100
  (Table 3; :meth:`aitester.config.DQNArgs.epsilon`), or linearly to the floor at a given episode
  (``epsilon_schedule="linear"``, ``epsilon_floor_episode``: an exploration as long as the test budget).
  With ``explore_correct_events`` the random action is drawn from the events correct in the current state (the
  action mask the loops hand over), so exploring spends no step on an incorrect event.
- Only terminations stop the bootstrap (``(1 - terminated)``); a truncated episode bootstraps from its last
  observation, which the environment keeps.
- The greedy action is the arg-max over *all* actions, correct or not: the agent has to learn the state
  machine from the -1 reward, as in the paper; no action mask is applied.
- It collects from N environments at once (``aitester train --num-envs N``, :mod:`aitester.vector`, CleanRL's
  ``dqn.py`` with vector environments): each environment's episode has its own observation history (the
  ``state`` of :meth:`DQNLSTMAgent.predict`), every environment's transitions go into the one replay memory, a
  gradient step follows every ``train_frequency`` transitions whichever environment made them, and epsilon and
  the target updates run over completed episodes (``episode``: the number of episodes that ended), which with
  one environment is the number of the episode in flight.
"""

from __future__ import annotations

import io
import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from aitester.agents import register_agent
from aitester.agents.base import Agent
from aitester.config import DQNArgs

FORMAT_VERSION = 1


class LSTMQNetwork(nn.Module):
    """Q(s, .) from a sequence of observations: ``(batch, k, obs_dim) -> (batch, n_actions)``.

    :param obs_dim: size of one observation.
    :param n_actions: number of actions (events of the model).
    :param hidden_size: units per LSTM layer (paper: 10).
    :param num_layers: stacked LSTM layers (paper: 3).
    """

    def __init__(self, obs_dim: int, n_actions: int, hidden_size: int = 10, num_layers: int = 3):
        super().__init__()
        self.lstm = nn.LSTM(obs_dim, hidden_size, num_layers=num_layers, batch_first=True)
        self.head = nn.Linear(hidden_size, n_actions)

    def forward(self, sequences: torch.Tensor) -> torch.Tensor:
        outputs, _ = self.lstm(sequences)
        return self.head(outputs[:, -1])


class ReplayMemory:
    """A ring buffer of (sequence, action, reward, next sequence, terminated)."""

    def __init__(self, capacity: int, sequence_shape: tuple[int, int]):
        self.capacity = capacity
        self.sequences = np.zeros((capacity, *sequence_shape), np.float32)
        self.next_sequences = np.zeros((capacity, *sequence_shape), np.float32)
        self.actions = np.zeros(capacity, np.int64)
        self.rewards = np.zeros(capacity, np.float32)
        self.terminated = np.zeros(capacity, np.float32)
        self.position = 0
        self.size = 0

    def add(self, sequence, action, reward, next_sequence, terminated) -> None:
        i = self.position
        self.sequences[i], self.next_sequences[i] = sequence, next_sequence
        self.actions[i], self.rewards[i], self.terminated[i] = action, reward, float(terminated)
        self.position = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, rng: np.random.Generator, batch_size: int):
        idx = rng.integers(0, self.size, size=batch_size)
        return (torch.from_numpy(self.sequences[idx]), torch.from_numpy(self.actions[idx]),
                torch.from_numpy(self.rewards[idx]), torch.from_numpy(self.next_sequences[idx]),
                torch.from_numpy(self.terminated[idx]))

    def state_dict(self) -> dict[str, np.ndarray]:
        return {"sequences": self.sequences, "next_sequences": self.next_sequences, "actions": self.actions,
                "rewards": self.rewards, "terminated": self.terminated,
                "cursor": np.array([self.position, self.size])}

    def load_state_dict(self, arrays: dict[str, np.ndarray]) -> None:
        for name in ("sequences", "next_sequences", "actions", "rewards", "terminated"):
            if arrays[name].shape != getattr(self, name).shape:
                raise ValueError(f"replay memory {name} has shape {arrays[name].shape}, "
                                 f"expected {getattr(self, name).shape}")
            setattr(self, name, arrays[name].copy())
        self.position, self.size = (int(v) for v in arrays["cursor"])


def _space_to_json(space: gym.spaces.Box) -> dict:
    return {"shape": list(space.shape), "low": float(np.min(space.low)), "high": float(np.max(space.high)),
            "dtype": str(space.dtype)}


def _space_from_json(d: dict) -> gym.spaces.Box:
    return gym.spaces.Box(d["low"], d["high"], tuple(d["shape"]), np.dtype(d["dtype"]))


def _versions() -> dict[str, str]:
    import platform

    from aitester import __version__
    return {"aitester": __version__, "torch": torch.__version__, "gymnasium": gym.__version__,
            "numpy": np.__version__, "python": platform.python_version(), "format": str(FORMAT_VERSION)}


def _torch_bytes(obj: Any) -> bytes:
    buffer = io.BytesIO()
    torch.save(obj, buffer)
    return buffer.getvalue()


def _torch_load(archive: zipfile.ZipFile, name: str) -> Any:
    # weights_only: a shared model archive is input from elsewhere, and a full unpickler would run whatever
    # code it names; tensors, numbers, strings and containers are all that an archive of ours holds.
    try:
        return torch.load(io.BytesIO(archive.read(name)), weights_only=True)
    except pickle.UnpicklingError as e:
        raise ValueError(f"{archive.filename}: {name} holds more than tensors and plain values, "
                         f"refused (it could run code when loaded): {str(e).splitlines()[0]}") from None


@register_agent
class DQNLSTMAgent(Agent):
    """The paper's DQN+LSTM agent.

    :param observation_space: a 1-D ``Box`` (``UASTestEnv``'s observation).
    :param action_space: ``Discrete(n)``, one action per event.
    :param seed: seeds the network initialisation, exploration and replay sampling.
    :param hyperparameters: fields of :class:`aitester.config.DQNArgs` (defaults: the paper's Table 3).
    """

    name = "dqn-lstm"
    collects_from_vector_envs = True

    def __init__(self, observation_space, action_space, *, seed: int, hyperparameters: dict | None = None):
        super().__init__(observation_space, action_space, seed=seed, hyperparameters=hyperparameters)
        if not (isinstance(observation_space, gym.spaces.Box) and len(observation_space.shape) == 1):
            raise TypeError(f"DQNLSTMAgent needs a 1-D Box observation space, got {observation_space}")
        self.args = DQNArgs.from_dict(hyperparameters or {})
        a = self.args
        self.obs_dim = int(observation_space.shape[0])
        self.n_actions = int(action_space.n)
        torch.manual_seed(seed)
        self.rng = np.random.default_rng(seed)
        self.policy = LSTMQNetwork(self.obs_dim, self.n_actions, a.hidden_size, a.num_layers)
        self.target = LSTMQNetwork(self.obs_dim, self.n_actions, a.hidden_size, a.num_layers)
        self.target.load_state_dict(self.policy.state_dict())
        self.optimizer = torch.optim.Adam(self.policy.parameters(), lr=a.learning_rate)
        self.loss_fn = nn.SmoothL1Loss()
        self.memory = ReplayMemory(a.buffer_size, (a.sequence_length, self.obs_dim))
        self.global_step = 0
        self.uses_action_mask = a.explore_correct_events

    def hyperparameters(self) -> dict:
        return self.args.to_dict()

    @property
    def epsilon(self) -> float:
        """The exploration rate now: the schedule at the number of completed episodes (with one environment, the
        number of the episode in flight)."""
        return self.args.epsilon(self.episode)

    def _sequence(self, observation: np.ndarray, state: Any, episode_start: bool | None) -> np.ndarray:
        obs = np.asarray(observation, np.float32).reshape(1, self.obs_dim)
        if state is None or episode_start:
            return np.repeat(obs, self.args.sequence_length, axis=0)
        return np.concatenate([state[1:], obs])

    def q_values(self, sequence: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.policy(torch.from_numpy(sequence[None])).numpy()[0]

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = False,
                action_mask: np.ndarray | None = None):
        sequence = self._sequence(observation, state, episode_start)
        if not deterministic and self.rng.random() < self.epsilon:
            if action_mask is not None and np.any(action_mask):
                correct = np.flatnonzero(action_mask)
                return int(correct[self.rng.integers(len(correct))]), sequence
            return int(self.rng.integers(self.n_actions)), sequence
        return int(np.argmax(self.q_values(sequence))), sequence

    def action_values(self, observation, state, episode_start):
        sequence = self._sequence(observation, state, episode_start)
        return self.q_values(sequence), sequence

    def observe(self, state, action, reward, next_observation, terminated, truncated, info) -> dict[str, float]:
        next_sequence = self._sequence(next_observation, state, False)
        self.memory.add(state, action, reward, next_sequence, terminated)
        self.global_step += 1
        a = self.args
        if self.memory.size < max(a.learning_starts, 1) or self.global_step % a.train_frequency:
            return {}
        return self._optimise()

    def _optimise(self) -> dict[str, float]:
        a = self.args
        sequences, actions, rewards, next_sequences, terminated = self.memory.sample(self.rng, a.batch_size)
        with torch.no_grad():
            next_q = self.target(next_sequences).max(dim=1).values
            td_target = rewards + a.gamma * next_q * (1.0 - terminated)
        q = self.policy(sequences).gather(1, actions[:, None]).squeeze(1)
        loss = self.loss_fn(q, td_target)
        self.optimizer.zero_grad()
        loss.backward()
        nn.utils.clip_grad_value_(self.policy.parameters(), a.max_grad_value)
        self.optimizer.step()
        return {"losses/td_loss": loss.item(), "losses/q_values": q.mean().item()}

    def end_episode(self, episode: int) -> dict[str, float]:
        self.episode = episode + 1
        if self.episode % self.args.target_update == 0:
            self.target.load_state_dict(self.policy.state_dict())
        return {"charts/epsilon": self.epsilon}

    # -- saving -----------------------------------------------------------------------------------------------

    def _config(self) -> dict:
        return {"agent": self.name, "seed": self.seed, "episode": self.episode, "global_step": self.global_step,
                "hyperparameters": self.args.to_dict(),
                "observation_space": _space_to_json(self.observation_space),
                "action_space": {"n": self.n_actions}, "versions": _versions()}

    def save(self, path: Path) -> Path:
        """The trained model as one zip archive (SB3 ``save_to_zip_file``): ``data.json`` (config, spaces,
        versions) and ``policy.pth`` (the policy network's state_dict)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("data.json", json.dumps(self._config(), indent=2))
            z.writestr("policy.pth", _torch_bytes(self.policy.state_dict()))
        tmp.replace(path)
        return path

    @classmethod
    def load(cls, path: Path, env: gym.Env | None = None) -> "DQNLSTMAgent":
        with zipfile.ZipFile(path) as z:
            config = json.loads(z.read("data.json"))
            if config.get("agent") != cls.name:
                raise ValueError(f"{path} holds a {config.get('agent')!r} model, not {cls.name!r}")
            observation_space = _space_from_json(config["observation_space"])
            action_space = gym.spaces.Discrete(config["action_space"]["n"])
            if env is not None:
                if observation_space != env.observation_space:
                    raise ValueError(f"Observation spaces do not match: {observation_space} != "
                                     f"{env.observation_space}")
                if action_space != env.action_space:
                    raise ValueError(f"Action spaces do not match: {action_space} != {env.action_space}")
            agent = cls(observation_space, action_space, seed=config["seed"],
                        hyperparameters=config["hyperparameters"])
            agent.policy.load_state_dict(_torch_load(z, "policy.pth"))
        agent.target.load_state_dict(agent.policy.state_dict())
        agent.episode = config["episode"]
        agent.global_step = config["global_step"]
        return agent

    def save_checkpoint(self, path: Path) -> Path:
        """Everything training needs to go on as if never stopped: the model archive plus ``target.pth``,
        ``optimizer.pth``, ``replay.npz`` and ``rng.pth`` (torch and numpy generator states)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        replay = io.BytesIO()
        np.savez(replay, **self.memory.state_dict())
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("data.json", json.dumps(self._config(), indent=2))
            z.writestr("policy.pth", _torch_bytes(self.policy.state_dict()))
            z.writestr("target.pth", _torch_bytes(self.target.state_dict()))
            z.writestr("optimizer.pth", _torch_bytes(self.optimizer.state_dict()))
            z.writestr("replay.npz", replay.getvalue())
            z.writestr("rng.pth", _torch_bytes({"torch": torch.get_rng_state(),
                                                "numpy": self.rng.bit_generator.state}))
        tmp.replace(path)
        return path

    def load_checkpoint(self, path: Path) -> None:
        with zipfile.ZipFile(path) as z:
            config = json.loads(z.read("data.json"))
            saved = _space_from_json(config["observation_space"])
            if saved != self.observation_space:
                raise ValueError(f"Observation spaces do not match: {saved} != {self.observation_space}")
            # A checkpoint saved before a hyperparameter existed trained with that field's default.
            if DQNArgs.from_dict(config["hyperparameters"]) != self.args:
                raise ValueError(f"{path} was trained with hyperparameters {config['hyperparameters']}, "
                                 f"this run has {self.args.to_dict()}")
            self.policy.load_state_dict(_torch_load(z, "policy.pth"))
            self.target.load_state_dict(_torch_load(z, "target.pth"))
            self.optimizer.load_state_dict(_torch_load(z, "optimizer.pth"))
            with np.load(io.BytesIO(z.read("replay.npz"))) as arrays:
                self.memory.load_state_dict({k: arrays[k] for k in arrays.files})
            rng = _torch_load(z, "rng.pth")
        torch.set_rng_state(rng["torch"])
        self.rng.bit_generator.state = rng["numpy"]
        self.episode = config["episode"]
        self.global_step = config["global_step"]
