"""The deep fault benchmark's judge and report on hand-built run directories (every number below is worked out
by hand from the runs built here), Vargha-Delaney A12 against its definition, and the command line."""

from __future__ import annotations

import itertools
import json
import random
from pathlib import Path

import pytest

from aitester import stats
from aitester.benchmark import (AGENTS, BENCHMARK_FILE, BY_NAME, announced_intervals, judge_run, merge_record,
                                read_finds, tasks)
from aitester.cli import build_parser
from aitester.report_benchmark import comparisons, find_rates, load_runs, write_benchmark_report
from aitester.results import EpisodeRecord, RunWriter, StepRecord, read_run
from aitester.tasks import DONE_FILE


def on_off(fault: str, on: float, off: float | None = None) -> str:
    text = f"{on:.1f} s DEBUG: SIM fault {fault} on"
    return text if off is None else text + f" | {off:.1f} s DEBUG: SIM fault {fault} off"


def step(episode: int, number: int, next_state: str, t_end: float, autopilot: str = "",
         failed: tuple[str, ...] = ()) -> StepRecord:
    return StepRecord(episode, number, "Armed", 0, "event", True, next_state, 1.0, failed, (), "DONE", t_end, 0.1,
                      "done", autopilot)


def write_run(directory: Path, episodes: list[list[tuple[str, float, str, list[tuple[float, tuple[str, ...]]]]]]):
    """A finished benchmark run: per episode, its steps as (next state, vehicle time at the step's end,
    autopilot column, [(sample time, failed constraints)])."""
    with RunWriter(directory, {"agent": "test", "seed": 1}) as writer:
        for e, steps in enumerate(episodes):
            for k, (state, t_end, autopilot, samples) in enumerate(steps):
                failed = tuple(sorted({c for _, f in samples for c in f}))
                writer.write_step(step(e, k, state, t_end, autopilot, failed))
                writer.write_samples(e, k, state, [{} for _ in samples],
                                     [{"failed": f, "undefined": ()} for _, f in samples],
                                     t_vehicle=[t for t, _ in samples])
            writer.write_episode(EpisodeRecord(e, 0.0, len(steps), "truncated", ("Armed",), (), 1.0, e))
    (directory / DONE_FILE).write_text("{}\n")


NOTHING = [("Climb", 60.0, "", [(30.0, ())])]


@pytest.fixture
def benchmark(tmp_path: Path) -> Path:
    """AITester and Random on three seeds (see the test for what each run found)."""
    exp = tmp_path / "bench"
    agents = [BY_NAME["aitester"], BY_NAME["random"]]
    exp.mkdir()
    (exp / BENCHMARK_FILE).write_text(json.dumps({
        "benchmark": "deep", "system": "ArduCopter", "constraints": ["a.ocl"], "episodes": 2, "seeds": [1, 2, 3],
        "agents": [{"name": a.name, "agent": a.agent, "reward": a.reward, "about": a.about} for a in agents]}))
    ceiling_found = [("Climb", 60.0, on_off("CLIMB_CEILING", 2.0, 5.0), [(3.0, ("D06_climb_not_sinking",))])]
    sink_found = [("Climb", 60.0, "", [(10.0, ())]),
                  ("PositionHold", 120.0, on_off("POSHOLD_ENTRY_SINK", 70.0), [(90.0, ("D01_poshold_climb_rate",))])]
    ceiling_outside = [("Climb", 60.0, on_off("CLIMB_CEILING", 2.0, 5.0), [(8.0, ("D06_climb_not_sinking",))])]
    d01_untriggered = [("PositionHold", 60.0, "", [(30.0, ("D01_poshold_climb_rate",))])]
    write_run(exp / "aitester" / "seed-1", [ceiling_found, sink_found])
    write_run(exp / "aitester" / "seed-2", [NOTHING, ceiling_found])
    write_run(exp / "aitester" / "seed-3", [ceiling_outside, NOTHING])
    write_run(exp / "random" / "seed-1", [NOTHING, NOTHING])
    write_run(exp / "random" / "seed-2", [d01_untriggered, NOTHING])
    write_run(exp / "random" / "seed-3", [NOTHING, NOTHING])
    return exp


def test_announcements_become_intervals_and_one_left_open_runs_to_the_end():
    steps = [step(0, 0, "Climb", 10.0, on_off("CLIMB_CEILING", 2.0) + " | 3.0 s INFO: Arming motors"),
             step(0, 1, "Climb", 20.0, "12.5 s DEBUG: SIM fault CLIMB_CEILING off | 14.0 s DEBUG: SIM fault "
                                       "CLIMB_CEILING on | 15.0 s DEBUG: SIM fault BATT_VOLT_DRIFT on")]
    assert announced_intervals(steps) == {"CLIMB_CEILING": [(2.0, 12.5), (14.0, float("inf"))],
                                          "BATT_VOLT_DRIFT": [(15.0, float("inf"))]}


