"""The report of a synthetic experiment written through RunWriter: every table row checked against hand counts."""
from __future__ import annotations

import json
import shutil
from collections import Counter

import pytest
from scipy import stats as scipy_stats

from aitester import report
from aitester.results import EpisodeRecord, RunWriter, StepRecord, read_run
from report_runs import ARM, MODEL_INFO, experiment, section, write_run


def test_rq1_table_counts_violations_and_unique_violations_per_state(tmp_path):
    text = report.write_report(experiment(tmp_path), mar_window=2).read_text()
    evaluation = section(text, "### Evaluation (`aitester-eval`, `random-eval`)")
    assert "| Hover | 5 | 2 | 0 | 0 |" in evaluation
    assert "| Landed | 1 | 1 | 0 | 0 |" in evaluation
    assert "| Takeoff | 4 | 2 | 3 | 1 |" in evaluation
    assert "| **Total** | 10 | 5 | 3 | 1 |" in evaluation
    assert "- AITester: 3 distinct constraints violated in any state: C1, C2, C3." in evaluation
    assert "- Random: 1 distinct constraints violated in any state: C1." in evaluation
    training = section(text, "### Training (`aitester-train`, `random-train`)")
    assert "| **Total** | 0 | 0 | 0 | 0 |" in training


def test_rq2_path_diversity_and_statistics_by_hand(tmp_path):
    text = report.write_report(experiment(tmp_path), mar_window=2).read_text()
    rq2 = section(text, "## RQ2: path diversity")
    # AITester paths share 3 of (3,4), (3,4), (4,4) edges: PathSim 6/7, 6/7, 3/4 -> PD = 15/84
    assert f"| aitester-eval | 3 | {15 / 84:.4g} | {15 / 84:.4g} |" in rq2
    assert "| random-eval | 3 | 0 | 0 |" in rq2
    expected_p = scipy_stats.wilcoxon([1 / 7, 11 / 56, 11 / 56]).pvalue
    assert f"| Wilcoxon signed-rank p-value | {expected_p:.6g} (>= alpha = 0.05) |" in rq2
    assert "| Cliff's delta | 1 (large) |" in rq2
    assert "| pairs (episode order) | 3 (3 with a non-zero difference) |" in rq2
    assert "PathSim(p, q) = 2 |p ∩ q| / (|p| + |q|)" in rq2
    assert (tmp_path / "runs/toy/report/path_diversity.png").stat().st_size > 0


def test_mar_coverage_and_first_violation(tmp_path):
    exp = experiment(tmp_path)
    text = report.write_report(exp, mar_window=2).read_text()
    mar = section(text, "## Moving average reward over training")
    assert "| aitester-train | 4 | 2 | 3.5 | 3.5 |" in mar
    assert "| random-train | 4 | 2 | 0.5 | 0.5 |" in mar
    coverage = section(text, "## Coverage of the model")
    assert "| aitester-eval | 5/5 (100%) | 5/5 (100%) | 3/3 (100%) | 3/3 (100%) |" in coverage
    assert "| random-eval | 3/5 (60%) | 2/5 (40%) | 2/3 (66.7%) | 1/3 (33.3%) |" in coverage
    first = section(text, "## Time to first violation")
    assert "| aitester-eval | 1 | 0 | 1 | 1 |" in first
    assert "| random-eval | 2 | 1 | 1 | 3 |" in first  # episode 0 took 2.0 s, then two steps of 0.5 s
    assert "| aitester-train | none |" in first
    config = section(text, "## Configuration")
    assert '| aitester-eval | dqn_lstm | 5 | 3 | ["GPS_GLITCH"] | embedded | 3.0 | 0.5 | 60 | 3 |' in config
    assert '"name": "toy"' in config


