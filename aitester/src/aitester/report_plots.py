"""The report's Matplotlib figures: the training curve, violations per state, and their spread over seeds.

Each figure is built in two steps: a function computes what is plotted (``training_curves``,
``violation_bars``, ``seed_spread``), and a ``*_figure`` function draws exactly that and returns the Figure
(tests read the drawn lines, bars and axis scales back from it); :func:`save` writes and closes it.

- **Training curve**: the return of every training episode (faint) and its moving average from the first
  episode on: at episode ``N`` (1-based) the mean of the last ``min(n, N)`` returns, so the window grows until
  ``n`` and then slides (from episode ``n`` on it is the paper's MAR_N, :func:`aitester.stats.moving_average`).
  ``n`` is :data:`DEFAULT_CURVE_WINDOW` or ``aitester report --mar-window N``; the paper's ``n = 350`` is drawn
  as well when a run has at least 350 episodes. The DQN agent's epsilon schedule (``DQNArgs.epsilon`` with the
  run's recorded hyperparameters) is on the second y axis.
- **Violations per state**: per flight state, the OCL violations (log axis: AITester's thousands beside
  Random's few stay readable) and the unique violations (distinct constraints failing there), grouped by
  approach, every bar annotated with its count. The states are those of the run files, so any system under
  test is drawn the same way.
- **Several seeds**: per approach, the median over the seeds of each episode's moving average with the
  interquartile band; and the unique violations per state, median bar with the interquartile range.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from aitester.config import DQNArgs
from aitester.results import Run

__all__ = ["DEFAULT_CURVE_WINDOW", "PAPER_MAR_WINDOW", "SeedSpread", "TrainingCurve", "ViolationBars",
           "label", "moving_average_from_start", "quartiles", "save", "seed_spread", "seed_spread_figure",
           "training_curve_figure", "training_curves", "violation_bars", "violations_figure"]

PAPER_MAR_WINDOW = 350
"""The paper's MAR window (section "RQ1", learning curve over 1000 episodes)."""
DEFAULT_CURVE_WINDOW = 10
"""The training curve's moving-average window without ``--mar-window``: the default experiment's epsilon decays
over 10 episodes (10 % of its 100), so a 10-episode average follows the agent from exploring to exploiting;
the paper's 350 would smooth a 100-episode run into its cumulative mean."""
COLOURS = {"AITester": "tab:blue", "Random": "tab:orange"}


def label(phase: str) -> str:
    """The approach of a phase name: ``aitester-train`` -> AITester, ``random-eval`` -> Random."""
    return {"aitester": "AITester", "random": "Random"}.get(phase.split("-")[0], phase)


def _colour(phase: str) -> str | None:
    return COLOURS.get(label(phase))


def save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=100)
    return path


# --- training curve ------------------------------------------------------------------------------------------------

def moving_average_from_start(returns: Sequence[float], window: int) -> list[float]:
    """The mean of the last ``min(window, N)`` returns at each episode N = 1 .. len(returns)."""
    if window < 1:
        raise ValueError(f"moving average window must be >= 1, got {window}")
    c = np.concatenate(([0.0], np.cumsum(np.asarray(returns, dtype=float))))
    ends = np.arange(1, len(returns) + 1)
    starts = np.maximum(0, ends - window)
    return list((c[ends] - c[starts]) / (ends - starts))


@dataclass(frozen=True)
class TrainingCurve:
    """What the training curve draws for one phase."""

    phase: str
    episodes: list[int]
    """1-based episode numbers, one per completed episode."""
    returns: list[float]
    averages: dict[int, list[float]]
    """window n -> moving average from the first episode (one value per episode)."""
    epsilon: list[float] | None
    """the exploration rate of each episode, for an agent with the DQN epsilon schedule."""


def _epsilon_schedule(run: Run) -> DQNArgs | None:
    hyperparameters = run.config.get("hyperparameters") or {}
    if "epsilon_decay" not in hyperparameters:
        return None
    try:
        return DQNArgs.from_dict(hyperparameters)
    except (TypeError, ValueError):
        return None


