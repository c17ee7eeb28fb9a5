"""Re-fly one recorded episode in-process and re-check its constraints.

:func:`replay` builds :class:`aitester.env.UASTestEnv` from the run's configuration (model, constraints, seed,
faults, window, sample period, step limit, observation), resets it with the episode's seed and takes the
recorded actions in order, incorrect ones included (they cost nothing on the vehicle but keep the step count
of the original). Each step's replayed failed ids are compared with the recorded ones: the step *matches* when
every recorded violation is violated again (extra violations are reported, not counted against it).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from aitester.results import read_run, resolve_constraint_paths, resolve_input_path

__all__ = ["ReplayResult", "ReplayStep", "replay"]


@dataclass(frozen=True)
class ReplayStep:
    step: int
    event: str
    original_state: str
    original_next_state: str
    replayed_next_state: str | None
    original_failed: tuple[str, ...]
    replayed_failed: tuple[str, ...] | None
    """None when the replayed episode had ended before this step."""

    @property
    def match(self) -> bool:
        return self.replayed_failed is not None and set(self.original_failed) <= set(self.replayed_failed)

    @property
    def extra(self) -> tuple[str, ...]:
        return tuple(sorted(set(self.replayed_failed or ()) - set(self.original_failed)))


@dataclass(frozen=True)
class ReplayResult:
    run_dir: Path
    episode: int
    steps: tuple[ReplayStep, ...]

    @property
    def matches(self) -> bool:
        """Every recorded violation was violated again at its step."""
        return all(s.match for s in self.steps)

    @property
    def reproduced(self) -> tuple[str, ...]:
        return tuple(sorted({c for s in self.steps if s.replayed_failed for c in s.original_failed
                             if c in s.replayed_failed}))


def _line(s: ReplayStep) -> str:
    replayed = "not replayed (episode ended)" if s.replayed_failed is None else ";".join(s.replayed_failed) or "-"
    state = "" if s.replayed_next_state in (None, s.original_next_state) else \
        f" [state {s.replayed_next_state} instead of {s.original_next_state}]"
    extra = f" (+{';'.join(s.extra)})" if s.extra else ""
    return (f"step {s.step:3d} {s.event:<16} {s.original_state} -> {s.original_next_state}: "
            f"original {';'.join(s.original_failed) or '-'} | replayed {replayed}{extra}"
            f" {'ok' if s.match else 'MISMATCH'}{state}")


def replay(run_dir: Path | str, episode: int, *, vehicle: Any = "embedded", gateway: Any = None,
           printer: Callable[[str], None] | None = print, instance: int | None = None,
           speedup: float | None = None) -> ReplayResult:
    """Re-fly ``episode`` of the run through UASTestEnv with the run's seed and faults; print and return the
    per-step original vs replayed failed constraint ids.

    :param vehicle: ``"embedded"``, ``"sitl"``, a DroneKit connection string or a VehicleLink object.
    :param gateway: an open model gateway to use instead of starting one on the run's model and constraints.
    :param printer: where the per-step lines go (None: nowhere).
    :param instance: simulator instance (None: a free one); ``speedup``: SITL's speed-up (None: its default).
    """
    from aitester.env import UASTestEnv

    run = read_run(run_dir)
    record = run.episode(episode)
    recorded = run.steps_of(episode)
    if not recorded:
        raise ValueError(f"{run.run_dir}: episode {episode} has no steps in steps.csv")
    c = run.config
    env = UASTestEnv(resolve_input_path(c.get("model")), resolve_constraint_paths(c.get("constraints")),
                     vehicle=vehicle, seed=c.get("seed"), faults=tuple(c.get("faults") or ()),
                     window=float(c.get("window", 3.0)), sample_period=float(c.get("sample_period", 0.5)),
                     max_episode_steps=int(c.get("max_episode_steps", 60)),
                     observation_keys=c.get("observation_keys"), history=int(c.get("history", 1)),
                     gateway=gateway, instance=instance, speedup=speedup)
    out: list[ReplayStep] = []
    try:
        env.reset(seed=record.seed)
        ended = False
        for s in recorded:
            if ended:
                out.append(ReplayStep(s.step, s.event, s.state, s.next_state, None, tuple(s.failed), None))
                continue
            _, _, terminated, truncated, info = env.step(s.action)
            out.append(ReplayStep(s.step, s.event, s.state, s.next_state, info["next_state"], tuple(s.failed),
                                  tuple(info["failed"])))
            ended = terminated or truncated
    finally:
        env.close()
    result = ReplayResult(run.run_dir, episode, tuple(out))
    if printer is not None:
        printer(f"replay of {run.run_dir} episode {episode} (seed {record.seed}, faults "
                f"{list(c.get('faults') or [])}):")
        for s in result.steps:
            printer(_line(s))
        printer(f"{'all recorded violations reproduced' if result.matches else 'NOT all reproduced'}: "
                f"{sum(s.match for s in result.steps)}/{len(result.steps)} steps match")
    return result
