"""The state-machine pictures, read back from the SVG that Graphviz drew: every fired transition with its counts,
every state's visits and violations, and one test-path picture per unique violation."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

from aitester import report
from report_runs import experiment

SVG = "{http://www.w3.org/2000/svg}"


def _drawn(svg: Path) -> dict[str, tuple[str, list[str]]]:
    """Element id -> (class, its text lines) of every node and edge Graphviz drew."""
    root = ET.parse(svg).getroot()
    return {g.get("id"): (g.get("class"), [t.text or "" for t in g.iter(f"{SVG}text")])
            for g in root.iter(f"{SVG}g") if g.get("class") in ("node", "edge")}


def test_machine_usage_counts_visits_fired_transitions_and_violations(tmp_path):
    _, phases = report.load_phases(experiment(tmp_path))
    usage = report.machine_usage({p: phases[p] for p in ("aitester-eval", "random-eval")})
    assert usage.states == ["Idle", "Armed", "Takeoff", "Hover", "Landed"]
    assert usage.initial == {"Idle"} and usage.final == {"Landed"}
    assert usage.visits["aitester-eval"] == Counter(Idle=3, Armed=3, Takeoff=3, Hover=4, Landed=1)
    assert usage.visits["random-eval"] == Counter(Idle=3, Armed=3, Takeoff=3)
    assert usage.fired["aitester-eval"] == Counter({("Idle", "arm", "Armed"): 3, ("Armed", "takeoff", "Takeoff"): 3,
                                                    ("Takeoff", "hold", "Hover"): 3, ("Hover", "hold", "Hover"): 1,
                                                    ("Hover", "land", "Landed"): 1})
    assert usage.fired["random-eval"] == Counter({("Idle", "arm", "Armed"): 3, ("Armed", "takeoff", "Takeoff"): 3})
    assert usage.violations["aitester-eval"] == {"Takeoff": Counter(C1=3, C3=1), "Hover": Counter(C2=4, C3=1),
                                                 "Landed": Counter(C3=1)}
    assert usage.violations["random-eval"] == {"Takeoff": Counter(C1=3)}


def test_machine_picture_has_every_fired_transition_with_its_counts(tmp_path):
    exp = experiment(tmp_path)
    text = report.write_report(exp, mar_window=2).read_text()
    assert "![state machine, evaluation](state_machine_evaluation.svg)" in text
    drawn = _drawn(exp / "report" / "state_machine_evaluation.svg")
    _, phases = report.load_phases(exp)
    usage = report.machine_usage({p: phases[p] for p in ("aitester-eval", "random-eval")})
    fired_edges = {}
    for phase, counts in usage.fired.items():
        for (source, event, target), count in counts.items():
            fired_edges[f"{phase}:{source}:{event}:{target}"] = ("edge", [f"{event} {count}"])
    assert {k: v for k, v in drawn.items() if v[0] == "edge" and not k.startswith("model:")} == fired_edges
    # The model's transitions no approach fired are drawn unlabelled.
    assert {k for k, v in drawn.items() if k.startswith("model:")} == set()  # the toy fires all five
    assert drawn["Hover"] == ("node", ["Hover", "AITester: 4 visits", "Random: 0 visits", "C2: AITester 4, Random 0",
                                       "C3: AITester 1, Random 0"])
    assert drawn["Takeoff"][1][-1] == "C3: AITester 1, Random 0"
    assert drawn["Idle"] == ("node", ["Idle", "AITester: 3 visits", "Random: 3 visits"])
    training = _drawn(exp / "report" / "state_machine_training.svg")
    assert {k: v[1] for k, v in training.items() if v[0] == "edge"} == {
        "aitester-train:Idle:arm:Armed": ["arm 4"], "random-train:Idle:arm:Armed": ["arm 4"],
        **{f"model:{s}:{e}:{t}": [] for s, e, t in (("Armed", "takeoff", "Takeoff"), ("Takeoff", "hold", "Hover"),
                                                     ("Hover", "hold", "Hover"), ("Hover", "land", "Landed"))}}


def test_every_unique_violation_has_its_path_picture(tmp_path):
    exp = experiment(tmp_path)
    text = report.write_report(exp, mar_window=2).read_text()
    _, phases = report.load_phases(exp)
    found = report.shortest_violations(phases)
    assert [v.constraint for v in found] == ["C1", "C2", "C3"]
    for v in found:
        assert f"![shortest path violating {v.constraint}](paths/{v.constraint}.svg)" in text
        drawn = _drawn(exp / "report" / "paths" / f"{v.constraint}.svg")
        steps = [s for s in phases[v.phase].steps_of(v.episode) if s.correct and s.step <= v.step]
        assert [drawn[f"step:{k}"][1][0] for k in range(1, len(steps) + 1)] == [
            f"{k}. {s.event}" for k, s in enumerate(steps, 1)]
        assert {k for k, (kind, _) in drawn.items() if kind == "node"} == {
            "violation", *(s.state for s in steps), *(s.next_state for s in steps)}
        assert drawn["violation"][1][0] == f"{v.constraint} violated in {v.path[-1]}"
    c1 = _drawn(exp / "report" / "paths" / "C1.svg")
    # Episode 0, step 1: both samples of the take-off window fail C1; it reads UAV.altitude only.
    assert c1["violation"][1][1:] == [
        "self.altitude <= 12", "failed in 2 of 2 samples of step 1; first failing sample:", "UAV.altitude = 12.5"]
    assert c1["step:2"][1] == ["2. takeoff", "failed: C1, C3"]
    c2 = _drawn(exp / "report" / "paths" / "C2.svg")
    # C2 names no keys: the failing sample is shown whole.
    assert c2["violation"][1][1:] == ["failed in 1 of 1 samples of step 2; first failing sample:",
                                      "UAV.altitude = 12.5", "UAV.thrust = 0.5"]


def test_without_graphviz_the_report_keeps_the_dot_sources(tmp_path, monkeypatch):
    exp = experiment(tmp_path)
    monkeypatch.setenv("PATH", str(tmp_path / "no-programs"))  # no dot on PATH
    text = report.write_report(exp, mar_window=2).read_text()
    assert "Graphviz `dot` is not installed" in text and "[paths/C1.dot](paths/C1.dot)" in text
    assert (exp / "report" / "paths" / "C1.dot").read_text().startswith("digraph path {")
    assert not (exp / "report" / "paths" / "C1.svg").exists()
    assert (exp / "report" / "report.html").is_file()
