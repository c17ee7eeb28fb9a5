"""Fly a scripted sequence of model events and write the flight log that ``model-handler.jar eval-log --log``
reads, so that a modeller can try constraints on a real flight (``aitester fly``).

The events go through :class:`aitester.env.UASTestEnv`, as AITester's own would: each is an event of the model's
state machine, must be allowed in the state the machine is in, and is flown as the flight event its stereotype
names. Every sample of every action window becomes one CSV row: ``state`` (the flattened state the sample is
evaluated in, the target of the event, as the environment evaluates it), ``time`` (vehicle seconds), then the
flight-data keys (Contract 1) in name order, a key the vehicle did not report left empty.
"""

from __future__ import annotations

import contextlib
import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence, TextIO

from uav_commands.flightlog import record_tlog

from aitester.env import UASTestEnv

STATE_COLUMN = "state"
TIME_COLUMN = "time"


@dataclass(frozen=True)
class FlownStep:
    """One scripted event as flown."""

    event: str
    state: str
    next_state: str
    outcome: str
    samples: int
    failed: tuple[str, ...]
    undefined: tuple[str, ...]
    t_vehicle: float


@dataclass(frozen=True)
class FlightLog:
    """The CSV written and what each event did; ``ended`` is the episode outcome if the flight ended early
    (``crash``, ``link_lost``) or at the goal (``goal``), else None."""

    path: Path
    steps: tuple[FlownStep, ...]
    rows: int
    ended: str | None


class ScriptError(ValueError):
    """The event script does not fit the model: an unknown event, or one the state machine does not allow."""


def parse_events(text: str) -> list[str]:
    """``"armUAV,takeoff, landUAV"`` -> the event names, in order."""
    events = [e.strip() for e in text.split(",") if e.strip()]
    if not events:
        raise ScriptError("--events: no event given")
    return events


def _check_script(env: UASTestEnv, events: Sequence[str]) -> None:
    unknown = [e for e in events if e not in env.event_names]
    if unknown:
        what = "is not an event" if len(unknown) == 1 else "are not events"
        raise ScriptError(f"--events: {', '.join(unknown)} {what} of the model; its events are "
                          f"{', '.join(sorted(env.event_names))}")
    unflown = [e for e in events if e in env.unflown_events]
    if unflown:
        raise ScriptError(f"--events: the vehicle does not fly {', '.join(unflown)} (no flight event of theirs "
                          f"is one of its verbs)")


def fly_script(env: UASTestEnv, events: Sequence[str], out: Path | str, *, seed: int,
               printer: Callable[[str], None] | None = print, tlog: Path | str | None = None) -> FlightLog:
    """Reset ``env`` with ``seed``, fly ``events`` in order and write every sample to ``out`` (CSV, the
    ``eval-log`` format). Stops early when the episode ends (goal, crash, lost link). With ``tlog``, every
    MAVLink message received from the reset on is also written there as a MAVProxy-style telemetry log
    (:func:`uav_commands.flightlog.record_tlog`), for ``aitester eval-log --log``.

    :raises ScriptError: an event unknown to the model (checked before anything is flown), or one not allowed
        in the state the machine has reached (the message names the event's position, the state and the events
        allowed there; the flight stops there and no CSV is written).
    """
    _check_script(env, events)
    out = Path(out)
    _, info = env.reset(seed=seed)
    with _recording(env, tlog):
        rows, flown, ended = _fly(env, events, printer)
    with out.open("w", newline="", encoding="utf-8") as f:
        write_log(f, rows)
    return FlightLog(out, tuple(flown), len(rows), ended)


def _recording(env: UASTestEnv, tlog: Path | str | None) -> contextlib.AbstractContextManager:
    """Record the telemetry of ``env``'s vehicle into ``tlog`` (nothing when None). Started after the reset,
    which reconnects to ArduPilot SITL."""
    if tlog is None:
        return contextlib.nullcontext()
    vehicle = getattr(env._link, "_vehicle", None)  # the UastVehicle of a DroneKitLink
    if vehicle is None:
        raise ScriptError(f"--tlog needs a DroneKit vehicle; the environment flies {type(env._link).__name__}")
    return record_tlog(vehicle, tlog)


def _fly(env: UASTestEnv, events: Sequence[str], printer: Callable[[str], None] | None):
    """Fly ``events`` in order: the CSV rows, the steps flown and the episode outcome if it ended."""
    rows: list[tuple[str, float | None, dict[str, float]]] = []
    flown: list[FlownStep] = []
    ended = None
    for position, event in enumerate(events, start=1):
        state = env.state
        allowed = [env.event_names[i] for i, ok in enumerate(env.action_mask()) if ok]
        if event not in allowed:
            raise ScriptError(f"--events: event {position} ({event}) is not allowed in state {state}; "
                              f"allowed there: {', '.join(allowed) or 'none'}")
        _, _, terminated, truncated, info = env.step(env.event_names.index(event))
        times = info.get("sample_times") or [None] * len(info["samples"])
        rows += [(info["next_state"], t, sample) for t, sample in zip(times, info["samples"])]
        step = FlownStep(event, state, info["next_state"], info["outcome"], len(info["samples"]),
                         tuple(info["failed"]), tuple(info["undefined"]), float(info["t_vehicle"]))
        flown.append(step)
        if printer is not None:
            printer(f"{position:3d} {event:<18} {state} -> {step.next_state}: {step.outcome}, {step.samples} "
                    f"samples, t={step.t_vehicle:.1f} s, violated {';'.join(step.failed) or '-'}")
        if terminated or truncated:
            ended = info.get("episode_outcome")
            if position < len(events) and printer is not None:
                printer(f"the flight ended ({ended}) after event {position}; {len(events) - position} not flown")
            break
    return rows, flown, ended


def write_log(f: TextIO, rows: Sequence[tuple[str, float | None, dict[str, float]]]) -> None:
    """Write ``(state, vehicle time, sample)`` rows as the ``eval-log`` CSV. Its reader splits on commas
    without quoting, so a state name holding a comma cannot be written."""
    for state, _, _ in rows:
        if "," in state:
            raise ValueError(f"state {state!r} holds a comma, which the eval-log CSV cannot carry")
    keys = sorted({k for _, _, sample in rows for k in sample})
    writer = csv.writer(f, lineterminator="\n")
    writer.writerow([STATE_COLUMN, TIME_COLUMN, *keys])
    for state, t, sample in rows:
        writer.writerow([state, "" if t is None else repr(float(t)),
                         *(_cell(sample.get(k)) for k in keys)])


def _cell(value: float | None) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return repr(float(value))
