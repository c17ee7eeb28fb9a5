"""Settle times: how long after a transition the entered state's invariants start to apply.

A vehicle does not enter a state at the instant its command is accepted: a climb accelerates to its rate, a turn
overshoots its yaw rate, a position hold brakes the motion it inherits. The model says how long each state takes
to settle, in a sidecar of the model file, ``<model>.settle.json`` next to ``<model>.uml`` (for example
``shared-models/ArduCopter/ArduCopter.settle.json``)::

    {"settle": {"Climb": {"seconds": 1.0, "why": "GUIDED accelerates to the 1 m/s climb at WPNAV_ACCEL_Z"},
                "PositionHold": {"seconds": 2.0, "why": "..."}}}

A key names a state of the model's machine as ``describe()`` gives it: an element of a flattened state's ``path``
or one of its ``stereotypes`` (``Climb`` settles ``Climb_FlyingStraight`` and ``Climb_TurningLeft``). ``why`` is
required: a settle time is a modelling decision and says what it rests on. Without the sidecar no state settles.

The semantics (docs/INTERFACES.md "Samples and windows"): a step that enters a flattened state from another one
settles for the largest settle time among the parts of the target's path and stereotypes that the source state
does not have (``Climb_FlyingStraight`` -> ``Climb_TurningLeft`` enters ``TurningLeft`` only; a self-transition
enters nothing). A sample taken less than that many vehicle seconds after the command was accepted is judged
only by the constraints that name no state; from then on by all of the target's constraints.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

SETTLE_SUFFIX = ".settle.json"


class SettleFileError(ValueError):
    """A settle file that cannot be used; the message is ``<file:line:col>: message [element]``."""


@dataclass(frozen=True)
class SettleTimes:
    """The settle time (vehicle seconds) of each named state of one model."""

    seconds: Mapping[str, float] = field(default_factory=dict)
    source: Path | None = None
    """The settle file read, None when the model has none."""

    def entering(self, source: Mapping[str, Any], target: Mapping[str, Any]) -> float:
        """Vehicle seconds the step from ``source`` to ``target`` (``describe()`` states) settles for."""
        before = set(_names(source))
        entered = [name for name in _names(target) if name not in before]
        return max((self.seconds.get(name, 0.0) for name in entered), default=0.0)


def _names(state: Mapping[str, Any]) -> Iterable[str]:
    return [*(state.get("path") or [state["name"]]), *(state.get("stereotypes") or [])]


def settle_file(model_file: str | Path) -> Path:
    """Where the settle times of ``model_file`` are: ``<model>.settle.json`` beside it."""
    path = Path(model_file)
    return path.with_name(path.stem + SETTLE_SUFFIX)


def load_settle_times(model_file: str | Path | None, states: Iterable[Mapping[str, Any]]) -> SettleTimes:
    """The settle times of the model ``model_file`` whose flattened ``states`` are ``describe()["states"]``;
    none if it has no settle file. :class:`SettleFileError` names the file, line, column and element of a
    malformed file, a key that names no state of the machine, or an entry without a finite ``seconds`` >= 0 and
    a ``why``."""
    if model_file is None:
        return SettleTimes()
    path = settle_file(model_file)
    if not path.is_file():
        return SettleTimes()
    text = path.read_text(encoding="utf-8")
    try:
        document = json.loads(text)
    except json.JSONDecodeError as e:
        raise SettleFileError(f"<{path}:{e.lineno}:{e.colno}>: {e.msg}") from None
    entries = document.get("settle") if isinstance(document, dict) else None
    if not isinstance(entries, dict):
        raise SettleFileError(f"<{path}:1:1>: expected an object with a \"settle\" object of state -> "
                              f"{{\"seconds\": s, \"why\": text}} [settle]")
    known = {name for state in states for name in _names(state)}
    seconds: dict[str, float] = {}
    for name, entry in entries.items():
        where = _position(path, text, name)
        if name not in known:
            raise SettleFileError(f"{where}: no state of the machine is named {name!r} (states and stereotypes: "
                                  f"{', '.join(sorted(known))}) [{name}]")
        value = entry.get("seconds") if isinstance(entry, dict) else None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise SettleFileError(f"{where}: \"seconds\" must be a number of vehicle seconds >= 0, got "
                                  f"{value!r} [{name}]")
        if not isinstance(entry.get("why"), str) or not entry["why"].strip():
            raise SettleFileError(f"{where}: \"why\" must say what the settle time rests on [{name}]")
        seconds[name] = float(value)
    return SettleTimes(seconds, path)


def _position(path: Path, text: str, key: str) -> str:
    """``<file:line:col>`` of the first occurrence of the JSON key ``key``."""
    offset = text.find(json.dumps(key) + ":")
    if offset < 0:
        offset = max(text.find(json.dumps(key)), 0)
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    return f"<{path}:{line}:{column}>"
