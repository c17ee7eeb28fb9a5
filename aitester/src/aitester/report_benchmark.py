"""The report of the deep fault benchmark (:mod:`aitester.benchmark`): ``report/report.md`` and its PNGs.

For every agent over the seeds whose run finished its budget:

- per deep fault, the seeds that found it (k of n) and, over those seeds, the median episodes and vehicle minutes
  until the first find (episode 1 is the first episode; vehicle minutes add up the episodes flown until the
  find, that one included), and in how many seeds the fault's effect was triggered at all; ``finds.png`` draws
  the find rates and median episodes;
- survival curves (FuzzBench, Magma): the deep faults found after each episode and after each vehicle minute,
  the median over the seeds with the interquartile band, one line per agent (on the vehicle-time axis up to the
  shortest of the agent's runs, so every seed is defined at every point);
- distinct (state, constraint) violations and deep faults found per seed;
- AITester against each baseline, paired by seed: the two-sided Wilcoxon signed-rank test, Cliff's delta and
  Vargha-Delaney A12 (:mod:`aitester.stats`) of the distinct violations and of the faults found;
- the issue's target for AITester, met or not, and which faults it misses.
"""

from __future__ import annotations

import json
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from aitester import stats
from aitester.benchmark import AITESTER, BENCHMARK_FILE, BY_NAME, EpisodeFinds, fault_table, read_finds
from aitester.report_plots import quartiles, save
from aitester.tasks import DONE_FILE

REPORT_DIR = "report"
TARGET_SEEDS = 0.8
"""The issue's target: AITester finds every deep fault in at least 8 of 10 seeds, and more distinct violations
than Random in at least 8 of 10 seeds with a large effect."""


@dataclass(frozen=True)
class SeedRun:
    """One finished (agent, seed) run, judged."""

    agent: str
    seed: int
    episodes: list[EpisodeFinds]

    def first_find(self, fault: str) -> tuple[int, float] | None:
        """(episodes flown, vehicle minutes flown) until the first episode that found ``fault``."""
        minutes = 0.0
        for k, e in enumerate(self.episodes, start=1):
            minutes += e.vehicle_s / 60.0
            if fault in e.found:
                return k, minutes
        return None

    def triggered(self, fault: str) -> bool:
        return any(fault in e.triggered for e in self.episodes)

    @property
    def violations(self) -> set[tuple[str, str]]:
        return {v for e in self.episodes for v in e.violations}

    @property
    def found(self) -> set[str]:
        return {f for e in self.episodes for f in e.found}

    @property
    def episodes_per_hour(self) -> float:
        """Episodes per wall-clock hour of flying them (resets included, the task's start-up not)."""
        return len(self.episodes) * 3600.0 / max(sum(e.wall_s for e in self.episodes), 1e-9)

    def found_curve(self) -> tuple[list[float], list[int]]:
        """(cumulative vehicle minutes, distinct faults found) before the first episode and after each one."""
        seen: set[str] = set()
        minutes, counts, total = [0.0], [0], 0.0
        for e in self.episodes:
            seen.update(e.found)
            total += e.vehicle_s / 60.0
            minutes.append(total)
            counts.append(len(seen))
        return minutes, counts


def load_runs(experiment_dir: Path) -> tuple[dict, dict[str, list[SeedRun]], list[str]]:
    """The benchmark record, the finished runs per agent (seed order) and the keys of unfinished runs."""
    record = json.loads((experiment_dir / BENCHMARK_FILE).read_text())
    runs: dict[str, list[SeedRun]] = {}
    unfinished = []
    for agent in record["agents"]:
        name = agent["name"]
        for seed in record["seeds"]:
            directory = experiment_dir / name / f"seed-{seed}"
            if (directory / DONE_FILE).is_file():
                runs.setdefault(name, []).append(SeedRun(name, seed, read_finds(directory)))
            else:
                unfinished.append(f"{name}/seed-{seed}")
    return record, runs, unfinished


def _median(values: Sequence[float]) -> float | None:
    return statistics.median(values) if values else None


def _cell(value: float | None, digits: int = 3) -> str:
    return "–" if value is None else f"{value:.{digits}g}"


def _table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows] + [""]


