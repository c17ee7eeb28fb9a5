"""The report's figures, read back from the drawn Matplotlib artists: the training curve, the violations per state
and the spread over seeds draw exactly the run files' numbers."""
from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.container import BarContainer, ErrorbarContainer

from aitester import report, stats
from aitester import report_plots as plots
from aitester.config import DQNArgs
from aitester.results import read_run
from report_runs import ARM, experiment, section, write_run


def _lines(ax) -> dict[str, tuple[list, list]]:
    return {line.get_label(): (list(line.get_xdata()), list(line.get_ydata())) for line in ax.get_lines()}


def test_moving_average_grows_until_the_window_then_slides():
    returns = [1.0, 2.0, 3.0, 4.0, 5.0, 9.0]
    assert plots.moving_average_from_start(returns, 3) == pytest.approx([1, 1.5, 2, 3, 4, 6])
    # From episode n on it is the paper's MAR_N.
    assert plots.moving_average_from_start(returns, 3)[2:] == pytest.approx(stats.moving_average(returns, 3)[1])
    assert plots.moving_average_from_start(returns, 100) == pytest.approx(np.cumsum(returns) / np.arange(1, 7))
    with pytest.raises(ValueError, match="window must be >= 1"):
        plots.moving_average_from_start(returns, 0)


def test_training_curve_has_one_point_per_episode_for_both_agents_and_the_epsilon_schedule(tmp_path):
    ai_returns = [-5, -3, 0, 2, 1, 4, 6, 6, 7, 9, 8, 10]
    random_returns = [-4, -6, -2, -5, -3, -4, -1, -6, -2, -3, -5, -2]
    schedule = DQNArgs(epsilon_decay=3.0)
    write_run(tmp_path / "aitester-train", tmp_path, "train", "dqn-lstm", [[ARM]] * 12, returns=ai_returns,
              hyperparameters=schedule.to_dict())
    write_run(tmp_path / "random-train", tmp_path, "random", "random", [[ARM]] * 12, returns=random_returns,
              hyperparameters={})
    phases = {p: read_run(tmp_path / p) for p in ("aitester-train", "random-train")}
    fig = plots.training_curve_figure(plots.training_curves(phases, 4), 4)
    returns_ax, epsilon_ax = fig.axes
    lines = _lines(returns_ax)
    episodes = list(range(1, 13))
    for name, returns in (("AITester", ai_returns), ("Random", random_returns)):
        assert lines[f"{name} return per episode"] == (episodes, pytest.approx(returns))
        expected = [np.mean(returns[max(0, n - 4):n]) for n in episodes]
        assert lines[f"{name} moving average, n = 4"] == (episodes, pytest.approx(expected))
    assert not any("350" in label for label in lines)  # 12 episodes: no paper window
    assert _lines(epsilon_ax) == {"AITester epsilon (exploration rate)": (
        episodes, pytest.approx([schedule.epsilon(e) for e in range(12)]))}


def test_the_papers_window_is_drawn_once_a_run_has_350_episodes(tmp_path):
    returns = [float((7 * e) % 11) for e in range(350)]
    write_run(tmp_path / "random-train", tmp_path, "random", "random", [[ARM]] * 350, returns=returns)
    curves = plots.training_curves({"random-train": read_run(tmp_path / "random-train")}, 10)
    lines = _lines(plots.training_curve_figure(curves, 10).axes[0])
    paper = lines["Random moving average, n = 350 (paper)"]
    assert len(paper[0]) == 350 and paper[1][-1] == pytest.approx(stats.moving_average(returns, 350)[1][0])
    assert len(lines["Random moving average, n = 10"][1]) == 350


def test_report_curve_and_mar_table_follow_the_window(tmp_path):
    exp = experiment(tmp_path)
    text = report.write_report(exp, mar_window=3).read_text()
    mar = section(text, "## Moving average reward over training")
    assert "| aitester-train | 4 | 3 | 3 | 3 |" in mar  # MAR_3 of 1, 2, 3, 4: 2 then 3
    assert "| aitester-train | 4 | 4 | 2.5 | 2.5 |" in mar  # the paper's n = 350 capped at the 4 episodes
    assert "![MAR](mar.png)" in mar and (exp / "report" / "mar.png").stat().st_size > 0