def test_a_fault_is_found_only_by_its_constraint_failing_while_it_is_announced(tmp_path):
    table = {"CLIMB_CEILING": ("D06_climb_not_sinking",), "POSHOLD_ENTRY_SINK": ("D01_poshold_climb_rate",)}
    write_run(tmp_path / "run", [
        [("Climb", 10.0, on_off("CLIMB_CEILING", 2.0, 5.0), [(5.04, ("D06_climb_not_sinking",))])],  # within 0.05
        [("Climb", 10.0, on_off("CLIMB_CEILING", 2.0, 5.0), [(5.1, ("D06_climb_not_sinking",))])],   # after it
        [("Climb", 10.0, on_off("CLIMB_CEILING", 2.0, 5.0), [(3.0, ("D01_poshold_climb_rate",))])],  # not its own
        [("PositionHold", 10.0, on_off("CLIMB_CEILING", 2.0), [(3.0, ("D01_poshold_climb_rate",))])]])
    finds = judge_run(read_run(tmp_path / "run"), table)
    assert [f.found for f in finds] == [("CLIMB_CEILING",), (), (), ()]
    assert [f.triggered for f in finds] == [("CLIMB_CEILING",)] * 4
    assert finds[3].violations == (("PositionHold", "D01_poshold_climb_rate"),)
    assert [f.vehicle_s for f in finds] == [10.0] * 4


def test_finds_are_kept_beside_the_run_and_judged_again_once_the_run_has_grown(benchmark):
    run = benchmark / "aitester" / "seed-1"
    first = read_finds(run)
    assert (run / "finds.json").is_file() and [f.found for f in first] == [("CLIMB_CEILING",), ("POSHOLD_ENTRY_SINK",)]
    (run / "finds.json").write_text("[]\n")  # newer than the run: kept as it is
    assert read_finds(run) == []
    (run / "finds.json").write_text(json.dumps([{"episode": 0, "vehicle_s": 6.0, "wall_s": 1.0, "found": ["X"],
                                                 "triggered": ["X"], "violations": [["Climb", "D06"]]}]))
    for name in ("episodes.csv", "steps.csv", "samples.csv"):  # a published benchmark keeps only the finds
        (run / name).unlink()
    assert [(f.found, f.violations) for f in read_finds(run)] == [(("X",), (("Climb", "D06"),))]


def test_the_report_counts_finds_episodes_minutes_and_violations_per_seed(benchmark):
    report = write_benchmark_report(benchmark).read_text()
    rows = {line.split(" | ")[0].strip("| "): line for line in report.splitlines() if line.startswith("| ")}
    # CLIMB_CEILING: found by AITester in seed 1 (episode 1, after 1 vehicle minute) and seed 2 (episode 2, after
    # 2 minutes), triggered in all three (seed 3 failed D06 after the announced interval)
    assert "| 2/3 (trig. 3); 1.5 ep; 1.5 min | 0/3 (trig. 0); – ep; – min |" in rows["CLIMB_CEILING"]
    # POSHOLD_ENTRY_SINK: seed 1, episode 2, after 1 + 2 vehicle minutes; Random's untriggered D01 failure is no find
    assert "| 1/3 (trig. 1); 2 ep; 3 min | 0/3 (trig. 0); – ep; – min |" in rows["POSHOLD_ENTRY_SINK"]
    # distinct (state, constraint) violations / faults found
    assert rows["1"] == "| 1 | 2 / 2 | 0 / 0 |"
    assert rows["2"] == "| 2 | 1 / 1 | 1 / 0 |"
    assert rows["3"] == "| 3 | 1 / 0 | 0 / 0 |"
    assert "![faults found vs episodes and vehicle time](survival.png)" in report
    assert (benchmark / "report" / "survival.png").stat().st_size > 0
    assert (benchmark / "report" / "violations.png").stat().st_size > 0
    assert "![deep faults found per agent](finds.png)" in report and (benchmark / "report" / "finds.png").is_file()
    assert "| aitester | dqn-lstm | novelty |" in report and "| random | random | paper |" in report
    assert "| 3 | 3600 |" in report  # two episodes of 1 wall second each per run
    # violations 2, 1, 1 vs 0, 1, 0: differences 2, 0, 1, so two pairs for the exact test (p = 2/4); Cliff's
    # delta 7/9 (AITester larger in 7 of the 9 cross pairs, 2 ties), A12 = (7 + 2/2) / 9
    assert ("| random | distinct (state, constraint) violations | 1 vs 0 | 2/3 | 0.5 (2 of 3 pairs differ) | "
            "+0.778 (large) | 0.889 (large) |") in report
    assert "**not met**: " in report and "CLIMB_CEILING (2/3, triggered in 3)" in report
    assert "More distinct violations than Random in at least 80 % of the seeds with a large effect: **not met** " \
           "(more in 2 of 3 seeds" in report