def training_curves(phases: Mapping[str, Run], window: int = DEFAULT_CURVE_WINDOW) -> list[TrainingCurve]:
    """The curves of the training phases (``*-train``; every phase of a single run directory)."""
    train = [p for p in phases if p.endswith("-train")] or list(phases)
    curves = []
    for p in train:
        episodes = sorted(phases[p].episodes, key=lambda e: e.episode)
        returns = [e.ret for e in episodes]
        windows = [window] + ([PAPER_MAR_WINDOW] if window != PAPER_MAR_WINDOW
                              and len(returns) >= PAPER_MAR_WINDOW else [])
        schedule = _epsilon_schedule(phases[p])
        curves.append(TrainingCurve(
            p, [e.episode + 1 for e in episodes], returns,
            {n: moving_average_from_start(returns, n) for n in windows},
            [schedule.epsilon(e.episode) for e in episodes] if schedule else None))
    return curves


def training_curve_figure(curves: Sequence[TrainingCurve], window: int) -> Figure:
    fig = Figure(figsize=(9, 5))
    ax = fig.add_subplot()
    for c in curves:
        colour = _colour(c.phase)
        ax.plot(c.episodes, c.returns, color=colour, alpha=0.25, linewidth=0.8,
                label=f"{label(c.phase)} return per episode")
        for n, values in c.averages.items():
            ax.plot(c.episodes, values, color=colour, linewidth=2.0 if n == window else 1.2,
                    linestyle="-" if n == window else "--",
                    label=f"{label(c.phase)} moving average, n = {n}" + (" (paper)" if n == PAPER_MAR_WINDOW else ""))
    ax.set_xlabel("training episode")
    ax.set_ylabel("return")
    ax.set_title(f"Training: return per episode and its moving average (window grows to n = {window}, then slides)")
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    scheduled = [c for c in curves if c.epsilon is not None]
    if scheduled:
        eps_ax = ax.twinx()
        for c in scheduled:
            eps_ax.plot(c.episodes, c.epsilon, color="tab:green", linestyle=":", linewidth=1.5,
                        label=f"{label(c.phase)} epsilon (exploration rate)")
        eps_ax.set_ylim(0, 1.05)
        eps_ax.set_ylabel("epsilon")
        more_handles, more_labels = eps_ax.get_legend_handles_labels()
        handles, labels = handles + more_handles, labels + more_labels
    ax.legend(handles, labels, fontsize=8, loc="best")
    fig.tight_layout()
    return fig


# --- violations per state ------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ViolationBars:
    """What one row of the violations figure draws: per state, each phase's total and unique violations."""

    title: str
    states: list[str]
    totals: dict[str, list[int]]
    """phase -> OCL violations per state (in ``states`` order)."""
    unique: dict[str, list[int]]
    """phase -> distinct constraints violated per state."""


def violation_bars(title: str, by_state: Mapping[str, Mapping[str, tuple[int, frozenset[str]]]]) -> ViolationBars:
    """From phase -> :func:`aitester.report.violations_by_state`: every state violated in any phase."""
    states = sorted(set().union(*(d.keys() for d in by_state.values()))) if by_state else []
    zero = (0, frozenset())
    return ViolationBars(title, states,
                         {p: [d.get(s, zero)[0] for s in states] for p, d in by_state.items()},
                         {p: [len(d.get(s, zero)[1]) for s in states] for p, d in by_state.items()})


def _grouped_bars(ax, states: Sequence[str], values: Mapping[str, Sequence[float]],
                  errors: Mapping[str, np.ndarray] | None = None, *, log: bool = False) -> None:
    """Bars of each phase side by side per state, each annotated with its value. On a log axis a zero has no
    bar, so its "0" is written at the axis' foot (set the y limits first)."""
    width = 0.8 / max(1, len(values))
    for i, (p, heights) in enumerate(values.items()):
        xs = [k + (i - (len(values) - 1) / 2) * width for k in range(len(states))]
        bars = ax.bar(xs, heights, width, label=label(p), color=_colour(p),
                      yerr=None if errors is None else errors[p], capsize=3 if errors is not None else 0)
        ax.bar_label(bars, labels=["" if log and h <= 0 else f"{h:g}" for h in heights], fontsize=7, padding=2)
        if log:
            for x, h in zip(xs, heights):
                if h <= 0:
                    ax.annotate("0", (x, ax.get_ylim()[0]), xytext=(0, 2), textcoords="offset points",
                                ha="center", va="bottom", fontsize=7)
    ax.set_xticks(range(len(states)), states, rotation=30, ha="right", fontsize=8)
    ax.legend(fontsize=8)