def test_shortest_violating_paths_are_exported_as_replay_tests(tmp_path):
    exp = experiment(tmp_path)
    text = report.write_report(exp, mar_window=2).read_text()
    shortest = section(text, "## Shortest path to each unique violation")
    name1 = "test_replay_aitester_eval_ep0_step1.py"
    name2 = "test_replay_aitester_eval_ep0_step2.py"
    assert (f"| C1 | aitester-eval | 0 | 1 | 2 | Idle > Armed > Takeoff | [paths/C1.svg](paths/C1.svg) | "
            f"[tests/{name1}](tests/{name1}) |") in shortest
    assert (f"| C2 | aitester-eval | 0 | 2 | 3 | Idle > Armed > Takeoff > Hover | [paths/C2.svg](paths/C2.svg) | "
            f"[tests/{name2}](tests/{name2}) |") in shortest
    assert (f"| C3 | aitester-eval | 0 | 1 | 2 | Idle > Armed > Takeoff | [paths/C3.svg](paths/C3.svg) | "
            f"[tests/{name1}](tests/{name1}) |") in shortest
    assert sorted(p.name for p in (exp / "report/tests").iterdir()) == [name1, name2]


def test_single_run_directory_is_reportable(tmp_path):
    run_dir = tmp_path / "single"
    write_run(run_dir, tmp_path, "random", "random", [
        [ARM, ("takeoff", "Armed", "Takeoff", True, [["C1"]])],
        [ARM, ("takeoff", "Armed", "Takeoff", True, [["C1", "C3"]])]])
    path = report.write_report(run_dir)
    assert path == run_dir / "report" / "report.md"
    text = path.read_text()
    assert "| Takeoff | 3 | 2 |" in section(text, "### This run")
    assert "| random | 2 | 0 | 0 |" in section(text, "## RQ2")
    # returns 1 + 2 and 1 + 3: one window of two episodes
    assert "| random | 2 | 2 | 3.5 | 3.5 |" in section(text, "## Moving average")
    assert (run_dir / "report/mar.png").is_file()


def test_report_is_recomputed_from_the_files(tmp_path):
    exp = experiment(tmp_path)
    first = report.write_report(exp, mar_window=2).read_text()
    # change one recorded sample: the report must follow the files, not any cached figure
    samples = exp / "random-eval" / "samples.csv"
    samples.write_text(samples.read_text().replace('2,1,Takeoff,,C1,', '2,1,Takeoff,,C1;C2,', 1))
    second = report.write_report(exp, mar_window=2).read_text()
    assert "| **Total** | 10 | 5 | 3 | 1 |" in first
    assert "| **Total** | 10 | 5 | 4 | 2 |" in second


def test_not_a_run_directory_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="neither a run directory"):
        report.write_report(tmp_path)


def test_measures_directly(tmp_path):
    exp = experiment(tmp_path)
    run = read_run(exp / "aitester-eval")
    assert report.violations_by_state(run)["Takeoff"] == (4, frozenset({"C1", "C3"}))
    assert report.first_violation(run) == (1, 0, 1, 1.0)
    assert [e.ret for e in run.episodes] == [1 + 3 + 2, 1 + 2 + 3 + 2, 1 - 1 + 1 + 1 + 2]


def test_fault_discovery_median_of_an_even_count_is_the_mean_of_the_middle_two():
    # Seeds found the fault after 2, 5 and 7 episodes and a fourth never did: the median of 2, 5, 7 is 5;
    # of 1, 2, 3, 4 it is 2.5 (the upper middle, 3, was reported before).
    assert report.fault_discovery_cell([2, None, 5, 7], 4) == "3/4 seeds, median 5, range 2-7"
    assert report.fault_discovery_cell([4, 1, 3, 2], 4) == "4/4 seeds, median 2.5, range 1-4"
    assert report.fault_discovery_cell([6, 2], 3) == "2/3 seeds, median 4, range 2-6"
    assert report.fault_discovery_cell([None, None], 2) == "0/2 seeds"


