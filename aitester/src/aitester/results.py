"""The run directory (DESIGN.md Contract 4): written step by step, read back for reports, replay and export.

Layout of one run directory::

    run.json      configuration, seed, agent, library versions, sha256 of the model and constraints files,
                  start time (and one entry per resume)
    steps.csv     episode,step,state,action,event,correct,next_state,reward,failed,undefined,outcome,t_vehicle,t_wall,
                  message,autopilot
    samples.csv   episode,step,state,t_vehicle,failed,undefined,sample,margins
                  (sample = one JSON object of flight data; margins = one JSON object, constraint id -> signed
                  margin or null, docs/INTERFACES.md "Margins"; files written before margins lack the column)
    episodes.csv  episode,return,length,outcome,path,unique_violations,n_unique,t_wall,seed
    paths.txt     <episode>\\t<state> > <state> > ...
    run.log       the log of the run while a RunWriter is open: the tool's warnings (and its INFO lines with
                  ``aitester -v``) and the autopilot's STATUSTEXTs that DroneKit logs at WARNING and above

Constraint id lists are joined by ``;`` and state paths by `` > ``. ``t_vehicle`` is vehicle seconds at the end
of the step; ``t_wall`` is the wall-clock duration in seconds of the step (steps.csv) or of the whole episode,
reset included (episodes.csv), so that durations add up across a resumed run. ``message`` is what the flight
event reported (done, timed out, or refused with the COMMAND_ACK result and the autopilot's reason);
``autopilot`` is every STATUSTEXT the autopilot sent during the step, ``<vehicle s> s <SEVERITY>: <text>``
joined by `` | `` (e.g. ``4.0 s CRITICAL: PreArm: RTL mode not armable``): events of the test, which the terminal
shows only with ``aitester -v``. A steps.csv written before these two columns existed reads with both empty.
Every append is flushed and fsync'd before the call returns, so a run killed at any moment loses at most the
row being written; that row is then a torn last line (no trailing newline), which both :func:`read_run` and
``RunWriter(..., resume=True)`` discard. An episode is complete once its row is in ``episodes.csv``; resuming
drops the steps and samples of the episode that was in flight, so that it can be flown again from its start.
"""
from __future__ import annotations

import csv
import datetime as _dt
import hashlib
import io
import json
import logging
import os
import platform
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence

from aitester.config import constraint_files

log = logging.getLogger(__name__)

__all__ = [
    "EPISODE_OUTCOMES",
    "EpisodeRecord",
    "Run",
    "RunFormatError",
    "RunWriter",
    "SampleRecord",
    "StepRecord",
    "format_statustexts",
    "read_run",
    "resolve_constraint_paths",
    "resolve_input_path",
]

EPISODE_OUTCOMES = ("goal", "crash", "truncated", "link_lost", "aborted")

STEPS_COLUMNS = ("episode", "step", "state", "action", "event", "correct", "next_state", "reward", "failed",
                 "undefined", "outcome", "t_vehicle", "t_wall", "message", "autopilot")
STEPS_COLUMNS_BEFORE_MESSAGES = STEPS_COLUMNS[:-2]
"""The header of steps.csv in runs recorded before ``message`` and ``autopilot``: still read, and upgraded on
resume."""
STATUSTEXT_SEPARATOR = " | "
SAMPLES_COLUMNS = ("episode", "step", "state", "t_vehicle", "failed", "undefined", "sample", "margins")
SAMPLES_COLUMNS_BEFORE_MARGINS = SAMPLES_COLUMNS[:-1]
"""The header of samples.csv in runs recorded before ``margins``: still read (no margins), and upgraded on resume."""
EPISODES_COLUMNS = ("episode", "return", "length", "outcome", "path", "unique_violations", "n_unique", "t_wall",
                    "seed")

RUN_JSON = "run.json"
STEPS_CSV = "steps.csv"
SAMPLES_CSV = "samples.csv"
EPISODES_CSV = "episodes.csv"
PATHS_TXT = "paths.txt"
RUN_LOG = "run.log"
LOG_FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"

ID_SEPARATOR = ";"
PATH_SEPARATOR = " > "

# The repository root, against which relative model/constraint paths in a config are resolved.
REPO_ROOT = Path(__file__).resolve().parents[3]


