"""RQ1 of several runs side by side, counted as the report counts it, and the sampling defects that inflate it.

Per flight state: the samples, the OCL violations (failing constraint evaluations over all samples) and the
distinct constraints violated (``aitester.report.sample_tally``); then, per run, the sample instants recorded
more than once in an episode (a verb that blocked, sampled once per missed period at one vehicle time) and the
windows whose first sample equals the previous window's last in every key (a sample taken before the new
command acted, judged against the next state). Made to compare one fixed-seed run flown before and after the
sampling fixes (docs/results/sampling-before-after/README.md); the runs should share agent, seed and faults.

Usage: ``.venv/bin/python bench/rq1_side_by_side.py NAME=RUN_DIR NAME=RUN_DIR ...``. The last line is
``repeated_instants=<n>,<n>,...`` (one per run, in the order given).
"""

from __future__ import annotations

import argparse
from collections import Counter, defaultdict
from pathlib import Path

from aitester.report import sample_tally
from aitester.results import Run, read_run


def sampling_defects(run: Run) -> tuple[int, int, int]:
    """(sample instants recorded again within an episode, window boundaries whose first sample equals the
    previous window's last, window boundaries)."""
    instants: Counter[tuple[int, float]] = Counter()
    windows: dict[tuple[int, int], list[dict]] = defaultdict(list)
    for s in run.iter_samples():
        instants[(s.episode, s.t_vehicle)] += 1
        windows[(s.episode, s.step)].append(s.sample)
    keys = sorted(windows)
    boundaries = [(a, b) for a, b in zip(keys, keys[1:]) if a[0] == b[0]]
    repeats = sum(windows[a][-1] == windows[b][0] for a, b in boundaries)
    return sum(n - 1 for n in instants.values()), repeats, len(boundaries)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", metavar="NAME=RUN_DIR")
    args = parser.parse_args()
    names, runs = [], []
    for arg in args.runs:
        name, _, directory = arg.partition("=")
        names.append(name)
        runs.append(read_run(Path(directory)))
    tallies = [sample_tally(r) for r in runs]
    paths = [[e.path for e in sorted(r.episodes, key=lambda e: e.episode)] for r in runs]
    print(f"episodes: {', '.join(f'{n} {len(p)}' for n, p in zip(names, paths))}; episodes flying the same path "
          f"in every run: {sum(len(set(flown)) == 1 for flown in zip(*paths))}")
    print()
    print("| state | " + " | ".join(f"samples {n}" for n in names) + " | "
          + " | ".join(f"OCL violations {n}" for n in names) + " | "
          + " | ".join(f"unique violations {n}" for n in names) + " |")
    print("|---" * (1 + 3 * len(names)) + "|")
    totals = [[0, 0, set()] for _ in runs]
    for state in sorted(set().union(*tallies)):
        cells = [t.get(state) for t in tallies]
        counts = [(c.samples, sum(c.failed.values()), set(c.failed)) if c else (0, 0, set()) for c in cells]
        for total, (samples, violations, unique) in zip(totals, counts):
            total[0] += samples
            total[1] += violations
            total[2] |= {(state, u) for u in unique}
        if any(v for _, v, _ in counts):
            print(f"| {state} | " + " | ".join(str(s) for s, _, _ in counts) + " | "
                  + " | ".join(str(v) for _, v, _ in counts) + " | "
                  + " | ".join(", ".join(sorted(u)) or "-" for _, _, u in counts) + " |")
    print("| **all states** | " + " | ".join(str(t[0]) for t in totals) + " | "
          + " | ".join(str(t[1]) for t in totals) + " | "
          + " | ".join(f"{len(t[2])} (state, constraint)" for t in totals) + " |")
    print()
    defects = [sampling_defects(r) for r in runs]
    for name, (repeated, same, boundaries), total in zip(names, defects, totals):
        print(f"{name}: {repeated} of {total[0]} samples repeat an instant of their episode; {same} of {boundaries} "
              f"windows start with the previous window's last sample")
    print("repeated_instants=" + ",".join(str(d[0]) for d in defects))


if __name__ == "__main__":
    main()