def fault_rows(runs: Mapping[str, Sequence[SeedRun]], faults: Sequence[str]) -> list[list[str]]:
    """Per fault, per agent: ``k/n`` seeds found, median episodes and vehicle minutes to the first find."""
    rows = []
    for fault in faults:
        row = [fault]
        for seed_runs in runs.values():
            finds = [f for f in (r.first_find(fault) for r in seed_runs) if f is not None]
            triggered = sum(r.triggered(fault) for r in seed_runs)
            row.append(f"{len(finds)}/{len(seed_runs)} (trig. {triggered}); "
                       f"{_cell(_median([e for e, _ in finds]))} ep; {_cell(_median([m for _, m in finds]))} min")
        rows.append(row)
    return rows


@dataclass(frozen=True)
class Comparison:
    baseline: str
    measure: str
    aitester: list[float]
    other: list[float]
    seeds: list[int]

    @property
    def wins(self) -> int:
        return sum(a > b for a, b in zip(self.aitester, self.other))

    def cells(self) -> list[str]:
        w = stats.wilcoxon_signed_rank(self.aitester, self.other)
        delta = stats.cliffs_delta(self.aitester, self.other)
        a12 = stats.vargha_delaney_a12(self.aitester, self.other)
        return [self.baseline, self.measure, f"{np.median(self.aitester):.3g} vs {np.median(self.other):.3g}",
                f"{self.wins}/{len(self.seeds)}", f"{w.pvalue:.4g} ({w.n_nonzero} of {w.n_pairs} pairs differ)",
                f"{delta:+.3f} ({stats.cliffs_magnitude(delta)})", f"{a12:.3f} ({stats.a12_magnitude(a12)})"]


def comparisons(runs: Mapping[str, Sequence[SeedRun]]) -> list[Comparison]:
    """AITester against each baseline on the seeds both finished: distinct violations and faults found."""
    if AITESTER not in runs:
        return []
    mine = {r.seed: r for r in runs[AITESTER]}
    out = []
    for baseline, seed_runs in runs.items():
        if baseline == AITESTER:
            continue
        theirs = {r.seed: r for r in seed_runs}
        seeds = sorted(set(mine) & set(theirs))
        if len(seeds) < 2:
            continue
        for measure, value in (("distinct (state, constraint) violations", lambda r: len(r.violations)),
                               ("deep faults found", lambda r: len(r.found))):
            out.append(Comparison(baseline, measure, [float(value(mine[k])) for k in seeds],
                                  [float(value(theirs[k])) for k in seeds], seeds))
    return out


def target_lines(runs: Mapping[str, Sequence[SeedRun]], faults: Sequence[str],
                 compared: Sequence[Comparison]) -> list[str]:
    mine = runs.get(AITESTER, [])
    if not mine:
        return ["AITester has no finished run.", ""]
    n = len(mine)
    needed = int(np.ceil(TARGET_SEEDS * n))
    found_in = {f: sum(r.first_find(f) is not None for r in mine) for f in faults}
    missed = [f for f in faults if found_in[f] < needed]
    lines = [f"- Every deep fault found within the budget in at least {needed} of the {n} finished seeds (80 %; "
             f"the issue asks 8 of 10): "
             + ("**met**." if not missed else "**not met**: " + ", ".join(
                 f"{f} ({found_in[f]}/{n}, triggered in {sum(r.triggered(f) for r in mine)})" for f in missed)
                + ".")]
    versus_random = [c for c in compared if c.baseline == "random" and c.measure.startswith("distinct")]
    if versus_random:
        c = versus_random[0]
        a12 = stats.vargha_delaney_a12(c.aitester, c.other)
        delta = stats.cliffs_delta(c.aitester, c.other)
        met = c.wins >= int(np.ceil(TARGET_SEEDS * len(c.seeds))) and stats.cliffs_magnitude(delta) == "large" \
            and delta > 0
        lines.append(f"- More distinct violations than Random in at least 80 % of the seeds with a large effect: "
                     f"{'**met**' if met else '**not met**'} (more in {c.wins} of {len(c.seeds)} seeds, "
                     f"Cliff's delta {delta:+.3f}, A12 {a12:.3f}).")
    return lines + [""]