class RunFormatError(ValueError):
    """A run directory file that cannot be read; the message names the file, line and column."""


@dataclass(frozen=True)
class StepRecord:
    """One environment step: the chosen event, whether it was correct, and what the constraints said."""

    episode: int
    step: int
    state: str
    action: int
    event: str
    correct: bool
    next_state: str
    reward: float
    failed: tuple[str, ...]
    undefined: tuple[str, ...]
    outcome: str
    t_vehicle: float
    t_wall: float
    message: str = ""
    """What the flight event reported (empty for an incorrect action)."""
    autopilot: str = ""
    """The autopilot's STATUSTEXTs of the step (:func:`format_statustexts`)."""


def format_statustexts(records: Iterable[Sequence[Any]]) -> str:
    """``(vehicle s, severity, text)`` records as the ``autopilot`` column: ``4.0 s CRITICAL: PreArm: ...``
    joined by :data:`STATUSTEXT_SEPARATOR`."""
    return STATUSTEXT_SEPARATOR.join(f"{float(t):.1f} s {severity}: {_one_line(text)}"
                                     for t, severity, text in records)


def _one_line(text: str) -> str:
    # a row is one physical line: resume and the torn-line check split the files on newlines
    return " ".join(str(text).split())


@dataclass(frozen=True)
class EpisodeRecord:
    """One finished episode. ``outcome`` is one of :data:`EPISODE_OUTCOMES`."""

    episode: int
    ret: float
    length: int
    outcome: str
    path: tuple[str, ...]
    unique_violations: tuple[str, ...]
    t_wall: float
    seed: int

    def __post_init__(self) -> None:
        if self.outcome not in EPISODE_OUTCOMES:
            raise ValueError(f"EpisodeRecord.outcome: {self.outcome!r} is not one of {EPISODE_OUTCOMES}")


@dataclass(frozen=True)
class SampleRecord:
    """One evaluated flight-data sample of a step's action window."""

    episode: int
    step: int
    state: str
    t_vehicle: float | None
    failed: tuple[str, ...]
    undefined: tuple[str, ...]
    sample: dict[str, float]
    margins: dict[str, float | None] = field(default_factory=dict)


def _join_ids(ids: Iterable[str]) -> str:
    ids = tuple(ids)
    for i in ids:
        if ID_SEPARATOR in i or "\n" in i:
            raise ValueError(f"constraint id {i!r} contains {ID_SEPARATOR!r} or a newline")
    return ID_SEPARATOR.join(ids)


def _split_ids(text: str) -> tuple[str, ...]:
    return tuple(text.split(ID_SEPARATOR)) if text else ()


def _join_path(states: Iterable[str]) -> str:
    return PATH_SEPARATOR.join(states)


def _split_path(text: str) -> tuple[str, ...]:
    return tuple(text.split(PATH_SEPARATOR)) if text else ()


def _number(value: float) -> str:
    # repr round-trips a float exactly; integers stay integers.
    return repr(float(value)) if isinstance(value, float) else str(value)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 16), b""):
            digest.update(block)
    return digest.hexdigest()


def resolve_input_path(name: str | os.PathLike[str] | None) -> Path | None:
    """A config's model/constraints path: absolute, relative to the working directory, or to the repo root."""
    if name is None:
        return None
    path = Path(name)
    if path.is_absolute() or path.exists():
        return path
    return REPO_ROOT / path


def resolve_constraint_paths(value: Any) -> tuple[Path, ...]:
    """A config's constraint files (one path or a list of them), each resolved as :func:`resolve_input_path`."""
    return tuple(resolve_input_path(p) for p in constraint_files(value))


def _versions() -> dict[str, str | None]:
    versions: dict[str, str | None] = {"python": platform.python_version()}
    for dist in ("torch", "gymnasium", "aitester", "numpy", "stable-baselines3", "uav-commands", "uav-sim"):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            versions[dist] = None
    return versions


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _complete_lines(path: Path) -> list[str]:
    """The file's lines without the torn last one (a line without its newline is a write in flight)."""
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    lines = text.split("\n")
    return lines[:-1]  # after the last "\n" is either "" or a torn line