def test_the_find_rates_picture_shows_the_share_of_seeds_and_the_median_episodes_of_the_table(benchmark):
    _, runs, _ = load_runs(benchmark)
    shares, labels = find_rates(runs, ["CLIMB_CEILING", "POSHOLD_ENTRY_SINK"])
    assert shares.tolist() == [[2 / 3, 0.0], [1 / 3, 0.0]]
    assert labels == [["2/3\n1.5 ep", "0/3"], ["1/3\n2 ep", "0/3"]]


def test_the_survival_curve_counts_distinct_faults_after_each_episode_and_vehicle_minute(benchmark):
    _, runs, _ = load_runs(benchmark)
    assert [r.found_curve() for r in runs["aitester"]] == [([0.0, 1.0, 3.0], [0, 1, 2]), ([0.0, 1.0, 2.0], [0, 0, 1]),
                                                           ([0.0, 1.0, 2.0], [0, 0, 0])]


def test_unfinished_runs_are_left_out_and_named(benchmark):
    (benchmark / "random" / "seed-3" / DONE_FILE).unlink()
    _, runs, unfinished = load_runs(benchmark)
    assert unfinished == ["random/seed-3"] and [r.seed for r in runs["random"]] == [1, 2]
    assert {c.seeds[-1] for c in comparisons(runs)} == {2}
    assert "Runs not finished (left out of every figure below): random/seed-3." in \
        write_benchmark_report(benchmark).read_text()


def test_a12_is_the_share_of_pairs_the_first_sample_wins_ties_counted_half():
    rng = random.Random(7)
    for _ in range(50):
        x = [rng.randint(0, 5) for _ in range(rng.randint(1, 8))]
        y = [rng.randint(0, 5) for _ in range(rng.randint(1, 8))]
        wins = sum(1.0 if a > b else 0.5 if a == b else 0.0 for a, b in itertools.product(x, y))
        assert stats.vargha_delaney_a12(x, y) == pytest.approx(wins / (len(x) * len(y)))
        assert stats.vargha_delaney_a12(x, y) == pytest.approx((stats.cliffs_delta(x, y) + 1) / 2)
    assert [stats.a12_magnitude(a) for a in (0.53, 0.43, 0.6, 0.33, 0.75, 0.2)] == \
        ["negligible", "small", "small", "medium", "large", "large"]


def test_the_command_line_takes_seed_ranges_and_the_benchmark_agents():
    args = build_parser().parse_args(["experiment", "--benchmark", "deep", "--seeds", "1-3,7",
                                      "--agents", "aitester,random"])
    assert args.seeds == (1, 2, 3, 7) and args.agents == ("aitester", "random")
    with pytest.raises(SystemExit):
        build_parser().parse_args(["experiment", "--benchmark", "deep", "--agents", "aitester,nobody"])
    assert [a.name for a in AGENTS][:2] == ["aitester", "random"]


def test_the_core_agents_fly_every_seed_before_the_sb3_agents_fly_any():
    chosen = [BY_NAME[n] for n in ("sb3-dqn", "aitester", "random")]
    assert [t.key for t in tasks(chosen, [1, 2], 200)] == ["aitester/seed-1", "random/seed-1", "aitester/seed-2",
                                                            "random/seed-2", "sb3-dqn/seed-1", "sb3-dqn/seed-2"]
    assert {a.name for a in AGENTS if not a.core} == {"sb3-dqn", "sb3-qrdqn", "sb3-recurrentppo"}


def test_a_benchmark_flown_in_stages_reports_every_stage_and_keeps_one_budget(benchmark):
    path = benchmark / BENCHMARK_FILE
    stage = {"episodes": 2, "seeds": [3, 4], "agents": [{"name": "falsifier"}, {"name": "random"}]}
    merged = merge_record(stage, path)
    assert [a["name"] for a in merged["agents"]] == ["aitester", "random", "falsifier"]
    assert merged["seeds"] == [1, 2, 3, 4]
    with pytest.raises(ValueError, match="flies 2 episodes per run, not 200"):
        merge_record({**stage, "episodes": 200}, path)