def survival_figure(runs: Mapping[str, Sequence[SeedRun]], n_faults: int) -> Figure:
    """Deep faults found vs episodes and vs vehicle minutes: per agent the median over seeds, IQR band."""
    fig = Figure(figsize=(14, 5))
    by_episode, by_time = fig.subplots(1, 2)
    for agent, seed_runs in runs.items():
        curves = [r.found_curve() for r in seed_runs]
        length = min(len(c) for _, c in curves)
        counts = np.array([c[:length] for _, c in curves], dtype=float)
        q1, median, q3 = np.percentile(counts, [25, 50, 75], axis=0)
        episodes = np.arange(length)
        line, = by_episode.plot(episodes, median, linewidth=2, drawstyle="steps-post",
                                label=f"{agent} (median of {len(seed_runs)} seeds)")
        by_episode.fill_between(episodes, q1, q3, step="post", alpha=0.2, color=line.get_color())
        horizon = min(m[-1] for m, _ in curves)
        grid = np.linspace(0.0, horizon, 200)
        at = np.array([[c[np.searchsorted(m, t, side="right") - 1] for t in grid] for m, c in curves],
                      dtype=float)
        q1, median, q3 = np.percentile(at, [25, 50, 75], axis=0)
        by_time.plot(grid, median, linewidth=2, drawstyle="steps-post", color=line.get_color(), label=agent)
        by_time.fill_between(grid, q1, q3, step="post", alpha=0.2, color=line.get_color())
    for ax, xlabel in ((by_episode, "episodes (test executions)"), (by_time, "vehicle minutes flown")):
        ax.set_xlabel(xlabel)
        ax.set_ylabel(f"deep faults found (of {n_faults})")
        ax.set_ylim(0, n_faults + 0.5)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    by_episode.set_title("Faults found vs episodes: median, interquartile band")
    by_time.set_title("Faults found vs vehicle time (to each agent's shortest run)")
    fig.tight_layout()
    return fig


def find_rates(runs: Mapping[str, Sequence[SeedRun]], faults: Sequence[str]) -> tuple[np.ndarray, list[list[str]]]:
    """Per fault (rows) and agent (columns): the share of seeds that found it, and the cell's label ``k/n`` with
    the median episodes to the first find."""
    shares = np.zeros((len(faults), len(runs)))
    labels = []
    for i, fault in enumerate(faults):
        row = []
        for j, seed_runs in enumerate(runs.values()):
            finds = [f[0] for f in (r.first_find(fault) for r in seed_runs) if f is not None]
            shares[i, j] = len(finds) / len(seed_runs)
            row.append(f"{len(finds)}/{len(seed_runs)}" + (f"\n{_cell(_median(finds))} ep" if finds else ""))
        labels.append(row)
    return shares, labels


def finds_figure(runs: Mapping[str, Sequence[SeedRun]], faults: Sequence[str]) -> Figure:
    """The per-fault table as a picture: the share of seeds that found each fault, per agent, with the median
    episodes to the first find."""
    shares, labels = find_rates(runs, faults)
    fig = Figure(figsize=(4.0 + 1.3 * len(runs), 0.5 * len(faults) + 1.5))
    ax = fig.subplots()
    image = ax.imshow(shares, cmap="Greens", vmin=0.0, vmax=1.0, aspect="auto")
    for i, row in enumerate(labels):
        for j, label in enumerate(row):
            ax.text(j, i, label, ha="center", va="center", fontsize=7,
                    color="white" if shares[i, j] > 0.6 else "black")
    ax.set_xticks(range(len(runs)), list(runs), rotation=30, ha="right")
    ax.set_yticks(range(len(faults)), faults, fontsize=8)
    fig.colorbar(image, ax=ax, label="share of seeds that found the fault")
    ax.set_title("Seeds that found each fault (k/n), median episodes to the first find", fontsize=10)
    fig.tight_layout()
    return fig


