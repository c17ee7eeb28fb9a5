"""The multi-seed experiment on the toy system under test: one experiment per seed, and the summary report's
violations, fault discovery and statistics recomputed here from the run files."""

import json

import pytest

from aitester import stats
from aitester.config import RunConfig
from aitester.experiment import run_seeds
from aitester.report import compare, fault_constraints, fault_found_after, write_report
from aitester.results import read_run
from aitester_fakes import make_toy_env


@pytest.fixture(scope="module")
def seeds_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("seeds")
    system = root / "Toy"
    system.mkdir()
    (system / "Toy.uml").write_text("<uml/>")
    # C1 (High: altitude <= 12) exposes the toy's pretend fault; C9 is never evaluated by the toy.
    (system / "faults.json").write_text(json.dumps({"faults": {"OVERCLIMB": {"constraints": ["C1"]},
                                                                "NEVER": {"constraints": ["C9"]}}}))
    out = root / "exp"
    base = RunConfig(run_dir=out, model=system / "Toy.uml", constraints=(system / "Toy.ocl",),
                     max_episode_steps=15, tensorboard=False, progress=False,
                     hyperparameters={"batch_size": 16, "learning_starts": 16})
    report = run_seeds(out, (3, 8), train_episodes=6, eval_episodes=3, faults=("OVERCLIMB", "NEVER"), base=base,
                       env=make_toy_env(max_episode_steps=15))
    return out, report


def test_every_seed_gets_its_experiment_and_report(seeds_dir):
    out, report = seeds_dir
    assert report == out / "report" / "report.md" and report.exists()
    for k in (3, 8):
        meta = json.loads((out / f"seed-{k}" / "experiment.json").read_text())
        assert meta["seed"] == k and meta["faults"] == ["OVERCLIMB", "NEVER"]
        assert len(read_run(out / f"seed-{k}" / "aitester-train").episodes) == 6
        assert (out / f"seed-{k}" / "report" / "report.md").exists()
    # Different seeds fly different episodes.
    assert ([e.seed for e in read_run(out / "seed-3" / "random-train").episodes]
            != [e.seed for e in read_run(out / "seed-8" / "random-train").episodes])
    # write_report recognises the multi-seed directory.
    assert write_report(out) == report


def test_summary_counts_match_the_run_files(seeds_dir):
    out, report = seeds_dir
    text = report.read_text()
    for k in (3, 8):
        distinct = {p: {c for e in read_run(out / f"seed-{k}" / p).episodes for c in e.unique_violations}
                    for p in ("aitester-train", "random-train", "aitester-eval", "random-eval")}
        row = next(line for line in text.splitlines() if line.startswith(f"| {k} | ") and "(" in line
                   and "comparison" not in line and "unique" not in line)
        assert [cell.split(" (")[0] for cell in row.strip("| ").split(" | ")[1:]] == [
            str(len(distinct[p])) for p in distinct]


def test_fault_discovery_is_the_first_episode_violating_its_constraints(seeds_dir):
    out, report = seeds_dir
    table = fault_constraints(out.parent / "Toy" / "Toy.uml")
    assert table == {"OVERCLIMB": ("C1",), "NEVER": ("C9",)}
    run = read_run(out / "seed-3" / "random-train")
    expected = next((k + 1 for k, e in enumerate(run.episodes) if "C1" in e.unique_violations), None)
    assert fault_found_after(run, table["OVERCLIMB"]) == expected
    assert fault_found_after(run, table["NEVER"]) is None
    text = report.read_text()
    assert "| 3 | NEVER | not found | not found | not found | not found |" in text
    for k in (3, 8):
        cells = [fault_found_after(read_run(out / f"seed-{k}" / p), ("C1",))
                 for p in ("aitester-train", "random-train", "aitester-eval", "random-eval")]
        assert any(c is not None for c in cells), f"seed {k}: the toy's OVERCLIMB should show somewhere"
        row = " | ".join("not found" if c is None else str(c) for c in cells)
        assert f"| {k} | OVERCLIMB | {row} |" in text
    found = {name: sum(any(fault_found_after(read_run(out / f"seed-{k}" / p), ("C1",)) for p in phases)
                       for k in (3, 8))
             for name, phases in (("AITester", ("aitester-train", "aitester-eval")),
                                  ("Random", ("random-train", "random-eval")))}
    assert f"| OVERCLIMB | {found['AITester']}/2 seeds | {found['Random']}/2 seeds |" in text
    assert "| NEVER | 0/2 seeds | 0/2 seeds |" in text


def test_paired_comparison_is_wilcoxon_and_cliff():
    a, b = [3.0, 4.0, 5.0, 6.0, 9.0], [1.0, 1.0, 2.0, 6.0, 2.0]
    c = compare(a, b)
    assert c.pvalue == stats.wilcoxon_signed_rank(a, b).pvalue and c.n_nonzero == 4
    assert c.delta == stats.cliffs_delta(a, b) and c.mean_aitester == 5.4
    assert compare([1.0], [2.0]) is None


def test_a_fault_without_constraints_is_an_error_naming_the_file(tmp_path):
    (tmp_path / "faults.json").write_text(json.dumps({"faults": {"BROKEN": {"effect": "x"}}}))
    with pytest.raises(ValueError, match=r"faults\.json: fault 'BROKEN'"):
        fault_constraints(tmp_path / "M.uml")
