"""The effectiveness experiment on the deep fault benchmark (issue 9 part 5): every agent, the same episode budget,
several seeds, and which deep faults each one finds, how soon, and how many distinct violations.

``aitester experiment --benchmark deep`` flies every agent of :data:`AGENTS` on the embedded copter with every
deep fault of uav-sim switched on (``DEEP_FAULTS``), judged by ``ArduCopter.ocl``, ``ArduCopter-faults.ocl`` and
``deep-faults.ocl`` together. One (agent, seed) run is one :class:`aitester.tasks.Task` (its own gateway and
vehicle), so the runs go one after another, in parallel local processes, or on Ray, with the same results.

In testing every training episode is a test execution, so the budget is the training episodes and nothing else:
there is no evaluation phase. Every agent of one seed flies episode ``i`` from the same reset seed.

**When a fault is found** (the ground truth). Some constraints that expose a deep fault also fail in fault-free
flights (shared-models/README.md, "Deep faults": D01, D02, D08, D10), and an agent that adapts cannot fly a
fault-free twin of its episode, so a failing listed constraint alone does not say the fault was found. The
simulator announces when each deep fault's effect is active (STATUSTEXT ``SIM fault <NAME> on`` / ``off``, from
the first physics step its condition holds until ``ANNOUNCE_HOLD`` = 1 s after the last: the vehicle's answer to
an effect outlasts it by about that), as Magma's canaries report a triggered bug; the agents never observe it. A
fault is **found** in an episode when one of the constraints ``faults.json`` lists for it fails in a sample
taken while the simulator had announced it active. Episode, vehicle time and wall time of the first find are
counted from the run's start.

Layout of the experiment directory: ``benchmark.json``, one run directory per task ``<agent>/seed-<k>/``
(Contract 4, with ``finds.json``: what :func:`judge_run` made of it), and ``report/`` (:mod:`aitester.report_benchmark`).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import re
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

from aitester.config import SHARED_MODELS, RunConfig, relative_to_repo, system_files
from aitester.results import EPISODES_CSV, Run, StepRecord, read_run
from aitester.tasks import Task, run_tasks

BENCHMARKS = ("deep",)
SYSTEM = "ArduCopter"
DEEP_CONSTRAINTS = SHARED_MODELS / SYSTEM / "deep-faults.ocl"
FAULTS_TABLE = SHARED_MODELS / SYSTEM / "faults.json"
BENCHMARK_FILE = "benchmark.json"
FINDS_FILE = "finds.json"
DEFAULT_EPISODES = 200
DEFAULT_SEEDS = tuple(range(1, 11))
TASK_CPUS = 1.0
"""CPUs one run keeps busy: its Python process, the simulator and the gateway's JVM take turns (lockstep)."""
TASK_MEMORY_MB = 1536
"""Memory of one run: Python with torch, the JVM and the simulator (about 1 GB resident together)."""

ANNOUNCEMENT = re.compile(r"(?P<t>-?\d+(?:\.\d+)?) s \w+: SIM fault (?P<fault>[A-Z0-9_]+) (?P<edge>on|off)")
"""An announcement in steps.csv's ``autopilot`` column (:func:`aitester.results.format_statustexts`)."""
TIME_RESOLUTION = 0.1
"""Vehicle seconds of the autopilot column's stamps (``%.1f``): a sample within half of it of an announced
interval's end is inside it."""


@dataclass(frozen=True)
class BenchmarkAgent:
    """One tester of the benchmark: a registered agent, the reward it learns from and hyperparameters."""

    name: str
    """its name in the benchmark (directory and report)."""
    agent: str
    """the registered agent (``aitester.agents``)."""
    reward: str
    """``novelty`` or ``paper`` (:mod:`aitester.reward`); what the agents that do not learn are paid changes
    nothing they do."""
    about: str
    core: bool = True
    """one of the comparisons the target is about (AITester and the baselines of the method); the others (the SB3
    agents) are flown after every core run, so that a benchmark cut short has the core comparison whole."""
    exploration: str | None = None
    """how a ``dqn-lstm`` agent's epsilon falls over the budget, one of :data:`EXPLORATIONS`."""


