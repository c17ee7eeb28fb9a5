"""A deterministic toy system under test for the environment's and agents' unit tests: a fake model gateway
(describe / evaluate_batch / resolve, Python stand-ins for the OCL constraints) and a fake vehicle with
one-dimensional altitude physics. End-to-end tests use the real gateway and the embedded simulator instead.

The toy machine (Done is final)::

    Idle --arm--> Ready --takeoff--> Low --climb--> High --climb--> High
    High --descend--> Low    [altitude >= 5]        High --descend--> Landed [altitude < 5]
    Low, High --land--> Landed --disarm--> Done

Constraints: C1 (High) altitude <= 12; C2 (Low) battery > 96; C3 (Low) rangefinder distance > 0 (the fake
vehicle has no rangefinder: always undefined). Climbing above 25 m crashes the vehicle.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

STATES = ["Idle", "Ready", "Low", "High", "Landed", "Done"]
EVENTS = [("arm", "Arm"), ("takeoff", "Takeoff"), ("climb", "IncreaseAltitude"),
          ("descend", "DecreaseAltitude"), ("land", "Land"), ("disarm", "Disarm")]
TRANSITIONS = [
    ("Idle", "arm", "Ready", None), ("Ready", "takeoff", "Low", None), ("Low", "climb", "High", None),
    ("High", "climb", "High", None), ("High", "descend", "Low", "altitude >= 5"),
    ("High", "descend", "Landed", "altitude < 5"), ("Low", "land", "Landed", None),
    ("High", "land", "Landed", None), ("Landed", "disarm", "Done", None),
]
ALT = "LocationGlobalRelative.altitude_AGL"
BATTERY = "Battery.level"
DISTANCE = "RangeFinder.distance"


def describe() -> dict:
    return {
        "model": "Toy", "model_file": "toy.uml", "constraints_file": "toy.ocl",
        "states": [{"name": s, "path": [s], "stereotypes": [s], "initial": s == "Idle", "final": s == "Done"}
                   for s in STATES],
        "events": [{"name": n, "stereotypes": [st], "operation": n} for n, st in EVENTS],
        "transitions": [{"source": s, "event": e, "target": t, "guard": g} for s, e, t, g in TRANSITIONS],
        "observations": [{"key": k, "class": "Toy", "property": k.split(".")[1], "type": "Real"}
                         for k in (ALT, BATTERY, DISTANCE)],
        "constraints": [{"id": "C1", "states": ["High"], "text": "altitude <= 12", "keys": [ALT]},
                        {"id": "C2", "states": ["Low"], "text": "battery > 96", "keys": [BATTERY]},
                        {"id": "C3", "states": ["Low"], "text": "distance > 0", "keys": [DISTANCE]}],
    }


@dataclass(frozen=True)
class Result:
    failed: tuple[str, ...]
    undefined: tuple[str, ...]
    micros: float = 1.0
    margins: dict = field(default_factory=dict)


class FakeGateway:
    """Evaluates the toy constraints in Python."""

    def __init__(self):
        self.calls = 0
        self.closed = False

    def describe(self) -> dict:
        return describe()

    def evaluate(self, state: str, sample: dict) -> Result:
        failed, undefined = [], []
        if state == "High" and not sample[ALT] <= 12:
            failed.append("C1")
        if state == "Low":
            if not sample[BATTERY] > 96:
                failed.append("C2")
            if DISTANCE not in sample:
                undefined.append("C3")
        return Result(tuple(failed), tuple(undefined))

    def evaluate_batch(self, state: str, samples: list[dict]) -> list[Result]:
        self.calls += 1
        return [self.evaluate(state, s) for s in samples]

    def resolve(self, state: str, event: str, sample: dict) -> str | None:
        self.calls += 1
        for s, e, t, guard in TRANSITIONS:
            if (s, e) == (state, event) and eval(guard, {}, {"altitude": sample[ALT]}):  # toy guards only
                return t
        return None

    def close(self):
        self.closed = True


class Outcome(enum.Enum):
    DONE = 0
    REFUSED = 2


@dataclass
class ActionResult:
    outcome: Outcome
    message: str
    samples: list[dict] = field(default_factory=list)
    t_start: float = 0.0
    t_end: float = 0.0
    mode: str = ""
    armed: bool = False
    crashed: bool = False
    failsafe: bool = False
    sample_times: list[float] = field(default_factory=list)
    """vehicle seconds of each sample (uav_commands.ActionResult)."""


class FakeVehicle:
    """Altitude moves linearly over the action window; seeded sensor noise; a vehicle-time clock.
    ``lose_link_after=k`` makes the k-th execute raise ConnectionError (a vehicle that stops answering)."""

    events = frozenset(st for _, st in EVENTS)
    description = "fake vehicle"

    def __init__(self, period: float = 0.5, lose_link_after: int | None = None):
        self.period = period
        self.executed: list[str] = []
        self.lose_link_after = lose_link_after
        self.resets = 0
        self.closed = False

    def _sample(self, altitude: float) -> dict:
        noise = self.rng.normal(0, 0.01)
        return {ALT: altitude + noise, BATTERY: self.battery, "UAV.airspeed": abs(noise)}

    def reset(self, seed: int):
        self.resets += 1
        self.rng = np.random.default_rng(seed)
        self.altitude = 0.0
        self.battery = 100.0
        self.t = 0.0
        return self._sample(0.0), self.t

    def execute(self, event: str, window: float) -> ActionResult:
        self.executed.append(event)
        if self.lose_link_after is not None and len(self.executed) >= self.lose_link_after:
            self.lose_link_after = None
            raise ConnectionError("no HEARTBEAT for 3 s")
        start = self.altitude
        end = {"Takeoff": 5.0, "IncreaseAltitude": start + 5.0, "DecreaseAltitude": max(start - 5.0, 0.0),
               "Land": 0.0}.get(event, start)
        self.battery -= 1.0
        n = int(round(window / self.period))
        samples = [self._sample(start + (end - start) * (i + 1) / n) for i in range(n)]
        t0 = self.t
        self.t += window
        self.altitude = end
        return ActionResult(Outcome.DONE, "ACCEPTED", samples, t0, self.t, crashed=end > 25.0,
                            sample_times=[t0 + (i + 1) * self.period for i in range(n)])

    def close(self):
        self.closed = True


def make_toy_env(**kwargs):
    from aitester.env import UASTestEnv

    gateway = kwargs.pop("gateway", None) or FakeGateway()
    vehicle = kwargs.pop("vehicle", None) or FakeVehicle()
    return UASTestEnv(gateway=gateway, vehicle=vehicle, **kwargs)
