"""Configuration of AITester: where the systems under test live, what the observation holds, and the
hyperparameters of the paper's DQN+LSTM agent (Table 3 of the paper).

Everything a run depends on is here, so that the run directory's ``run.json`` can record it and a later
``aitester replay`` or ``aitester export`` needs nothing else.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from aitester.reward import DEFAULT_REWARD

REPO_ROOT = Path(__file__).resolve().parents[3]
"""The UAST repository (``aitester/src/aitester/config.py`` is three levels below it)."""

SHARED_MODELS = REPO_ROOT / "shared-models"
"""One folder per system under test, each holding ``<Name>.uml``, ``<Name>.ocl`` and optionally more constraint
files ``<Name>-<part>.ocl`` (e.g. the checks of seeded faults)."""

DEFAULT_SYSTEM = "ArduCopter"


def system_files(system: str = DEFAULT_SYSTEM) -> tuple[Path, tuple[Path, ...]]:
    """The model and the constraint files of a system under test in ``shared-models/<system>/``: ``<system>.ocl``
    first, then every ``<system>-<part>.ocl`` in name order (other ``.ocl`` files, such as a paper listing, are
    not part of the system's default constraints)."""
    folder = SHARED_MODELS / system
    return folder / f"{system}.uml", (folder / f"{system}.ocl", *sorted(folder.glob(f"{system}-*.ocl")))


def systems_under_test() -> list[str]:
    """Names of the folders of ``shared-models/`` that hold both a ``<Name>.uml`` and a ``<Name>.ocl``."""
    if not SHARED_MODELS.is_dir():
        return []
    return sorted(
        d.name for d in SHARED_MODELS.iterdir()
        if d.is_dir() and (d / f"{d.name}.uml").is_file() and (d / f"{d.name}.ocl").is_file()
    )


def constraint_files(value: str | os.PathLike[str] | Sequence[str | os.PathLike[str]] | None) -> tuple[Path, ...]:
    """The constraint files a config value names: one path or a sequence of paths (``run.json`` of runs made
    before several files were accepted holds a single string)."""
    if value is None:
        return ()
    if isinstance(value, (str, os.PathLike)):
        return (Path(value),)
    return tuple(Path(v) for v in value)


def gateway_constraints(paths: Sequence[str | os.PathLike[str]]) -> str | list[str]:
    """The ``constraints`` argument of ``ModelGateway``: the path itself for one file, the list for several."""
    if not paths:
        raise ValueError("no constraint file given")
    return str(paths[0]) if len(paths) == 1 else [str(p) for p in paths]


def relative_to_repo(path: Path | str) -> str:
    """A path as the run configuration records it: relative to the repository where it lies inside it."""
    resolved = Path(path).resolve()
    try:
        return str(resolved.relative_to(REPO_ROOT))
    except ValueError:
        return str(resolved)


def resolve_repo_path(path: Path | str) -> Path:
    """Inverse of :func:`relative_to_repo`."""
    p = Path(path)
    return p if p.is_absolute() else REPO_ROOT / p


PAPER_OBSERVATION: dict[str, str] = {
    "altitude": "LocationGlobalRelative.altitude_AGL",
    "airspeed": "UAV.airspeed",
    "groundspeed": "UAV.groundspeed",
    "roll": "Attitude.roll",
    "pitch": "Attitude.pitch",
    "yaw": "Attitude.yaw",
    "heading": "UAV.heading",
    "battery": "Battery.level",
    "distance": "RangeFinder.distance",
}
"""The flight-data part of the paper's state tuple (Definition 1: s1..s9), name -> Contract 1 key."""

KEY_RANGES: dict[str, tuple[float, float]] = {
    "LocationGlobalRelative.altitude_AGL": (0.0, 100.0),
    "LocationGlobal.altitude_MSL": (0.0, 1000.0),
    "LocationLocal.north": (-200.0, 200.0),
    "LocationLocal.east": (-200.0, 200.0),
    "LocationLocal.down": (-100.0, 10.0),
    "Location.latitude": (-90.0, 90.0),
    "Location.longitude": (-180.0, 180.0),
    "UAV.airspeed": (0.0, 30.0),
    "UAV.groundspeed": (0.0, 30.0),
    "UAV.heading": (0.0, 360.0),
    "UAV.thrust": (0.0, 1.0),
    "Attitude.roll": (-180.0, 180.0),
    "Attitude.pitch": (-90.0, 90.0),
    "Attitude.yaw": (-180.0, 180.0),
    "Attitude.roll_speed": (-360.0, 360.0),
    "Attitude.pitch_speed": (-360.0, 360.0),
    "Attitude.yaw_speed": (-360.0, 360.0),
    "Attitude.yaw_rate": (-180.0, 180.0),
    "Velocity.vx": (-30.0, 30.0),
    "Velocity.vy": (-30.0, 30.0),
    "Velocity.vz": (-10.0, 10.0),
    "Battery.voltage": (0.0, 30.0),
    "Battery.current": (0.0, 100.0),
    "Battery.level": (0.0, 100.0),
    "RangeFinder.distance": (0.0, 50.0),
    "RangeFinder.voltage": (0.0, 5.0),
    "Barometer.pressure": (800.0, 1100.0),
    "Barometer.temperature": (-40.0, 60.0),
    "Barometer.climb_rate": (-10.0, 10.0),
}
"""The range each flight-data key is scaled from to [0, 1] in the observation (values outside are clipped).
The ranges cover what a small multirotor flies in the units of Contract 1; pass ``key_ranges`` to the
environment for other vehicles."""


EPSILON_SCHEDULES = ("exponential", "linear")
"""How the DQN agent's exploration rate falls over the episodes (:meth:`DQNArgs.epsilon`)."""


@dataclass
class DQNArgs:
    """Hyperparameters of the paper's DQN with an LSTM Q-network. Defaults are Table 3 of the paper unless a
    field says otherwise."""

    learning_rate: float = 0.001
    """Adam learning rate (Table 3)."""
    batch_size: int = 128
    """transitions per gradient step, sampled uniformly from the replay memory (Table 3)."""
    buffer_size: int = 1024
    """replay memory capacity in transitions; the oldest is overwritten first (Table 3)."""
    target_update: int = 10
    """episodes between hard copies of the policy network into the target network (Table 3)."""
    gamma: float = 0.999
    """discount factor of Eq. 2 (Table 3)."""
    epsilon_start: float = 1.0
    """exploration rate of episode 0 (Table 3)."""
    epsilon_end: float = 0.01
    """exploration rate the schedule tends to (Table 3)."""
    epsilon_decay: float = 100.0
    """episodes of the exponential decay: eps(ep) = end + (start - end) * exp(-ep / decay). Table 3 gives 100
    without a unit; per episode (not per step) puts eps at 0.38 after 100 of the paper's 1000 episodes and at
    the floor in the last third, which is what its learning curve shows."""
    epsilon_schedule: str = "exponential"
    """``exponential`` (Table 3, ``epsilon_decay``) or ``linear``: from ``epsilon_start`` at episode 0 straight
    down to ``epsilon_end`` at episode ``epsilon_floor_episode`` and there after (CleanRL's linear schedule), so
    that exploration lasts as long as the test budget when that is the run's last episode."""
    epsilon_floor_episode: int = 999
    """the episode at which the ``linear`` schedule reaches ``epsilon_end`` (default: the last of the paper's
    1000)."""
    explore_correct_events: bool = False
    """draw epsilon's random action from the events correct in the current state (the environment's action
    mask) instead of from all of them; the greedy action is still the arg-max over every event, so the agent
    still learns the state machine from the -1 of an incorrect one. Not in the paper (its exploration is
    uniform)."""
    hidden_size: int = 10
    """hidden units of each LSTM layer (paper, "Determining LSTM Architecture")."""
    num_layers: int = 3
    """stacked LSTM layers (paper, "Determining LSTM Architecture")."""
    sequence_length: int = 4
    """observations fed to the LSTM as one sequence: the last k of the episode, the first repeated at its start.
    Not in the paper, whose code fed one observation (a sequence of length 1); 4 covers a take-off-climb-turn
    context."""
    learning_starts: int = 128
    """transitions stored before the first gradient step (one batch; the paper's code starts at one batch)."""
    train_frequency: int = 1
    """environment steps between gradient steps (CleanRL dqn.py; the paper optimises after every step)."""
    max_grad_value: float = 100.0
    """gradients are clipped to +-this value (PyTorch's DQN tutorial, on which the paper's code is based)."""

    def __post_init__(self) -> None:
        if self.epsilon_schedule not in EPSILON_SCHEDULES:
            raise ValueError(f"epsilon_schedule {self.epsilon_schedule!r}: expected one of {EPSILON_SCHEDULES}")
        if self.epsilon_floor_episode < 1:
            raise ValueError(f"epsilon_floor_episode {self.epsilon_floor_episode}: expected an episode >= 1")

    def epsilon(self, episode: int) -> float:
        """The exploration rate of an episode (0-based)."""
        if self.epsilon_schedule == "linear":
            share = min(episode / self.epsilon_floor_episode, 1.0)
            return self.epsilon_start + (self.epsilon_end - self.epsilon_start) * share
        return self.epsilon_end + (self.epsilon_start - self.epsilon_end) * math.exp(-episode / self.epsilon_decay)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict) -> "DQNArgs":
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        if unknown:
            raise ValueError(f"unknown DQN hyperparameters {unknown}; known: {sorted(names)}")
        return cls(**values)


