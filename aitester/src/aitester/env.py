"""The UAV test environment: a Gymnasium environment built entirely from a system under test's UML model.

Nothing here names a vehicle, a flight mode or a constraint: the actions are the events of the model's flight
state machine, the abstract states are its flattened states, the observed flight data are keys of the UAS
structural profile (Contract 1), and the reward comes from the model's OCL constraints evaluated by the model
handler (Eclipse OCL, through :mod:`aitester.gateway`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from aitester.config import KEY_RANGES, PAPER_OBSERVATION, constraint_files, gateway_constraints
from aitester.settle import load_settle_times
from aitester.vehicle_link import DroneKitLink, VehicleLink, link_lost_errors

log = logging.getLogger(__name__)

EPISODE_OUTCOMES = ("goal", "crash", "truncated", "link_lost", "aborted")


@dataclass(frozen=True)
class SampleVerdict:
    """What the constraints said about one sample: an ``EvaluationResult`` without its evaluation time, so that
    the same seed and actions give equal ``info`` dicts (Gymnasium's determinism check compares them). ``margins``
    are the signed margins by constraint id (docs/INTERFACES.md, "Margins"); samples.csv records them."""

    failed: tuple[str, ...]
    undefined: tuple[str, ...]
    margins: Mapping[str, float | None] = field(default_factory=dict)


class UASTestEnv(gym.Env):
    """
    ## Description

    AITester's environment (paper, section "System-level Testing of UAS"). The agent flies a vehicle by choosing
    events of the system under test's flight state machine; it is rewarded for choosing events the machine
    allows in the current state and for every OCL constraint the vehicle violates while it flies them. The
    machine is the flattened one the model handler reports in ``describe()``: composite states become product
    states such as ``Climb_TurningLeft``.

    ## Action Space

    ``Discrete(n)``, one action per event of the model, in the order of ``describe()["events"]``
    (``env.event_names[a]`` is the event of action ``a``). Every action is always available: an event without a
    transition from the current state is *incorrect* (Definition 3), like an illegal pickup in Gymnasium's Taxi.
    ``info["action_mask"]`` (int8, 1 = correct) says which are correct in the current state.

    ## Observation Space

    ``Box(0, 1, (history * frame,), float32)``: the last ``history`` frames, oldest first, each frame being

    | part | size | content |
    |---|---|---|
    | abstract state | number of flattened states | one-hot of the current state (``env.state_names``) |
    | flight data | number of keys | each key of ``observation_keys`` scaled from its range to [0, 1], clipped |
    | presence | number of keys | 1 if the vehicle reported the key in the last sample, else 0 |

    The default keys are the paper's state tuple (Definition 1, ``config.PAPER_OBSERVATION``):

    | name | key | range scaled from |
    |---|---|---|
    | altitude | ``LocationGlobalRelative.altitude_AGL`` | 0 .. 100 m |
    | airspeed | ``UAV.airspeed`` | 0 .. 30 m/s |
    | groundspeed | ``UAV.groundspeed`` | 0 .. 30 m/s |
    | roll | ``Attitude.roll`` | -180 .. 180 deg |
    | pitch | ``Attitude.pitch`` | -90 .. 90 deg |
    | yaw | ``Attitude.yaw`` | -180 .. 180 deg |
    | heading | ``UAV.heading`` | 0 .. 360 deg |
    | battery | ``Battery.level`` | 0 .. 100 % |
    | distance | ``RangeFinder.distance`` | 0 .. 50 m |

    A key the vehicle does not report (Contract 1: absent, not zero) is encoded as the fill value 0 with
    presence 0, so the observation never holds NaN. ``observation_keys="model"`` takes every key the model's
    constraints read (``describe()["observations"]``); a list of keys or a name -> key map picks others;
    ``key_ranges`` overrides ranges (``config.KEY_RANGES``). The flight data of a frame is the last sample of
    the action window. An incorrect action leaves the frames unchanged.

    ## Rewards

    Eq. 1 of the paper: ``1 + m`` for a correct action, where ``m`` is the number of *distinct* constraints
    that failed in at least one sample of the action window (a constraint failing in five samples counts once;
    every failing sample is still reported in ``info["results"]``); ``-1`` for an incorrect one. A constraint
    that cannot be evaluated because a key is missing is *undefined*, reported in ``info["undefined"]`` and not
    rewarded.

    ## Starting State

    The model's initial state, with the vehicle at home and disarmed (the embedded simulator and SITL are
    reset; another vehicle must be disarmed on the ground).

    ## Episode End

    1. Termination: the abstract state is a final state of the machine (``"goal"``).
    2. Termination: the vehicle reports a crash or a failsafe (``"crash"``).
    3. Truncation: ``max_episode_steps`` steps were taken (``"truncated"``).
    4. Truncation: the vehicle stopped answering (``"link_lost"``, ``info["abort_reason"]`` says why); the
       next ``reset`` starts the embedded simulator again. It is a truncation because the lost link is the test
       bench's, not the system under test's, so learning bootstraps through it.

    ``info["episode_outcome"]`` is set at the end of an episode.

    ## One step

    An incorrect action sends nothing to the vehicle. A correct one executes the event's stereotype (the flight
    event, e.g. ``IncreaseAltitude``) through ``uav_commands`` for one action window of ``window`` vehicle
    seconds, sampled every ``sample_period`` vehicle seconds. The next abstract state is the transition's
    target; where the machine offers several targets or guards, the model handler resolves the target from the
    last sample (``gateway.resolve``), never at random; with no guard true the state stays. The window's
    samples start once the event's command was accepted (``uav_commands``: one every ``sample_period`` from
    then on) and are evaluated against the constraints of the next state in one gateway call. A state the step
    enters may need time to settle: the model's settle file (``<model>.settle.json``, :mod:`aitester.settle`)
    says how long; a sample taken within that many vehicle seconds of the acceptance counts only the failures
    of constraints that name no state (docs/INTERFACES.md "Samples and windows").

    ## Info

    ``state``, ``next_state``, ``event``, ``correct``, ``failed`` and ``undefined`` (sorted constraint ids),
    ``outcome`` (the action's outcome name: ``DONE``, ``TIMED_OUT``, ``REFUSED``, or ``incorrect``),
    ``message``, ``t_vehicle`` (vehicle seconds at the end of the step), ``samples``, ``sample_times`` (the
    vehicle seconds of each sample, or None when the vehicle link does not stamp them), ``t_accepted`` (vehicle
    seconds when the command was accepted or refused), ``settle`` (vehicle seconds the entered state settled
    for), ``results`` (one :class:`SampleVerdict` per sample: its failed and undefined ids, after settling),
    ``statustexts`` (``(vehicle s, severity, text)`` of each STATUSTEXT the autopilot sent during the step),
    ``action_mask`` and, at the end of an episode, ``episode_outcome``.

    ## Arguments

    :param model: the system under test's ``.uml`` file.
    :param constraints: its ``.ocl`` file, or a sequence of them (evaluated together).
    :param vehicle: ``"embedded"`` (default; the environment starts, resets and stops the embedded simulator),
        ``"sitl"`` (ArduPilot SITL from ``$ARDUPILOT_SITL``), a DroneKit connection string, or a
        :class:`~aitester.vehicle_link.VehicleLink` object.
    :param seed: seed of the first reset when ``reset`` gets none, and of the simulator started here.
    :param faults: embedded-simulator faults to switch on (``uav-sim/README.md``).
    :param window: vehicle seconds an action lasts (DESIGN.md: 3 s).
    :param sample_period: vehicle seconds between two samples (DESIGN.md: 0.5 s).
    :param max_episode_steps: step limit (DESIGN.md: 60); reaching it is a truncation.
    :param observation_keys: None for the paper's tuple, ``"model"``, a list of keys or a name -> key map.
    :param history: frames in one observation.
    :param gateway: an open model gateway (anything with ``describe``, ``evaluate_batch``, ``resolve``); None
        starts :class:`aitester.gateway.ModelGateway` on ``model`` and ``constraints`` and closes it with the
        environment.
    :param key_ranges: ranges overriding ``config.KEY_RANGES``.
    :param instance: embedded-simulator or SITL instance (port ``5760 + 10 * instance``); None picks a free one.
    :param speedup: ArduPilot SITL's ``--speedup`` (vehicle ``"sitl"`` only); None for its default.
    :param airframe: ``"copter"`` (ArduCopter, default) or ``"plane"`` (ArduPlane), of the vehicle started here.
    :param unflown_events: ``"error"`` (default): every model event must be a flight event the vehicle flies;
        ``"mask"``: events it does not fly are never allowed (a model of one airframe flown on another).
    """

    metadata = {"render_modes": []}

    def __init__(self, model: str | Path | None = None,
                 constraints: str | Path | Sequence[str | Path] | None = None, *,
                 vehicle: str | VehicleLink = "embedded", seed: int | None = None, faults: Sequence[str] = (),
                 window: float = 3.0, sample_period: float = 0.5, max_episode_steps: int = 60,
                 observation_keys: Sequence[str] | Mapping[str, str] | str | None = None, history: int = 1,
                 gateway: Any = None, key_ranges: Mapping[str, tuple[float, float]] | None = None,
                 instance: int | None = None, speedup: float | None = None, airframe: str = "copter",
                 unflown_events: str = "error"):
        if unflown_events not in ("error", "mask"):
            raise ValueError(f"unflown_events must be 'error' or 'mask', got {unflown_events!r}")
        self._unflown_policy = unflown_events
        if window <= 0 or sample_period <= 0 or sample_period > window:
            raise ValueError(f"need 0 < sample_period <= window, got sample_period={sample_period}, window={window}")
        if max_episode_steps < 1 or history < 1:
            raise ValueError(f"max_episode_steps and history must be >= 1, got {max_episode_steps}, {history}")
        self.window = float(window)
        self.sample_period = float(sample_period)
        self.max_episode_steps = int(max_episode_steps)
        self.history = int(history)
        self.faults = tuple(faults)
        self._initial_seed = seed
        self._seeded = False

        self._owns_gateway = gateway is None
        if gateway is None:
            files = constraint_files(constraints)
            if model is None or not files:
                raise ValueError("UASTestEnv needs model and constraints files, or an open gateway")
            from aitester.gateway import ModelGateway
            gateway = ModelGateway(model=str(model), constraints=gateway_constraints(files))
        self.gateway = gateway
        self._link: VehicleLink | None = None
        try:
            self.model_info: dict = gateway.describe()
            self._build_machine(self.model_info, model)
            self._build_observation(observation_keys, key_ranges)
            if isinstance(vehicle, str):
                self._link = DroneKitLink(vehicle, seed=0 if seed is None else seed, faults=self.faults,
                                          sample_period=self.sample_period, instance=instance, speedup=speedup,
                                          airframe=airframe)
            else:
                self._link = vehicle
            self._bind_events(model)
        except BaseException:
            self.close()
            raise

        self.action_space = spaces.Discrete(len(self.event_names))
        self.observation_space = spaces.Box(0.0, 1.0, (self.history * self._frame_size,), np.float32)

        self._state = self.initial_state
        self._frames: list[np.ndarray] = []
        self._steps = 0
        self._t_vehicle = 0.0
        self._needs_reset = True

    # -- construction from describe() ---------------------------------------------------------------------

    def _build_machine(self, info: dict, model: Any) -> None:
        where = f"{model or info.get('model_file', '?')}"
        states = info.get("states") or []
        events = info.get("events") or []
        if not states or not events:
            raise ValueError(f"{where}: the flight state machine has {len(states)} states and {len(events)} "
                             f"events; the environment needs at least one of each")
        self.state_names: list[str] = [s["name"] for s in states]
        self.event_names: list[str] = [e["name"] for e in events]
        initial = [s["name"] for s in states if s.get("initial")]
        if len(initial) != 1:
            raise ValueError(f"{where}: the flattened state machine must have exactly one initial state, "
                             f"has {initial or 'none'}")
        self.initial_state: str = initial[0]
        self.final_states: frozenset[str] = frozenset(s["name"] for s in states if s.get("final"))
        self._state_index = {name: i for i, name in enumerate(self.state_names)}
        self._event_stereotypes = {e["name"]: list(e.get("stereotypes") or []) for e in events}
        self._transitions: dict[tuple[str, str], list[dict]] = {}
        for t in info.get("transitions") or []:
            for end in ("source", "target"):
                if t[end] not in self._state_index:
                    raise ValueError(f"{where}: transition {t['source']} --{t['event']}--> {t['target']} names "
                                     f"unknown {end} state {t[end]!r}")
            if t["event"] not in self._event_stereotypes:
                raise ValueError(f"{where}: transition {t['source']} --{t['event']}--> {t['target']} names "
                                 f"unknown event {t['event']!r}")
            self._transitions.setdefault((t["source"], t["event"]), []).append(t)
        self._masks = {
            state: np.array([(state, e) in self._transitions for e in self.event_names], dtype=np.int8)
            for state in self.state_names
        }
        self._state_info = {s["name"]: s for s in states}
        self._settle = load_settle_times(info.get("model_file") or model, states)
        self._state_invariants = frozenset(c["id"] for c in info.get("constraints") or [] if c.get("states"))
        """Constraints that name a state: they wait while the state a step entered settles."""

    def _build_observation(self, keys: Any, key_ranges: Mapping[str, tuple[float, float]] | None) -> None:
        if keys is None:
            chosen = list(PAPER_OBSERVATION.values())
        elif keys == "model":
            chosen = sorted({o["key"] for o in self.model_info.get("observations") or []})
        elif isinstance(keys, Mapping):
            chosen = list(keys.values())
        else:
            chosen = list(keys)
        ranges = {**KEY_RANGES, **(key_ranges or {})}
        missing = [k for k in chosen if k not in ranges]
        if missing:
            raise ValueError(f"observation keys {missing} have no range to scale from: pass key_ranges "
                             f"(known: {sorted(ranges)})")
        bad = [k for k in chosen if not ranges[k][1] > ranges[k][0]]
        if bad:
            raise ValueError(f"observation keys {bad} have empty ranges {[ranges[k] for k in bad]}")
        self.observation_keys: list[str] = chosen
        self._low = np.array([ranges[k][0] for k in chosen], dtype=np.float64)
        self._span = np.array([ranges[k][1] - ranges[k][0] for k in chosen], dtype=np.float64)
        self._frame_size = len(self.state_names) + 2 * len(chosen)

    def _bind_events(self, model: Any) -> None:
        """Map each model event to the flight event the vehicle executes: its first stereotype the vehicle
        implements."""
        implemented = self._link.events
        self._flight_event: dict[str, str] = {}
        unbound = []
        for name, stereotypes in self._event_stereotypes.items():
            chosen = next((s for s in stereotypes if s in implemented), None)
            if chosen is None:
                unbound.append(f"{name} {stereotypes}")
            else:
                self._flight_event[name] = chosen
        self.unflown_events = tuple(name for name in self._event_stereotypes if name not in self._flight_event)
        """Model events the vehicle does not fly (with ``unflown_events="mask"``; never allowed)."""
        if unbound and self._unflown_policy == "error":
            raise ValueError(f"{model or self.model_info.get('model_file', '?')}: events with no flight-event "
                             f"stereotype that {self._link.description} implements: {', '.join(unbound)} "
                             f"(it implements {sorted(implemented)})")
        for name in self.unflown_events:
            column = self.event_names.index(name)
            for mask in self._masks.values():
                mask[column] = 0
        if unbound:
            log.warning("%s does not fly %s: never allowed", self._link.description, ", ".join(unbound))

    # -- observation ----------------------------------------------------------------------------------------

    def _frame(self, state: str, sample: Mapping[str, float]) -> np.ndarray:
        frame = np.zeros(self._frame_size, dtype=np.float32)
        frame[self._state_index[state]] = 1.0
        n, k = len(self.state_names), len(self.observation_keys)
        values = np.zeros(k)
        present = np.zeros(k)
        for i, key in enumerate(self.observation_keys):
            v = sample.get(key)
            if v is not None and np.isfinite(v):
                values[i] = v
                present[i] = 1.0
        scaled = np.clip((values - self._low) / self._span, 0.0, 1.0) * present
        frame[n:n + k] = scaled
        frame[n + k:] = present
        return frame

    def _observation(self) -> np.ndarray:
        return np.concatenate(self._frames).astype(np.float32)

    def action_mask(self, state: str | None = None) -> np.ndarray:
        """int8 per action, 1 where the event has a transition from ``state`` (default: the current state)."""
        return self._masks[self._state if state is None else state].copy()

    @property
    def state(self) -> str:
        """The current abstract (flattened) state."""
        return self._state

    def _next_state(self, state: str, event: str, sample: Mapping[str, float]) -> str:
        candidates = self._transitions[(state, event)]
        if len(candidates) == 1 and not candidates[0].get("guard"):
            return candidates[0]["target"]
        target = self.gateway.resolve(state, event, dict(sample))
        if target is None:
            return state
        if target not in self._state_index:
            raise ValueError(f"gateway resolved {state} --{event}--> to unknown state {target!r}")
        return target

    # -- Gymnasium API ----------------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is None and not self._seeded:
            seed = self._initial_seed  # the constructor's seed makes the first reset reproducible too
        self._seeded = True
        super().reset(seed=seed)
        vehicle_seed = int(self.np_random.integers(0, 2**31 - 1))
        sample, t_vehicle = self._link.reset(vehicle_seed)
        self._state = self.initial_state
        self._steps = 0
        self._t_vehicle = float(t_vehicle)
        self._frames = [self._frame(self._state, sample)] * self.history
        self._needs_reset = False
        info = {"state": self._state, "t_vehicle": self._t_vehicle, "action_mask": self.action_mask(),
                "vehicle_seed": vehicle_seed, "samples": [sample]}
        return self._observation(), info

    def step(self, action):
        if self._needs_reset:
            raise RuntimeError("step() called before reset() or after the episode ended")
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        a = int(action)
        event = self.event_names[a]
        state = self._state
        self._steps += 1
        info: dict[str, Any] = {"state": state, "event": event, "samples": [], "sample_times": [], "results": [],
                                "failed": (), "undefined": (), "message": "", "statustexts": []}
        terminated = False
        truncated = False
        episode_outcome = None

        if (state, event) not in self._transitions:
            reward = -1.0
            info.update(correct=False, next_state=state, outcome="incorrect")
        else:
            try:
                result = self._link.execute(self._flight_event[event], self.window)
            except link_lost_errors() as e:
                reason = f"vehicle {self._link.description} stopped answering during {event}: {e}"
                log.warning("%s; episode aborted", reason)
                info.update(correct=True, next_state=state, outcome="LINK_LOST", abort_reason=reason,
                            t_vehicle=self._t_vehicle, episode_outcome="link_lost",
                            action_mask=self.action_mask())
                self._needs_reset = True
                return self._observation(), 0.0, False, True, info
            samples = [dict(s) for s in result.samples]
            # Vehicle seconds of each sample; a vehicle link that does not stamp its samples gives None.
            times = getattr(result, "sample_times", None)
            sample_times = [float(t) for t in times] if times is not None and len(times) == len(samples) else None
            last = samples[-1] if samples else {}
            next_state = self._next_state(state, event, last)
            t_accepted = float(getattr(result, "t_accepted", result.t_start))
            settle = self._settle.entering(self._state_info[state], self._state_info[next_state])
            taken = sample_times or [t_accepted + (i + 1) * self.sample_period for i in range(len(samples))]
            results = [self._verdict(r, settling=t - t_accepted < settle - 1e-9)
                       for r, t in zip(self.gateway.evaluate_batch(next_state, samples) if samples else [], taken)]
            failed = sorted({c for r in results for c in r.failed})
            undefined = sorted({c for r in results for c in r.undefined} - set(failed))
            reward = 1.0 + len(failed)
            self._state = next_state
            self._t_vehicle = float(result.t_end)
            if samples:
                self._frames = self._frames[1:] + [self._frame(next_state, last)]
            else:
                self._frames = self._frames[1:] + [self._frame(next_state, {})]
            info.update(correct=True, next_state=next_state, outcome=_outcome_name(result.outcome),
                        message=str(getattr(result, "message", "")), samples=samples,
                        sample_times=sample_times, t_accepted=t_accepted, settle=settle, results=results,
                        statustexts=list(getattr(result, "statustexts", [])),
                        failed=tuple(failed), undefined=tuple(undefined))
            if next_state in self.final_states:
                terminated, episode_outcome = True, "goal"
            elif getattr(result, "crashed", False) or getattr(result, "failsafe", False):
                terminated, episode_outcome = True, "crash"

        if not terminated and self._steps >= self.max_episode_steps:
            truncated, episode_outcome = True, "truncated"
        info["t_vehicle"] = self._t_vehicle
        info["action_mask"] = self.action_mask()
        if episode_outcome is not None:
            info["episode_outcome"] = episode_outcome
            self._needs_reset = True
        return self._observation(), reward, terminated, truncated, info

    def _verdict(self, result: Any, settling: bool) -> SampleVerdict:
        """A sample's verdict; while the entered state settles, without the constraints that name a state."""
        if not settling:
            return SampleVerdict(tuple(result.failed), tuple(result.undefined), dict(result.margins))
        return SampleVerdict(tuple(c for c in result.failed if c not in self._state_invariants),
                             tuple(c for c in result.undefined if c not in self._state_invariants),
                             {c: m for c, m in result.margins.items() if c not in self._state_invariants})

    def describe_config(self) -> dict:
        """The environment's settings as the run configuration records them."""
        return {"window": self.window, "sample_period": self.sample_period,
                "max_episode_steps": self.max_episode_steps, "history": self.history,
                "observation_keys": list(self.observation_keys), "faults": list(self.faults),
                "vehicle": getattr(self._link, "description", "?"),
                "settle": {"file": str(self._settle.source) if self._settle.source else None,
                           "seconds": dict(self._settle.seconds)},
                "flight_events": dict(self._flight_event)}

    def close(self) -> None:
        link, self._link = self._link, None
        try:
            if link is not None:
                link.close()
        finally:
            if self._owns_gateway and getattr(self, "gateway", None) is not None:
                gateway, self.gateway = self.gateway, None
                gateway.close()
        super().close()


def _outcome_name(outcome: Any) -> str:
    return getattr(outcome, "name", str(outcome))