EXPLORATIONS = ("tenth-exponential", "budget-linear", "tenth-exponential-correct", "budget-linear-correct")
"""How the benchmark's DQN agents explore (:func:`exploration_hyperparameters`): ``tenth-exponential``, epsilon
decaying exponentially with a constant of a tenth of the episode budget (the experiment's scaling of Table 3:
epsilon 0.09 at episode 50 of 200, 0.017 at 100); ``budget-linear``, epsilon falling linearly from 1 to its floor
at the run's last episode, so that exploration lasts the whole test budget; ``-correct``, either with the random
actions drawn from the events correct in the current state (``explore_correct_events``)."""


def exploration_hyperparameters(exploration: str, episodes: int) -> dict:
    """The ``DQNArgs`` fields that give a run of ``episodes`` episodes the exploration ``exploration``."""
    if exploration not in EXPLORATIONS:
        raise ValueError(f"exploration {exploration!r}: expected one of {EXPLORATIONS}")
    schedule, correct = exploration.removesuffix("-correct"), exploration.endswith("-correct")
    if schedule == "tenth-exponential":
        from aitester.experiment import SHORT_BUDGET_EPSILON_DECAY_SHARE
        fields = {"epsilon_decay": max(1.0, SHORT_BUDGET_EPSILON_DECAY_SHARE * episodes)}
    else:
        fields = {"epsilon_schedule": "linear", "epsilon_floor_episode": max(1, episodes - 1)}
    return {**fields, "explore_correct_events": True} if correct else fields


AITESTER = "aitester"
AGENTS = (
    BenchmarkAgent(AITESTER, "dqn-lstm", "novelty", "AITester: the paper's DQN+LSTM with the guided (novelty) reward",
                   exploration="tenth-exponential"),
    BenchmarkAgent("random", "random", "paper", "Random over all events (the paper's baseline)"),
    BenchmarkAgent("aitester-paper", "dqn-lstm", "paper", "the paper's DQN+LSTM with its Eq. 1 reward, as published",
                   exploration="tenth-exponential"),
    BenchmarkAgent("masked-random", "masked-random", "paper", "Random over the events correct in the state"),
    BenchmarkAgent("falsifier", "falsifier", "novelty", "(1+1) EA over event sequences guided by the margins"),
    BenchmarkAgent("sb3-dqn", "sb3-dqn", "novelty", "Stable-Baselines3 DQN through the registry, guided reward",
                   core=False),
    BenchmarkAgent("sb3-qrdqn", "sb3-qrdqn", "novelty", "SB3-contrib QR-DQN through the registry, guided reward",
                   core=False),
    BenchmarkAgent("sb3-recurrentppo", "sb3-recurrentppo", "novelty",
                   "SB3-contrib RecurrentPPO (LSTM policy) through the registry, guided reward", core=False),
)
"""The benchmark's testers, in the order of the report (and of a seed's runs)."""
EXPLORATION_VARIANTS = (
    BenchmarkAgent("aitester-budget-linear", "dqn-lstm", "novelty",
                   "AITester with epsilon falling linearly to its floor at the last episode", exploration="budget-linear"),
    BenchmarkAgent("aitester-correct", "dqn-lstm", "novelty",
                   "AITester exploring among the events correct in the state", exploration="tenth-exponential-correct"),
    BenchmarkAgent("aitester-budget-linear-correct", "dqn-lstm", "novelty",
                   "AITester exploring among the correct events, epsilon falling linearly to the last episode",
                   exploration="budget-linear-correct"),
)
"""AITester with another exploration, flown when named (``--agents``): the candidates of the exploration decided
on development seeds (docs/results/deep-benchmark/README.md)."""
BY_NAME = {a.name: a for a in (*AGENTS, *EXPLORATION_VARIANTS)}


def deep_faults() -> tuple[str, ...]:
    from uav_sim.vehicles.copter.faults import DEEP_FAULTS
    return tuple(f.name for f in DEEP_FAULTS)


def fault_table() -> dict[str, tuple[str, ...]]:
    """Deep fault -> the constraints faults.json lists for it."""
    table = json.loads(FAULTS_TABLE.read_text())["faults"]
    return {name: tuple(table[name]["constraints"]) for name in deep_faults()}


