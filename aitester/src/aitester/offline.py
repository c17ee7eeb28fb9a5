"""The offline oracle: a recorded flight (``.tlog``, ``.bin`` or an ``eval-log`` CSV) checked against a model's
constraints by ``model-handler.jar eval-log`` (``aitester eval-log``).

A ``.tlog`` or ``.bin`` is sampled by the live observer's mapping (:func:`uav_commands.flightlog.read_samples`,
one sample per 0.5 vehicle seconds), each sample's abstract state is inferred from the log by :data:`RULES`
against the model's flattened states (``describe()``), and the samples become the CSV ``eval-log`` reads
(:func:`aitester.fly.write_log`). A sample whose state the rules cannot infer is reported with the reason and left
out of the CSV, never guessed.

The rules name states by the stereotypes of the UAV behavioural profile, so they apply to any model that applies
it: the flattened state whose stereotypes are exactly the inferred ones (``Climb`` + ``TurningLeft`` ->
``Climb_TurningLeft``; a phase with one state, such as ``PositionHold``, takes no direction).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from uav_commands.flightlog import DATAFLASH_SUFFIXES, TLOG_SUFFIXES, FlightLogError, LogSample, read_samples

from aitester.fly import write_log
from aitester.gateway import DEFAULT_JAR, JAR_ENV, QUICK_START_JVM_ARGS, ModelGateway

ALTITUDE = "LocationGlobalRelative.altitude_AGL"
CLIMB = "Barometer.climb_rate"
YAW_RATE = "Attitude.yaw_rate"
AIRBORNE_ALTITUDE = 0.5
"""m above home over which an armed vehicle has left the ground."""
CLIMB_RATE_MIN = 0.3
"""m/s of climb (or descent) over which the vehicle climbs (descends); below it, it holds its altitude (the
command layer's ALT_HOLD completion uses the same 0.3 m/s)."""
TURN_RATE_MIN = 10.0
"""deg/s of heading change over which the vehicle turns (TurnLeft/TurnRight fly 30 deg/s)."""
PHASE_OF_MODE = {
    "LAND": "Landing", "RTL": "Landing", "SMART_RTL": "Landing", "QLAND": "Landing", "QRTL": "Landing",
    "POSHOLD": "PositionHold", "LOITER": "Loitering", "CIRCLE": "Loitering", "QLOITER": "Loitering",
    "ALT_HOLD": "AltitudeHold", "QHOVER": "AltitudeHold", "DRIFT": "Drifting", "FLIP": "Flipping",
    "TAKEOFF": "TakeOff", "CRUISE": "Cruise",
}
"""Flight modes (ArduCopter's and ArduPlane's names) that are one phase of the behavioural profile."""
VERTICAL_MODES = frozenset({"GUIDED", "AUTO", "STABILIZE", "ACRO", "SPORT", "FBWA", "FBWB", "MANUAL"})
"""Modes whose phase follows the vertical motion: take-off, climb or descent."""
STRAIGHT_MODES = frozenset({"CIRCLE"})
"""Modes that fly straight whatever the heading does: CIRCLE's yaw is the circling (the FlyCircle event's
target is the straight-flying loiter)."""
DIRECTIONS = ("FlyingStraight", "TurningLeft", "TurningRight")
RULES = (
    ("armed unknown (no HEARTBEAT / MODE and ARM yet)", "not inferred"),
    ("disarmed, not yet airborne in this boot", "«Disarmed», else the initial state"),
    ("disarmed after having been airborne in this boot", "the final state"),
    (f"armed, mode in {sorted(PHASE_OF_MODE)}", "that mode's phase (PHASE_OF_MODE) + direction"),
    (f"armed, mode in {sorted(VERTICAL_MODES)}, not yet risen since arming "
     f"(climb <= {CLIMB_RATE_MIN} m/s and altitude <= {AIRBORNE_ALTITUDE} m)", "«Armed»"),
    ("armed, the same vertical mode since it began rising from the ground (seen in the log), until it first holds "
     "its altitude "
     f"(|climb| <= {CLIMB_RATE_MIN} m/s above {AIRBORNE_ALTITUDE} m) or the mode changes", "«TakeOff»"),
    (f"armed, vertical mode after the take-off, climb > {CLIMB_RATE_MIN} m/s", "«Climb» + direction"),
    (f"armed, vertical mode after the take-off, climb < -{CLIMB_RATE_MIN} m/s", "«Descent» + direction"),
    ("armed, vertical mode after the take-off, altitude held", "not inferred (the event flown decides)"),
    ("armed, any other mode", "not inferred"),
    (f"direction: yaw rate > {TURN_RATE_MIN} deg/s / < -{TURN_RATE_MIN} deg/s / else, or a STRAIGHT_MODES mode",
     "«TurningRight» / «TurningLeft» / «FlyingStraight»"),
)
"""The state-inference rules, first match wins (uav-commands/README.md and aitester/README.md show the table)."""


@dataclass(frozen=True)
class Inferred:
    """The state of one log sample: ``state`` is a flattened state, or None with ``reason`` saying why not."""

    sample: LogSample
    state: str | None
    reason: str = ""


class StateInference:
    """Infers flattened states from log samples by :data:`RULES`, for the machine of ``describe()``."""

    def __init__(self, states: Sequence[Mapping[str, Any]]):
        self._by_stereotypes: dict[frozenset[str], str] = {}
        for s in states:
            self._by_stereotypes.setdefault(frozenset(s.get("stereotypes") or ()), s["name"])
        initial = [s["name"] for s in states if s.get("initial")]
        final = [s["name"] for s in states if s.get("final")]
        self._disarmed = (self._by_stereotypes.get(frozenset({"Disarmed"}))
                          or (initial[0] if len(initial) == 1 else None))
        self._final = final[0] if len(final) == 1 else None
        self._final_why = "" if self._final else f"the model has {len(final)} final states, not one"

    def infer(self, samples: Iterable[LogSample]) -> list[Inferred]:
        out: list[Inferred] = []
        boot = None
        for s in samples:
            if s.boot != boot:
                boot, flown, grounded, takeoff, takeoff_mode = s.boot, False, False, "before", None
            state, reason = None, ""
            altitude, climb = s.sample.get(ALTITUDE), s.sample.get(CLIMB)
            if s.armed is None or s.mode is None:
                reason = "the log has not said yet whether the vehicle is armed and in which mode"
            elif not s.armed:
                takeoff, grounded = "before", True
                if flown:
                    state, reason = self._final, self._final_why
                else:
                    state, reason = self._disarmed, "the model has no «Disarmed» state and no single initial state"
            else:
                if altitude is not None:
                    flown = flown or altitude > AIRBORNE_ALTITUDE
                    grounded = grounded or altitude <= AIRBORNE_ALTITUDE
                if s.mode in PHASE_OF_MODE:
                    takeoff = "after"
                    state, reason = self._phase(PHASE_OF_MODE[s.mode], s)
                elif s.mode not in VERTICAL_MODES:
                    reason = f"mode {s.mode} is no phase of the behavioural profile"
                elif altitude is None or climb is None:
                    reason = f"the sample has no {ALTITUDE if altitude is None else CLIMB}"
                else:
                    if takeoff == "before" and (climb > CLIMB_RATE_MIN or altitude > AIRBORNE_ALTITUDE):
                        # a log that begins in the air has not seen the take-off
                        takeoff, takeoff_mode = ("running" if grounded else "after"), s.mode
                    if takeoff == "running" and (s.mode != takeoff_mode or (
                            abs(climb) <= CLIMB_RATE_MIN and altitude > AIRBORNE_ALTITUDE)):
                        takeoff = "after"
                    if takeoff == "before":
                        state, reason = self._phase("Armed", s)
                    elif takeoff == "running":
                        state, reason = self._phase("TakeOff", s)
                    elif climb > CLIMB_RATE_MIN:
                        state, reason = self._phase("Climb", s)
                    elif climb < -CLIMB_RATE_MIN:
                        state, reason = self._phase("Descent", s)
                    else:
                        reason = (f"{s.mode} holding its altitude after the take-off: climb, descent, hold or "
                                  f"cruise depend on the event flown, which the log does not hold")
            out.append(Inferred(s, state, reason if state is None else ""))
        return out

    def _phase(self, phase: str, s: LogSample) -> tuple[str | None, str]:
        alone = self._by_stereotypes.get(frozenset({phase}))
        if alone is not None:
            return alone, ""
        direction, why = self._direction(s)
        if direction is None:
            return None, why
        state = self._by_stereotypes.get(frozenset({phase, direction}))
        return (state, "") if state else (None, f"the model has no state «{phase}» or «{phase}, {direction}»")

    @staticmethod
    def _direction(s: LogSample) -> tuple[str | None, str]:
        if s.mode in STRAIGHT_MODES:
            return DIRECTIONS[0], ""
        rate = s.sample.get(YAW_RATE)
        if rate is None or math.isnan(rate):
            return None, f"the sample has no {YAW_RATE}"
        if rate > TURN_RATE_MIN:
            return DIRECTIONS[2], ""
        if rate < -TURN_RATE_MIN:
            return DIRECTIONS[1], ""
        return DIRECTIONS[0], ""


def infer_log(path: str | os.PathLike[str], states: Sequence[Mapping[str, Any]],
              period: float = 0.5) -> list[Inferred]:
    """The samples of a ``.tlog`` or ``.bin``, each with its inferred state (see :class:`StateInference`)."""
    return StateInference(states).infer(list(read_samples(path, period)))


def write_csv(inferred: Sequence[Inferred], out: str | os.PathLike[str], keys: Iterable[str] | None = None) -> int:
    """Write the samples with an inferred state as the ``eval-log`` CSV, with only ``keys`` (default: every key
    of the samples); the number of rows written."""
    kept = None if keys is None else set(keys)
    rows = [(i.state, i.sample.time, i.sample.sample if kept is None else
             {k: v for k, v in i.sample.sample.items() if k in kept}) for i in inferred if i.state is not None]
    with Path(out).open("w", newline="", encoding="utf-8") as f:
        write_log(f, rows)
    return len(rows)


def uninferred_runs(inferred: Sequence[Inferred]) -> list[str]:
    """The samples without a state, one line per run of consecutive samples with the same reason."""
    lines: list[str] = []
    run: list[Inferred] = []
    for i in [*inferred, None]:
        if run and (i is None or i.state is not None
                    or (i.reason, i.sample.boot) != (run[0].reason, run[0].sample.boot)):
            first, last = run[0].sample, run[-1].sample
            lines.append(f"boot {first.boot}, t={first.time:.1f}..{last.time:.1f} s: {len(run)} sample"
                         f"{'s' if len(run) > 1 else ''} in mode {first.mode or '?'}, state not inferred: "
                         f"{run[0].reason}")
            run = []
        if i is not None and i.state is None:
            run.append(i)
    return lines


def eval_log_command(model: Path, constraints: Sequence[Path], csv: Path, *, per_sample: Path | None = None,
                     json: bool = False, jar: Path | None = None) -> list[str]:
    """The ``java -jar model-handler.jar eval-log`` command line for ``csv``."""
    cmd = ["java", "-jar", str(jar or os.environ.get(JAR_ENV) or DEFAULT_JAR), "eval-log", "--model", str(model)]
    for c in constraints:
        cmd += ["--constraints", str(c)]
    cmd += ["--log", str(csv)]
    if per_sample is not None:
        cmd += ["--per-sample", str(per_sample)]
    if json:
        cmd.append("--json")
    return cmd


def evaluate_log(log: Path, model: Path, constraints: Sequence[Path], *, csv_out: Path | None = None,
                 per_sample: Path | None = None, json: bool = False, period: float = 0.5) -> int:
    """``aitester eval-log``: convert a ``.tlog``/``.bin`` (a ``.csv`` is taken as it is), report the samples
    whose state is not inferred on stderr, and run ``eval-log`` on the CSV; its exit code.

    :raises FlightLogError: the log cannot be read.
    """
    suffix = log.suffix.lower()
    with tempfile.TemporaryDirectory(prefix="uast-eval-log-") as tmp:
        if suffix == ".csv":
            csv = log
        elif suffix in TLOG_SUFFIXES + DATAFLASH_SUFFIXES:
            samples = list(read_samples(log, period))  # a log that cannot be read fails before the JVM starts
            with ModelGateway(model=model, constraints=[str(c) for c in constraints],
                              jvm_args=QUICK_START_JVM_ARGS) as gateway:
                machine = gateway.describe()
            inferred = StateInference(machine["states"]).infer(samples)
            csv = csv_out or Path(tmp) / f"{log.stem}.csv"
            # the keys the model maps: eval-log warns of every other column, which a log's conversion did not choose
            rows = write_csv(inferred, csv, {o["key"] for o in machine["observations"]})
            for line in uninferred_runs(inferred):
                print(f"{log}: {line}", file=sys.stderr)
            print(f"{log}: {len(inferred)} samples, {rows} with an inferred state"
                  + (f", written to {csv}" if csv_out else ""), file=sys.stderr)
        else:
            raise FlightLogError(f"{log}: not a flight log aitester eval-log reads (want .csv, "
                                 f"{', '.join(TLOG_SUFFIXES + DATAFLASH_SUFFIXES)})")
        return subprocess.run(eval_log_command(model, constraints, csv, per_sample=per_sample, json=json)).returncode