def violations_figure(rows: Sequence[ViolationBars]) -> Figure:
    """One row per :class:`ViolationBars`: OCL violations on a log axis (left), unique violations (right)."""
    rows = [r for r in rows if r.states] or list(rows[:1])
    fig = Figure(figsize=(12, 4.5 * max(1, len(rows))))
    axes = fig.subplots(max(1, len(rows)), 2, squeeze=False)
    for (total_ax, unique_ax), r in zip(axes, rows):
        nonzero = [v for values in r.totals.values() for v in values if v > 0]
        total_ax.set_yscale("log")
        # From below a count of 1 to headroom above the tallest bar for its annotation.
        total_ax.set_ylim(0.5, max(nonzero, default=1) * 3)
        _grouped_bars(total_ax, r.states, r.totals, log=True)
        total_ax.set_ylabel("OCL violations (log scale)")
        total_ax.set_title(f"{r.title}: OCL violations per state")
        _grouped_bars(unique_ax, r.states, r.unique)
        top = max((v for values in r.unique.values() for v in values), default=0)
        unique_ax.set_ylim(0, top * 1.15 + 1)
        unique_ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        unique_ax.set_ylabel("unique violations (distinct constraints)")
        unique_ax.set_title(f"{r.title}: unique violations per state")
        if not r.states:
            total_ax.text(0.5, 0.5, "no violation", ha="center", transform=total_ax.transAxes)
    fig.tight_layout()
    return fig


# --- several seeds -------------------------------------------------------------------------------------------------

def quartiles(values: Sequence[float]) -> tuple[float, float, float]:
    """(first quartile, median, third quartile), linear interpolation between order statistics."""
    q1, median, q3 = np.percentile(np.asarray(values, dtype=float), [25, 50, 75])
    return float(q1), float(median), float(q3)


@dataclass(frozen=True)
class SeedSpread:
    """The median and interquartile range over seeds of one approach's per-episode values."""

    phase: str
    episodes: list[int]
    median: list[float]
    q1: list[float]
    q3: list[float]
    seeds: list[int]
    """how many seeds have each episode."""


def seed_spread(phase: str, per_seed: Sequence[Sequence[float]]) -> SeedSpread:
    """Per episode position, the median and quartiles over the seeds that flew it."""
    length = max((len(v) for v in per_seed), default=0)
    spread = [quartiles([v[i] for v in per_seed if len(v) > i]) for i in range(length)]
    return SeedSpread(phase, list(range(1, length + 1)), [m for _, m, _ in spread], [lo for lo, _, _ in spread],
                      [hi for _, _, hi in spread], [sum(len(v) > i for v in per_seed) for i in range(length)])


def seed_spread_figure(curves: Sequence[SeedSpread], window: int,
                       bars: Mapping[str, Sequence[tuple[float, float, float]]], states: Sequence[str]) -> Figure:
    """Left: the moving average of the training return over seeds; right: the unique violations per state in
    evaluation over seeds (``bars``: phase -> :func:`quartiles` per state, in ``states`` order)."""
    fig = Figure(figsize=(14, 5))
    curve_ax, bar_ax = fig.subplots(1, 2)
    for c in curves:
        colour = _colour(c.phase)
        curve_ax.plot(c.episodes, c.median, color=colour, linewidth=2,
                      label=f"{label(c.phase)} median over {max(c.seeds, default=0)} seeds")
        curve_ax.fill_between(c.episodes, c.q1, c.q3, color=colour, alpha=0.25,
                              label=f"{label(c.phase)} interquartile range")
    curve_ax.set_xlabel("training episode")
    curve_ax.set_ylabel(f"moving average return (window grows to n = {window})")
    curve_ax.set_title("Training over seeds")
    curve_ax.grid(alpha=0.3)
    curve_ax.legend(fontsize=8)
    if states:
        _grouped_bars(bar_ax, states, {p: [m for _, m, _ in q] for p, q in bars.items()},
                      {p: np.array([[m - lo for lo, m, _ in q], [hi - m for _, m, hi in q]]) for p, q in bars.items()})
    else:
        bar_ax.text(0.5, 0.5, "no violation", ha="center", transform=bar_ax.transAxes)
    bar_ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    bar_ax.set_ylabel("unique violations: median, IQR bar")
    bar_ax.set_title("Evaluation over seeds: unique violations per state")
    fig.tight_layout()
    return fig