def benchmark_config(run_dir: Path, agent: BenchmarkAgent, seed: int, episodes: int) -> RunConfig:
    """The run of ``agent`` on the deep benchmark: all deep faults, the three constraint files, training only."""
    model, constraints = system_files(SYSTEM)
    hyperparameters = exploration_hyperparameters(agent.exploration, episodes) if agent.exploration else {}
    return RunConfig(run_dir=run_dir, phase="train", agent=agent.agent, episodes=episodes, seed=seed, model=model,
                     constraints=(*constraints, DEEP_CONSTRAINTS), faults=deep_faults(),
                     hyperparameters=hyperparameters, reward=agent.reward, resume=(run_dir / EPISODES_CSV).exists(),
                     tensorboard=False, progress=False)


def fly_run(agent: BenchmarkAgent, seed: int, episodes: int, directory: Path) -> Path:
    """One task: train ``agent`` for ``episodes`` episodes into ``directory`` (resuming what is there), then
    judge the run (``finds.json``)."""
    from aitester.train import train
    train(benchmark_config(Path(directory), agent, seed, episodes))
    write_finds(directory)
    return Path(directory)


def tasks(agents: Sequence[BenchmarkAgent], seeds: Sequence[int], episodes: int) -> list[Task]:
    """One task per (agent, seed): the core agents seed by seed (the agents of a seed in the order given), then
    the others seed by seed, so that a run cut short leaves whole seeds of the core comparison, paired."""
    ordered = [(a, k) for core in (True, False) for k in seeds for a in agents if a.core == core]
    return [Task(f"{a.name}/seed-{k}", functools.partial(fly_run, a, k, episodes), cpus=TASK_CPUS,
                 memory_mb=TASK_MEMORY_MB) for a, k in ordered]


def merge_record(record: dict, path: Path) -> dict:
    """The benchmark record of ``path`` with the agents and seeds of ``record`` added (the same budget only):
    a benchmark may be flown in stages, a few agents at a time, into one directory."""
    if not path.is_file():
        return record
    old = json.loads(path.read_text())
    if old["episodes"] != record["episodes"]:
        raise ValueError(f"{path}: this benchmark flies {old['episodes']} episodes per run, not {record['episodes']}; "
                         f"use another directory for another budget")
    names = {a["name"] for a in old["agents"]}
    return {**old, "agents": old["agents"] + [a for a in record["agents"] if a["name"] not in names],
            "seeds": old["seeds"] + [k for k in record["seeds"] if k not in old["seeds"]]}