def violations_figure(runs: Mapping[str, Sequence[SeedRun]]) -> Figure:
    """Distinct (state, constraint) violations per seed: one box per agent, each seed a dot."""
    fig = Figure(figsize=(max(6, 1.6 * len(runs)), 4.5))
    ax = fig.subplots()
    names = list(runs)
    values = [[len(r.violations) for r in runs[a]] for a in names]
    ax.boxplot(values, tick_labels=names, showfliers=False)
    for i, v in enumerate(values, start=1):
        ax.scatter(np.full(len(v), i) + np.linspace(-0.08, 0.08, len(v)), v, s=14, zorder=3)
    ax.set_ylabel("distinct (state, constraint) violations per seed")
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def write_benchmark_report(experiment_dir: Path | str) -> Path:
    """Write ``report/report.md`` and its figures for a benchmark directory; returns report.md's path."""
    experiment_dir = Path(experiment_dir)
    record, runs, unfinished = load_runs(experiment_dir)
    faults = list(fault_table())
    out = experiment_dir / REPORT_DIR
    out.mkdir(exist_ok=True)
    agents = {a["name"]: a for a in record["agents"]}
    lines = [f"# Deep fault benchmark: {record['system']}, {record['episodes']} episodes per run, seeds "
             f"{', '.join(map(str, record['seeds']))}", "",
             f"All {len(faults)} deep faults of the embedded copter on; constraints "
             + ", ".join(f"`{c}`" for c in record["constraints"]) + ". Every episode is a training episode and a "
             "test execution (no evaluation phase): the budget is the same for every agent. A fault is **found** "
             "in an episode when one of the constraints faults.json lists for it fails in a sample taken while the "
             "simulator announced its effect active (`SIM fault <NAME> on`, aitester/src/aitester/benchmark.py); "
             "*triggered* counts the seeds whose runs activated the fault at all.", ""]
    lines += _table(["agent", "registered agent", "reward", "what it is", "finished seeds",
                     "episodes per hour (median over its runs)"],
                    [[n, a["agent"], a["reward"], a["about"], len(runs.get(n, [])),
                      _cell(_median([r.episodes_per_hour for r in runs.get(n, [])]), 4)] for n, a in agents.items()])
    lines += [f"**AITester** is `{BY_NAME[AITESTER].agent}` with the `{BY_NAME[AITESTER].reward}` reward; "
              "`aitester-paper` is the same agent with the paper's Eq. 1.", ""]
    if unfinished:
        lines += [f"Runs not finished (left out of every figure below): {', '.join(unfinished)}.", ""]
    runs = {n: r for n, r in runs.items() if r}
    if not runs:
        (out / "report.md").write_text("\n".join(lines + ["No run has finished yet."]) + "\n")
        return out / "report.md"
    lines += ["## Target", ""] + target_lines(runs, faults, comparisons(runs))
    lines += ["## Per fault: found in k of n seeds; median episodes and vehicle minutes to the first find", "",
              "Medians over the seeds that found the fault; `trig.` is the seeds in which it was triggered.", ""]
    lines += _table(["fault", *runs], fault_rows(runs, faults))
    save(finds_figure(runs, faults), out / "finds.png")
    lines += ["![deep faults found per agent](finds.png)", ""]
    save(survival_figure(runs, len(faults)), out / "survival.png")
    lines += ["## Survival curves", "", "![faults found vs episodes and vehicle time](survival.png)", ""]
    seeds = sorted({r.seed for seed_runs in runs.values() for r in seed_runs})
    per_seed = {n: {r.seed: r for r in seed_runs} for n, seed_runs in runs.items()}
    lines += ["## Per seed: distinct (state, constraint) violations / deep faults found", ""]
    lines += _table(["seed", *runs], [[k] + [f"{len(per_seed[n][k].violations)} / {len(per_seed[n][k].found)}"
                                             if k in per_seed[n] else "–" for n in runs] for k in seeds])
    save(violations_figure(runs), out / "violations.png")
    lines += ["![distinct violations per seed](violations.png)", ""]
    compared = comparisons(runs)
    if compared:
        lines += ["## AITester against each baseline, paired by seed", "",
                  "Two-sided Wilcoxon signed-rank test on the per-seed values (zero differences dropped), Cliff's "
                  "delta (positive: AITester larger; Romano et al.'s labels) and Vargha-Delaney A12 (the chance "
                  "AITester's value is the larger; Vargha & Delaney's labels).", ""]
        lines += _table(["baseline", "measure", "median AITester vs baseline", "AITester larger in",
                         "Wilcoxon p", "Cliff's delta", "A12"], [c.cells() for c in compared])
    report = out / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return report