PAPER_TRAIN_EPISODES = 1000
"""Training episodes of the paper's experiments (Table 3)."""
PAPER_EVAL_EPISODES = 100
"""Evaluation episodes of the paper's experiments (Table 3)."""


@dataclass
class RunConfig:
    """One run of AITester (training, evaluation or the Random baseline) as the CLI and the experiment set it
    up. ``to_record()`` is what ``run.json`` stores, so that replay and export can rebuild the environment."""

    run_dir: Path
    """directory of the run's results (Contract 4)."""
    phase: str = "train"
    """``train``, ``eval`` or ``random``."""
    agent: str = "dqn-lstm"
    """registered agent name (``aitester.agents``)."""
    episodes: int = 100
    """episodes to fly."""
    seed: int = 1
    """base seed: agent seed, and episode i is reset with a seed derived from (seed, i)."""
    model: Path = dataclasses.field(default_factory=lambda: system_files()[0])
    """the system under test's UML model."""
    constraints: tuple[Path, ...] = dataclasses.field(default_factory=lambda: system_files()[1])
    """its OCL constraint files (one or several; the gateway evaluates them together)."""
    vehicle: str = "embedded"
    """``embedded``, ``sitl`` or a DroneKit connection string."""
    instance: int | None = None
    """embedded-simulator or SITL instance (port 5760 + 10 * instance); None picks a free one."""
    speedup: float | None = None
    """ArduPilot SITL's ``--speedup`` (vehicle ``sitl`` only); None: ``vehicles.SITL_DEFAULT_SPEEDUP``."""
    faults: tuple[str, ...] = ()
    """embedded-simulator faults switched on (uav-sim/README.md)."""
    window: float = 3.0
    """vehicle seconds per action (DESIGN.md)."""
    sample_period: float = 0.5
    """vehicle seconds between samples (DESIGN.md)."""
    max_episode_steps: int = 60
    """step limit of an episode, a truncation (DESIGN.md)."""
    history: int = 1
    """frames per observation."""
    hyperparameters: dict = dataclasses.field(default_factory=dict)
    """agent hyperparameters overriding its defaults (DQN+LSTM: :class:`DQNArgs` fields)."""
    checkpoint_every: int = 10
    """episodes between named checkpoints ``checkpoints/aitester_{episodes}_episodes.zip``."""
    resume: bool = False
    """continue the run in ``run_dir`` after its last completed episode."""
    load: Path | None = None
    """trained model to evaluate (phase ``eval``)."""
    tensorboard: bool = True
    """write TensorBoard event files to ``run_dir/tensorboard``."""
    progress: bool = True
    """show a tqdm progress bar."""
    num_envs: int = 1
    """environments training collects from at once, each in its own process with its own simulator and gateway
    (:mod:`aitester.vector`); 1 flies them one at a time in this process."""
    reward: str = DEFAULT_REWARD
    """what a step pays: ``novelty`` (the guided reward) or ``paper`` (Eq. 1), :mod:`aitester.reward`."""
    eval_policy: str = "epsilon"
    """how evaluation picks actions from a trained agent: ``greedy``, ``epsilon`` or ``softmax``
    (:mod:`aitester.policy`)."""
    eval_epsilon: float = 0.05
    """the chance of a uniformly random action at each evaluation step under ``epsilon``."""
    eval_temperature: float = 1.0
    """the softmax temperature over the agent's action values under ``softmax``, in their units."""

    def to_record(self, model_info: dict | None = None, hyperparameters: dict | None = None) -> dict:
        return {"phase": self.phase, "agent": self.agent, "episodes": self.episodes, "seed": self.seed,
                "model": relative_to_repo(self.model),
                "constraints": [relative_to_repo(p) for p in constraint_files(self.constraints)],
                "vehicle": self.vehicle, "speedup": self.speedup, "faults": list(self.faults),
                "window": self.window,
                "sample_period": self.sample_period, "max_episode_steps": self.max_episode_steps,
                "history": self.history,
                "hyperparameters": self.hyperparameters if hyperparameters is None else hyperparameters,
                "checkpoint_every": self.checkpoint_every, "reward": self.reward,
                "eval_policy": self.eval_policy, "eval_epsilon": self.eval_epsilon,
                "eval_temperature": self.eval_temperature,
                "load": None if self.load is None else relative_to_repo(self.load), "num_envs": self.num_envs,
                "model_info": model_info or {}}


def episode_seed(seed: int, episode: int) -> int:
    """The reset seed of an episode: independent streams per (run seed, episode), the same however the run
    was interrupted and resumed."""
    import numpy as np
    return int(np.random.SeedSequence([seed, episode]).generate_state(1)[0])
