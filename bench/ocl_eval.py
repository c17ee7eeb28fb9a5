"""OCL evaluation throughput of the model handler: samples per second and microseconds per constraint.

Runs on the published ArduCopter model and its 48 constraints (``<repo>/../shared/reference``), or on the
``--model`` and ``--constraints`` given (repeat ``--constraints`` for several files), with the jar Maven built
(it builds nothing). Side by side, in one run:

* ``jvm parsed-once``   — inside the JVM, constraints parsed once and evaluated per sample (verdicts only);
* ``jvm parsed-once+margins`` — the same with each constraint's signed margin computed beside its verdict (what
  the gateway answers); each sample is also evaluated for its verdicts alone, timed apart, and the margin cost is
  the ratio of the two times in that one run (interleaved, so under the same load; target <= 1.5x);
* ``jvm rebuild``       — inside the JVM, evaluator rebuilt and constraints re-parsed for every sample (what the
  published toolset did);
* ``py4j evaluate``     — one gateway call per sample, from Python (verdicts and margins);
* ``py4j evaluateBatch``— one gateway call per window of 6 samples (a 3 s action window sampled at 2 Hz).

It also reports the gateway's start-up time (process start to the first answer) and the JVM heap before and
after >= 10^6 constraint evaluations. The last line is ``samples_per_s=<n>`` (through py4j, batched).
Usage: ``.venv/bin/python bench/ocl_eval.py [--seed 1] [--model M.uml --constraints C.ocl ...]``.
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
JAR = REPO / "model-handler" / "target" / "model-handler.jar"
PUBLISHED = REPO.parent / "shared" / "reference" / "uast-toolset" / "ModelHandler"
MODEL = PUBLISHED / "models" / "ArduCopter-DM.uml"
CONSTRAINTS = PUBLISHED / "constraints" / "copter-constraints.ocl"
WINDOW = 6


def jvm_bench(model: Path, constraints: list[Path], samples: int, flag: str | None, seed: int) -> dict:
    cmd = ["java", "-jar", str(JAR), "bench", "--model", str(model)]
    for c in constraints:
        cmd += ["--constraints", str(c)]
    cmd += ["--samples", str(samples), "--seed", str(seed)] + ([flag] if flag else [])
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        raise SystemExit(f"bench failed ({proc.returncode}): {' '.join(cmd)}\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def random_sample(keys: list[str], rng: random.Random) -> dict[str, float]:
    return {k: (rng.uniform(-50, 150) if rng.random() < 0.125 else rng.uniform(-5, 35)) for k in keys}


def py4j_bench(model: Path, constraints: list[Path], samples: int, warmup: int, seed: int) -> tuple[dict, dict, int, float]:
    sys.path.insert(0, str(REPO / "aitester" / "src"))
    from aitester.gateway import ModelGateway

    rng = random.Random(seed)
    t0 = time.perf_counter()
    with ModelGateway(model, constraints) as gw:
        d = gw.describe()
        startup_s = time.perf_counter() - t0
        keys = [o["key"] for o in d["observations"]]
        states = [s["name"] for s in d["states"]]
        applicable = {s: sum(1 for c in d["constraints"] if not c["states"] or s in c["states"]) for s in states}
        pool = [random_sample(keys, rng) for _ in range(512)]
        for i in range(warmup):  # JIT the evaluation path: C2 needs thousands of calls on 2 busy cores
            gw.evaluate(states[i % len(states)], pool[i % len(pool)])
        t0 = time.perf_counter()
        evaluations = 0
        for i in range(samples):
            state = states[i % len(states)]
            gw.evaluate(state, pool[i % len(pool)])
            evaluations += applicable[state]
        single_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        batch_evaluations = 0
        for i in range(0, samples, WINDOW):
            state = states[(i // WINDOW) % len(states)]
            window = [pool[(i + j) % len(pool)] for j in range(WINDOW)]
            gw.evaluate_batch(state, window)
            batch_evaluations += applicable[state] * WINDOW
        batch_s = time.perf_counter() - t0
    n_batch = (samples + WINDOW - 1) // WINDOW * WINDOW
    single = {"mode": "py4j evaluate", "samples": samples, "seconds": single_s, "samples_per_s": samples / single_s,
              "us_per_constraint": single_s * 1e6 / evaluations}
    batch = {"mode": f"py4j evaluateBatch({WINDOW})", "samples": n_batch, "seconds": batch_s,
             "samples_per_s": n_batch / batch_s, "us_per_constraint": batch_s * 1e6 / batch_evaluations}
    return single, batch, len(d["constraints"]), startup_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--samples", type=int, default=60000, help="samples for the parsed-once JVM run")
    parser.add_argument("--rebuild-samples", type=int, default=40, help="samples for the rebuild JVM run")
    parser.add_argument("--py4j-samples", type=int, default=6000)
    parser.add_argument("--py4j-warmup", type=int, default=10000, help="gateway calls before the py4j timing")
    parser.add_argument("--model", type=Path, default=MODEL)
    parser.add_argument("--constraints", type=Path, action="append",
                        help=f"a constraint file; repeat for several (default {CONSTRAINTS})")
    args = parser.parse_args()
    constraints = args.constraints or [CONSTRAINTS]
    if not JAR.exists():
        raise SystemExit(f"{JAR} is missing: build it with mvn -B -q -f model-handler/pom.xml package -DskipTests")
    for f in (args.model, *constraints):
        if not f.is_file():
            raise SystemExit(f"{f} does not exist (the published fixture lies in {PUBLISHED}; "
                             "or pass --model and --constraints)")
    files = " + ".join(f"{f.name} ({f.stat().st_size} B)" for f in (args.model, *constraints))
    print(f"fixture: {files}, seed {args.seed}", flush=True)
    rows = []
    for label, samples, flag in (("jvm parsed-once", args.samples, None), ("jvm rebuild", args.rebuild_samples, "--rebuild"),
                                 ("jvm parsed-once+margins", args.samples, "--margins")):
        print(f"running {label}: {samples} samples over every flattened state", flush=True)
        row = jvm_bench(args.model, constraints, samples, flag, args.seed)
        row["mode"] = label
        rows.append(row)
    print(f"running py4j: {args.py4j_samples} samples, one call each, then in windows of {WINDOW}", flush=True)
    single, batch, n_constraints, startup_s = py4j_bench(args.model, constraints, args.py4j_samples, args.py4j_warmup, args.seed)
    rows += [single, batch]
    print(f"\n{'mode':28} {'samples':>8} {'seconds':>8} {'samples/s':>10} {'us/constraint':>14}")
    for r in rows:
        print(f"{r['mode']:28} {r['samples']:>8} {r['seconds']:>8.2f} {r['samples_per_s']:>10.1f} "
              f"{r['us_per_constraint']:>14.2f}")
    parsed, rebuilt, margins = rows[0], rows[1], rows[2]
    print(f"\ngateway start-up (JVM start to the first describe answer): {startup_s:.2f} s")
    print(f"constraints: {n_constraints}; parsed-once vs rebuild: {parsed['samples_per_s'] / rebuilt['samples_per_s']:.0f}x")
    print(f"margin cost: verdicts + margins take {margins['seconds'] / margins['verdicts_alone_seconds']:.2f}x the "
          "time of verdicts alone, sample by sample in the same run (target <= 1.5x)")
    print(f"heap over {parsed['evaluations']} constraint evaluations (after GC): "
          f"before {parsed['heap_before_mb']:.1f} MB, after {parsed['heap_after_mb']:.1f} MB")
    if parsed["evaluations"] < 1_000_000:
        print(f"note: fewer than 10^6 evaluations; raise --samples (now {args.samples})")
    print(f"samples_per_s={batch['samples_per_s']:.0f}")


if __name__ == "__main__":
    main()