def test_a_constraint_undefined_in_every_sample_of_its_states_is_not_evaluated(tmp_path):
    with RunWriter(tmp_path / "run", {"seed": 7, "model_info": MODEL_INFO}) as w:
        for k, (state, event, target, undefined) in enumerate((
                ("Idle", "arm", "Armed", [("C3",), ("C3",)]),
                ("Armed", "takeoff", "Takeoff", [("C1", "C3"), ("C3",)]))):
            w.write_step(StepRecord(0, k, state, k, event, True, target, 1.0, (), (), "DONE", 3.0 * (k + 1), 0.5))
            w.write_samples(0, k, target, [{"UAV.thrust": 0.5}] * 2,
                            [{"failed": (), "undefined": u} for u in undefined])
        w.write_episode(EpisodeRecord(0, 2.0, 2, "truncated", ("Idle", "Armed", "Takeoff"), (), 1.0, 7))
    run = read_run(tmp_path / "run")
    # C1 (Takeoff) is defined in the second take-off sample; C3 (every state) in no sample; C2 (Hover) never applies.
    assert report.coverage(run)["constraints evaluated"] == (1, 3)
    assert report.sample_tally(run)["Takeoff"] == report.StateTally(2, Counter(), Counter(C1=1, C3=2))


def experiment_whose_training_found_more(tmp_path):
    """The toy experiment, AITester's training having found (Takeoff, C1), also found in evaluation, and
    (Takeoff, C4), found only there."""
    exp = experiment(tmp_path)
    shutil.rmtree(exp / "aitester-train")
    write_run(exp / "aitester-train", tmp_path, "train", "dqn_lstm",
              [[ARM, ("takeoff", "Armed", "Takeoff", True, [["C1"], ["C4"]])], [ARM]])
    return exp


def test_the_testing_budget_counts_training_and_evaluation_together(tmp_path):
    exp = experiment_whose_training_found_more(tmp_path)
    budget = section(report.write_report(exp, mar_window=2).read_text(), "## Testing budget")
    assert "| AITester | aitester-train | 2 | 2 | 2 | 2 |" in budget
    assert "| AITester | aitester-eval | 3 | 5 | 3 | 10 |" in budget
    assert "| AITester | whole budget | 5 | 6 | 4 | 12 |" in budget
    assert "| Random | random-train | 4 | 0 | 0 | 0 |" in budget
    assert "| Random | whole budget | 7 | 1 | 1 | 3 |" in budget


def test_the_testing_budget_counts_the_seeded_faults_each_phase_and_the_whole_budget_found(tmp_path):
    """A fault found only in training and one found only in evaluation are both found by the whole budget."""
    exp = experiment_whose_training_found_more(tmp_path)
    (tmp_path / "faults.json").write_text(json.dumps({"faults": {
        "TAKEOFF_FAULT": {"constraints": ["C4"]},   # violated in AITester's training only
        "HOVER_FAULT": {"constraints": ["C2"]},     # in AITester's evaluation only
        "NEVER": {"constraints": ["C9"]}}}))
    (exp / "experiment.json").write_text(json.dumps({"name": "toy", "seed": 5,
                                                      "faults": ["TAKEOFF_FAULT", "HOVER_FAULT", "NEVER"]}))
    budget = section(report.write_report(exp, mar_window=2).read_text(), "## Testing budget")
    assert "| seeded faults found |" in budget
    assert "| AITester | aitester-train | 2 | 2 | 2 | 2 | 1/3 |" in budget
    assert "| AITester | aitester-eval | 3 | 5 | 3 | 10 | 1/3 |" in budget
    assert "| AITester | whole budget | 5 | 6 | 4 | 12 | 2/3 |" in budget
    assert "| Random | random-train | 4 | 0 | 0 | 0 | 0/3 |" in budget
    assert "| Random | random-eval | 3 | 1 | 1 | 3 | 0/3 |" in budget
    assert "| Random | whole budget | 7 | 1 | 1 | 3 | 0/3 |" in budget