def run_benchmark(experiment_dir: Path, *, seeds: Sequence[int] = DEFAULT_SEEDS,
                  episodes: int = DEFAULT_EPISODES, agents: Sequence[str] | None = None, parallel: int = 1,
                  ray: str | None = None) -> Path:
    """Fly every (agent, seed) run that is not finished and write the report of every run in the directory
    (earlier stages' agents included); returns report.md's path."""
    chosen = [BY_NAME[a] for a in agents] if agents else list(AGENTS)
    experiment_dir = Path(experiment_dir)
    experiment_dir.mkdir(parents=True, exist_ok=True)
    model, constraints = system_files(SYSTEM)
    record = {"benchmark": "deep", "system": SYSTEM, "model": relative_to_repo(model),
              "constraints": [relative_to_repo(c) for c in (*constraints, DEEP_CONSTRAINTS)],
              "faults": list(deep_faults()), "episodes": episodes, "seeds": list(seeds),
              "agents": [dataclasses.asdict(a) for a in chosen], "phases": ["train"],
              "found": "a listed constraint fails in a sample while the simulator announces the fault active",
              "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    record = merge_record(record, experiment_dir / BENCHMARK_FILE)
    (experiment_dir / BENCHMARK_FILE).write_text(json.dumps(record, indent=2) + "\n")
    print(f"benchmark {experiment_dir}: {len(chosen)} agents x {len(seeds)} seeds x {episodes} episodes", flush=True)
    run_tasks(experiment_dir, tasks(chosen, seeds, episodes), ray=ray, parallel=parallel)
    from aitester.report_benchmark import write_benchmark_report
    return write_benchmark_report(experiment_dir)


# -- the judge ------------------------------------------------------------------------------------------------

def announced_intervals(steps: Iterable[StepRecord]) -> dict[str, list[tuple[float, float]]]:
    """Per fault, the vehicle-time intervals of one episode during which the simulator announced it active
    (an interval still open at the episode's end runs to infinity)."""
    opened: dict[str, float] = {}
    intervals: dict[str, list[tuple[float, float]]] = defaultdict(list)
    for step in steps:
        for m in ANNOUNCEMENT.finditer(step.autopilot):
            t, fault = float(m["t"]), m["fault"]
            if m["edge"] == "on":
                opened.setdefault(fault, t)
            elif fault in opened:
                intervals[fault].append((opened.pop(fault), t))
    for fault, t in opened.items():
        intervals[fault].append((t, math.inf))
    return dict(intervals)


def _inside(t: float, intervals: Sequence[tuple[float, float]]) -> bool:
    slack = TIME_RESOLUTION / 2
    return any(lo - slack <= t <= hi + slack for lo, hi in intervals)


@dataclass(frozen=True)
class EpisodeFinds:
    episode: int
    vehicle_s: float
    """vehicle seconds the episode flew (its last step's vehicle time: the simulator restarts at 0 each reset)."""
    wall_s: float
    found: tuple[str, ...]
    """deep faults found in it."""
    triggered: tuple[str, ...]
    """deep faults the simulator announced active in it (found or not)."""
    violations: tuple[tuple[str, str], ...]
    """(state, constraint) pairs violated in it."""


def judge_episode(episode: int, steps: Sequence[StepRecord], samples: Iterable, table: Mapping[str, Sequence[str]],
                  wall_s: float) -> EpisodeFinds:
    """What one episode found: ``samples`` are its :class:`aitester.results.SampleRecord`."""
    intervals = announced_intervals(steps)
    found = set()
    for sample in samples:
        if sample.t_vehicle is None or not sample.failed:
            continue
        for fault, listed in table.items():
            if fault not in found and fault in intervals and set(listed) & set(sample.failed) \
                    and _inside(sample.t_vehicle, intervals[fault]):
                found.add(fault)
    violations = {(s.next_state, c) for s in steps if s.correct for c in s.failed}
    return EpisodeFinds(episode, max((s.t_vehicle for s in steps), default=0.0), wall_s,
                        tuple(f for f in table if f in found), tuple(f for f in table if f in intervals),
                        tuple(sorted(violations)))


def judge_run(run: Run, table: Mapping[str, Sequence[str]] | None = None) -> list[EpisodeFinds]:
    """Every completed episode of a run, judged (module docstring)."""
    table = fault_table() if table is None else table
    steps: dict[int, list[StepRecord]] = defaultdict(list)
    for s in run.steps:
        steps[s.episode].append(s)
    samples = defaultdict(list)
    for sample in run.iter_samples():
        if sample.failed:
            samples[sample.episode].append(sample)
    return [judge_episode(e.episode, sorted(steps[e.episode], key=lambda s: s.step), samples[e.episode], table,
                          e.t_wall)
            for e in sorted(run.episodes, key=lambda e: e.episode)]


def write_finds(run_dir: Path) -> Path:
    """Judge the run in ``run_dir`` and write its ``finds.json``."""
    finds = judge_run(read_run(run_dir))
    path = Path(run_dir) / FINDS_FILE
    path.write_text(json.dumps([dataclasses.asdict(f) for f in finds]) + "\n")
    return path


def read_finds(run_dir: Path) -> list[EpisodeFinds]:
    """The run's judged episodes: its ``finds.json``, written first if missing or older than its episodes (a
    published benchmark keeps only the finds: without the run's files they are what there is)."""
    run_dir = Path(run_dir)
    path = run_dir / FINDS_FILE
    episodes = run_dir / EPISODES_CSV
    if not path.is_file() or (episodes.is_file() and path.stat().st_mtime < episodes.stat().st_mtime):
        write_finds(run_dir)
    return [EpisodeFinds(r["episode"], r["vehicle_s"], r["wall_s"], tuple(r["found"]), tuple(r["triggered"]),
                         tuple(tuple(v) for v in r["violations"])) for r in json.loads(path.read_text())]