def _rows(path: Path, columns: Sequence[str],
          older: Sequence[str] | None = None) -> Iterator[tuple[int, dict[str, str]]]:
    """(line number, row) of each complete data row; the header must match ``columns``, or ``older`` (the first
    columns of ``columns``, a file written before the others existed: they read as empty)."""
    lines = _complete_lines(path)
    if not lines:
        return
    header = next(csv.reader([lines[0]]))
    if tuple(header) != tuple(columns):
        if older is None or tuple(header) != tuple(older):
            raise RunFormatError(f"{path}:1:1: header {','.join(header)!r} != expected {','.join(columns)!r}")
        lines = lines[:1] + [line + "," * (len(columns) - len(older)) for line in lines[1:]]
    # csv handles quoted newlines; feed it the complete part and track physical line numbers.
    reader = csv.reader(io.StringIO("".join(line + "\n" for line in lines[1:])))
    for fields in reader:
        line = reader.line_num + 1
        if len(fields) != len(columns):
            raise RunFormatError(f"{path}:{line}:1: {len(fields)} fields, expected {len(columns)} "
                                 f"({','.join(columns)})")
        yield line, dict(zip(columns, fields))


def _parse(path: Path, line: int, columns: Sequence[str], row: Mapping[str, str], column: str, kind: type) -> Any:
    text = row[column]
    try:
        if kind is bool:
            if text not in ("0", "1"):
                raise ValueError(text)
            return text == "1"
        return kind(text)
    except ValueError:
        col = columns.index(column) + 1
        raise RunFormatError(f"{path}:{line}:{col}: column {column!r}: {text!r} is not a {kind.__name__}") from None


def _step_from_row(path: Path, line: int, row: Mapping[str, str]) -> StepRecord:
    p = lambda column, kind: _parse(path, line, STEPS_COLUMNS, row, column, kind)  # noqa: E731
    return StepRecord(
        episode=p("episode", int), step=p("step", int), state=row["state"], action=p("action", int),
        event=row["event"], correct=p("correct", bool), next_state=row["next_state"], reward=p("reward", float),
        failed=_split_ids(row["failed"]), undefined=_split_ids(row["undefined"]), outcome=row["outcome"],
        t_vehicle=p("t_vehicle", float), t_wall=p("t_wall", float), message=row["message"],
        autopilot=row["autopilot"])


def _episode_from_row(path: Path, line: int, row: Mapping[str, str]) -> EpisodeRecord:
    p = lambda column, kind: _parse(path, line, EPISODES_COLUMNS, row, column, kind)  # noqa: E731
    try:
        return EpisodeRecord(
            episode=p("episode", int), ret=p("return", float), length=p("length", int), outcome=row["outcome"],
            path=_split_path(row["path"]), unique_violations=_split_ids(row["unique_violations"]),
            t_wall=p("t_wall", float), seed=p("seed", int))
    except ValueError as e:
        if isinstance(e, RunFormatError):
            raise
        col = EPISODES_COLUMNS.index("outcome") + 1
        raise RunFormatError(f"{path}:{line}:{col}: {e}") from None


def _sample_from_row(path: Path, line: int, row: Mapping[str, str]) -> SampleRecord:
    p = lambda column, kind: _parse(path, line, SAMPLES_COLUMNS, row, column, kind)  # noqa: E731
    objects = {}
    for column in ("sample", "margins"):
        try:
            objects[column] = json.loads(row.get(column) or "{}")
        except json.JSONDecodeError as e:
            col = SAMPLES_COLUMNS.index(column) + 1
            raise RunFormatError(f"{path}:{line}:{col}: {column} is not JSON: {e.msg}") from None
    return SampleRecord(
        episode=p("episode", int), step=p("step", int), state=row["state"],
        t_vehicle=p("t_vehicle", float) if row["t_vehicle"] else None,
        failed=_split_ids(row["failed"]), undefined=_split_ids(row["undefined"]), sample=objects["sample"],
        margins=objects["margins"])