def test_violations_figure_draws_every_count_with_a_log_axis_for_the_totals(tmp_path):
    exp = experiment(tmp_path)
    _, phases = report.load_phases(exp)
    rows = [plots.violation_bars(title, {p: report.violations_by_state(phases[p]) for p in pair})
            for pair, title in ((("aitester-eval", "random-eval"), "Evaluation"),
                                (("aitester-train", "random-train"), "Training"))]
    evaluation = rows[0]
    assert evaluation.states == ["Hover", "Landed", "Takeoff"]
    assert evaluation.totals == {"aitester-eval": [5, 1, 4], "random-eval": [0, 0, 3]}
    assert evaluation.unique == {"aitester-eval": [2, 1, 2], "random-eval": [0, 0, 1]}
    fig = plots.violations_figure(rows)
    assert len(fig.axes) == 2  # training has no violation: only the evaluation row is drawn
    total_ax, unique_ax = fig.axes
    assert total_ax.get_yscale() == "log" and unique_ax.get_yscale() == "linear"
    for ax, drawn in ((total_ax, evaluation.totals), (unique_ax, evaluation.unique)):
        bars = {c.get_label(): [b.get_height() for b in c] for c in ax.containers}
        assert bars == {plots.label(p): values for p, values in drawn.items()}
        annotations = sorted(t.get_text() for t in ax.texts if t.get_text())
        assert annotations == sorted(str(v) for values in drawn.values() for v in values)
    low, high = total_ax.get_ylim()
    nonzero = [v for values in evaluation.totals.values() for v in values if v]
    assert low < min(nonzero) and high > max(nonzero)
    assert [t.get_text() for t in total_ax.get_xticklabels()] == evaluation.states


def test_seed_spread_is_the_median_and_interquartile_range_over_the_seeds():
    spread = plots.seed_spread("aitester-train", [[1, 2, 3], [3, 4, 5], [2, 9]])
    assert spread.episodes == [1, 2, 3] and spread.seeds == [3, 3, 2]
    assert spread.median == pytest.approx([2, 4, 4]) and spread.q1 == pytest.approx([1.5, 3, 3.5])
    assert spread.q3 == pytest.approx([2.5, 6.5, 4.5])
    fig = plots.seed_spread_figure([spread], 2, {"aitester-eval": [(0.0, 1.0, 2.0)]}, ["Hover"])
    curve_ax, bar_ax = fig.axes
    assert _lines(curve_ax)["AITester median over 3 seeds"] == ([1, 2, 3], pytest.approx([2, 4, 4]))
    band = curve_ax.collections[0].get_paths()[0].vertices
    assert {(x, y) for x, y in band} >= {(1, 1.5), (1, 2.5), (2, 3), (2, 6.5), (3, 3.5), (3, 4.5)}
    (bars,) = [c for c in bar_ax.containers if isinstance(c, BarContainer)]
    assert [b.get_height() for b in bars] == [1.0]
    (errors,) = [c for c in bar_ax.containers if isinstance(c, ErrorbarContainer)]
    assert [[y for _, y in segment] for segment in errors.lines[2][0].get_segments()] == [[0.0, 2.0]]


def test_seeds_report_draws_the_spread_of_every_seed(tmp_path):
    base = tmp_path / "exp"
    returns = {1: (1, 2, 3, 4), 2: (3, 3, 3, 3), 3: (0, 4, 8, 12)}
    for k, ai in returns.items():
        experiment(tmp_path, base / f"seed-{k}", train_returns=(ai, (0, 0, 0, 0)))
    (base / report.SEEDS_FILE).write_text(json.dumps({"seeds": [1, 2, 3],
                                                      "experiments": ["seed-1", "seed-2", "seed-3"]}))
    text = report.write_report(base, mar_window=2).read_text()
    assert "![spread over the seeds](seeds_spread.png)" in section(text, "## Spread over the seeds")
    assert (base / "report" / "seeds_spread.png").stat().st_size > 0 and (base / "report" / "report.html").is_file()
    assert (base / "seed-2" / "report" / "mar.png").is_file()
    curves, bars, states = report.seeds_spread([report.load_phases(base / f"seed-{k}")[1] for k in returns], 2)
    # 2-episode averages: seed 1 [1, 1.5, 2.5, 3.5], seed 2 [3, 3, 3, 3], seed 3 [0, 2, 6, 10]
    assert [c.phase for c in curves] == ["aitester-train", "random-train"]
    assert curves[0].median == pytest.approx([1, 2, 3, 3.5])
    assert curves[0].q1 == pytest.approx([0.5, 1.75, 2.75, 3.25]) and curves[0].q3 == pytest.approx([2, 2.5, 4.5, 6.75])
    assert curves[1].median == [0, 0, 0, 0]
    # Every seed evaluates the same toy flights: the unique violations per state have no spread.
    assert states == ["Hover", "Landed", "Takeoff"]
    assert bars == {"aitester-eval": [(2, 2, 2), (1, 1, 1), (2, 2, 2)],
                    "random-eval": [(0, 0, 0), (0, 0, 0), (1, 1, 1)]}


def test_aitester_report_takes_the_curve_window(tmp_path, capsys):
    from aitester.cli import main

    exp = experiment(tmp_path)
    assert main(["report", str(exp), "--mar-window", "3"]) == 0
    assert capsys.readouterr().out.strip() == str(exp / "report" / "report.md")
    mar = section((exp / "report" / "report.md").read_text(), "## Moving average reward over training")
    assert "| aitester-train | 4 | 3 | 3 | 3 |" in mar and "with n = 3 (the window grows" in mar