class _AppendFile:
    """A CSV (or text) file opened for appending; each write is flushed and fsync'd before returning."""

    def __init__(self, path: Path, header: Sequence[str] | None) -> None:
        new = not path.exists() or path.stat().st_size == 0
        self._file = path.open("a", encoding="utf-8", newline="")
        self._csv = csv.writer(self._file, lineterminator="\n")
        if new and header is not None:
            self.write_rows([header])

    def write_rows(self, rows: Iterable[Sequence[Any]]) -> None:
        self._csv.writerows(rows)
        self._sync()

    def write_text(self, text: str) -> None:
        self._file.write(text)
        self._sync()

    def _sync(self) -> None:
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()


class RunWriter:
    """Writes one run directory incrementally (Contract 4).

    :param run_dir: the run directory; created if needed. Without ``resume`` it must not already hold episodes.
    :param config: the run configuration (agent, seed, episodes, phase, model, constraints, faults, vehicle,
        window, sample_period, max_episode_steps, hyperparameters, model_info); stored in ``run.json``.
    :param resume: continue an existing run: keep ``run.json`` (the new config must have the same seed), drop
        torn last lines and the steps and samples of the episode that was in flight.
    :param episodes_before: with ``resume``, also drop every episode numbered this or higher (the training
        state to continue from was saved after this many episodes, so those are flown again).
    """

    def __init__(self, run_dir: Path, config: dict, *, resume: bool = False,
                 episodes_before: int | None = None) -> None:
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        run_json = self.run_dir / RUN_JSON
        if resume and run_json.exists():
            self.meta = self._resume(run_json, config, episodes_before)
        else:
            if (self.run_dir / EPISODES_CSV).exists() and _complete_lines(self.run_dir / EPISODES_CSV)[1:]:
                raise FileExistsError(f"{self.run_dir}: holds a run already (episodes.csv has rows); "
                                      "resume it or choose another directory")
            for name in (STEPS_CSV, SAMPLES_CSV, EPISODES_CSV, PATHS_TXT):
                (self.run_dir / name).unlink(missing_ok=True)
            self.meta = self._new_meta(config)
            self._write_json(run_json, self.meta)
        self._add_new_columns(self.run_dir / STEPS_CSV, STEPS_COLUMNS_BEFORE_MESSAGES, STEPS_COLUMNS)
        self._add_new_columns(self.run_dir / SAMPLES_CSV, SAMPLES_COLUMNS_BEFORE_MARGINS, SAMPLES_COLUMNS)
        self._steps = _AppendFile(self.run_dir / STEPS_CSV, STEPS_COLUMNS)
        self._samples = _AppendFile(self.run_dir / SAMPLES_CSV, SAMPLES_COLUMNS)
        self._episodes = _AppendFile(self.run_dir / EPISODES_CSV, EPISODES_COLUMNS)
        self._paths = _AppendFile(self.run_dir / PATHS_TXT, None)
        self._log = logging.FileHandler(self.run_dir / RUN_LOG, encoding="utf-8")
        self._log.setFormatter(logging.Formatter(LOG_FORMAT))
        logging.getLogger().addHandler(self._log)

    # --- creation and resume -------------------------------------------------------------------------------

    @staticmethod
    def _new_meta(config: dict) -> dict:
        model = resolve_input_path(config.get("model"))
        # One digest per constraint file, keyed by the path as the config names it.
        hashes: dict[str, Any] = {
            "model": _sha256(model) if model is not None and model.is_file() else None,
            "constraints": {str(name): _sha256(path) if path.is_file() else None
                            for name, path in zip(constraint_files(config.get("constraints")),
                                                  resolve_constraint_paths(config.get("constraints")))}}
        return {"format": 1, "config": config, "seed": config.get("seed"), "agent": config.get("agent"),
                "versions": _versions(), "sha256": hashes, "started": _now(), "resumed": []}

    def _resume(self, run_json: Path, config: dict, episodes_before: int | None) -> dict:
        meta = json.loads(run_json.read_text(encoding="utf-8"))
        if meta.get("seed") != config.get("seed"):
            raise ValueError(f"{run_json}: cannot resume with seed {config.get('seed')!r}, "
                             f"the run was started with seed {meta.get('seed')!r}")
        # A run recorded before ``reward`` was recorded paid Eq. 1; the default reward has changed since, so a
        # resume that does not name the run's reward would otherwise switch it half-way.
        recorded_reward = meta.get("config", {}).get("reward", "paper")
        if config.get("reward", recorded_reward) != recorded_reward:
            raise ValueError(f"{run_json}: cannot resume with reward {config.get('reward')!r}, the run was started "
                             f"with reward {recorded_reward!r} (pass --reward {recorded_reward})")
        episodes_csv = self.run_dir / EPISODES_CSV
        lines = _complete_lines(episodes_csv)
        kept = lines[:1] + [line for line in lines[1:]
                            if episodes_before is None or self._episode_of(line, episodes_csv) < episodes_before]
        if len(kept) < len(lines):
            log.warning("%s: the training state was saved after %d episodes; the results of the %d episode(s) "
                        "after them are dropped and those episodes flown again", self.run_dir, episodes_before,
                        len(lines) - len(kept))
        self._rewrite(episodes_csv, kept)
        completed = {r.episode for r in self._read_episodes()}
        for name in (STEPS_CSV, SAMPLES_CSV):
            path = self.run_dir / name
            lines = _complete_lines(path)
            keep = lines[:1] + [line for line in lines[1:] if self._episode_of(line, path) in completed]
            self._rewrite(path, keep)
        self._rewrite(self.run_dir / PATHS_TXT,
                      [self._path_line(r) for r in self._read_episodes()])
        meta.setdefault("resumed", []).append({"at": _now(), "completed_episodes": len(completed),
                                               "config": config})
        self._write_json(run_json, meta)
        return meta

    @classmethod
    def _add_new_columns(cls, path: Path, older: Sequence[str], columns: Sequence[str]) -> None:
        """A resumed run recorded before the file had its last columns (steps.csv ``message`` and ``autopilot``,
        samples.csv ``margins``): add them, empty."""
        lines = _complete_lines(path)
        if lines and tuple(next(csv.reader([lines[0]]))) == tuple(older):
            cls._rewrite(path, [",".join(columns)] + [line + "," * (len(columns) - len(older)) for line in lines[1:]])

    @staticmethod
    def _episode_of(line: str, path: Path) -> int | None:
        # The episode is the first column of steps.csv and samples.csv; a sample's JSON never precedes it.
        head = line.split(",", 1)[0]
        try:
            return int(head)
        except ValueError:
            raise RunFormatError(f"{path}: line {line[:60]!r}: episode {head!r} is not an int") from None

    @staticmethod
    def _rewrite(path: Path, lines: list[str]) -> None:
        tmp = path.with_suffix(path.suffix + ".tmp")
        with tmp.open("w", encoding="utf-8", newline="") as f:
            f.write("".join(line + "\n" for line in lines))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)

    @staticmethod
    def _write_json(path: Path, data: dict) -> None:
        tmp = path.with_suffix(".json.tmp")
        with tmp.open("w", encoding="utf-8") as f:
            json.dump(data, f, indent=2, sort_keys=True, default=str)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)

    def _read_episodes(self) -> list[EpisodeRecord]:
        path = self.run_dir / EPISODES_CSV
        return [_episode_from_row(path, line, row) for line, row in _rows(path, EPISODES_COLUMNS)]

    @staticmethod
    def _path_line(record: EpisodeRecord) -> str:
        return f"{record.episode}\t{_join_path(record.path)}"

    # --- appending -----------------------------------------------------------------------------------------

    def completed_episodes(self) -> list[int]:
        """Episode numbers with a row in episodes.csv, ascending."""
        return sorted(r.episode for r in self._read_episodes())

    def write_step(self, record: StepRecord) -> None:
        """Append one row to steps.csv."""
        self._steps.write_rows([(
            record.episode, record.step, record.state, record.action, record.event, int(bool(record.correct)),
            record.next_state, _number(record.reward), _join_ids(record.failed), _join_ids(record.undefined),
            record.outcome, _number(record.t_vehicle), _number(record.t_wall), _one_line(record.message),
            record.autopilot)])

    def write_samples(self, episode: int, step: int, state: str, samples: Sequence[Mapping[str, float]],
                      results: Sequence[Any], *, t_vehicle: Sequence[float] | None = None) -> None:
        """Append one samples.csv row per evaluated sample of a step's window.

        :param results: one EvaluationResult (or any object or mapping with ``failed`` and ``undefined``, and
            optionally ``margins``) per sample.
        :param t_vehicle: vehicle time of each sample; without it, a sample's own ``t_vehicle`` key is used.
        """
        if len(samples) != len(results):
            raise ValueError(f"write_samples(episode={episode}, step={step}): {len(samples)} samples but "
                             f"{len(results)} results")
        if t_vehicle is not None and len(t_vehicle) != len(samples):
            raise ValueError(f"write_samples(episode={episode}, step={step}): {len(samples)} samples but "
                             f"{len(t_vehicle)} vehicle times")
        rows = []
        for i, (sample, result) in enumerate(zip(samples, results)):
            failed = result["failed"] if isinstance(result, Mapping) else result.failed
            undefined = result["undefined"] if isinstance(result, Mapping) else result.undefined
            margins = result.get("margins", {}) if isinstance(result, Mapping) else getattr(result, "margins", {})
            t = t_vehicle[i] if t_vehicle is not None else sample.get("t_vehicle")
            rows.append((episode, step, state, "" if t is None else _number(t), _join_ids(failed),
                         _join_ids(undefined), json.dumps(dict(sample), sort_keys=True, allow_nan=True),
                         json.dumps(dict(margins), allow_nan=True)))
        self._samples.write_rows(rows)

    def write_episode(self, record: EpisodeRecord) -> None:
        """Append the episode's row to episodes.csv and its line to paths.txt; the episode is then complete."""
        self._episodes.write_rows([(
            record.episode, _number(record.ret), record.length, record.outcome, _join_path(record.path),
            _join_ids(record.unique_violations), len(record.unique_violations), _number(record.t_wall),
            record.seed)])
        self._paths.write_text(self._path_line(record) + "\n")

    def close(self) -> None:
        for f in (self._steps, self._samples, self._episodes, self._paths):
            f.close()
        logging.getLogger().removeHandler(self._log)
        self._log.close()

    def __enter__(self) -> RunWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Run:
    """A run directory read back. Steps and episodes are read at once; samples (the bulk) on first use."""

    def __init__(self, run_dir: Path) -> None:
        self.run_dir = Path(run_dir)
        run_json = self.run_dir / RUN_JSON
        if not run_json.is_file():
            raise FileNotFoundError(f"{run_dir}: not a run directory (no {RUN_JSON})")
        try:
            self.meta: dict = json.loads(run_json.read_text(encoding="utf-8"))
        except json.JSONDecodeError as e:
            raise RunFormatError(f"{run_json}:{e.lineno}:{e.colno}: {e.msg}") from None
        self.config: dict = self.meta.get("config", {})
        steps_csv = self.run_dir / STEPS_CSV
        self.steps: list[StepRecord] = [_step_from_row(steps_csv, line, row)
                                        for line, row in _rows(steps_csv, STEPS_COLUMNS,
                                                               STEPS_COLUMNS_BEFORE_MESSAGES)]
        episodes_csv = self.run_dir / EPISODES_CSV
        self.episodes: list[EpisodeRecord] = [_episode_from_row(episodes_csv, line, row)
                                              for line, row in _rows(episodes_csv, EPISODES_COLUMNS)]
        self._samples: list[SampleRecord] | None = None

    def iter_samples(self) -> Iterator[SampleRecord]:
        path = self.run_dir / SAMPLES_CSV
        for line, row in _rows(path, SAMPLES_COLUMNS, SAMPLES_COLUMNS_BEFORE_MARGINS):
            yield _sample_from_row(path, line, row)

    @property
    def samples(self) -> list[SampleRecord]:
        if self._samples is None:
            self._samples = list(self.iter_samples())
        return self._samples

    def episode(self, number: int) -> EpisodeRecord:
        for record in self.episodes:
            if record.episode == number:
                return record
        raise KeyError(f"{self.run_dir}: no episode {number} in {EPISODES_CSV} "
                       f"(episodes {[r.episode for r in self.episodes][:5]}...)")

    def steps_of(self, episode: int) -> list[StepRecord]:
        return sorted((s for s in self.steps if s.episode == episode), key=lambda s: s.step)


def read_run(run_dir: Path | str) -> Run:
    """Read a run directory (a live one too: a torn last line is ignored)."""
    return Run(Path(run_dir))
