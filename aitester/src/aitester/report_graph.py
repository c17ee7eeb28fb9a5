"""The report's pictures of the flattened state machine, drawn with Graphviz.

Renderer: the ``graphviz`` Python package writes DOT and runs Graphviz's ``dot`` (Debian's ``graphviz``,
installed by ``build.sh``) to lay it out as SVG. Graphviz's layered layout is made for directed state graphs,
keeps the text of every label as text in the SVG (so tests read the drawn edges and counts back from it) and
needs no browser or JavaScript; the ``.dot`` source is written beside every picture.

- **The machine** (:func:`machine_usage`, :func:`machine_graph`): every state of the run's ``model_info``,
  filled by how often the approaches visited it (darker: more; visits = episode starts plus arrivals by a fired
  transition), labelled with each approach's visits and the constraints violated there (OCL violations per
  approach); one edge per transition and approach that fired it, in the approach's colour, labelled with the
  event and the count, its width growing with the count; transitions no approach fired are thin grey lines.
- **A test path** (:func:`path_graph`, the paper's figure of a test path): for one unique violation, its
  shortest violating path (:func:`aitester.report.shortest_violations`): the machine's states it passes, each
  transition numbered with its event and the constraints failing in its window, and a note at the violating
  state with the constraint, its OCL text, how many samples of the window failed it and the values of the keys
  it reads in the first failing sample. (The whole machine's 100-odd transitions around a path of a few would
  hide it; the machine picture shows where the path's states lie.)
"""
from __future__ import annotations

import math
import shutil
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import graphviz
from matplotlib.colors import to_hex

from aitester.report_plots import COLOURS, label
from aitester.results import Run, SampleRecord, StepRecord

__all__ = ["MachineUsage", "PathPicture", "dot_available", "machine_graph", "machine_usage", "path_graph",
           "path_picture", "render"]

Edge = tuple[str, str, str]
UNFIRED = "#d9d9d9"
VIOLATING_FILL = "#f4a582"
VIOLATION_COLOUR = "#d62728"
SHADES = 9
"""Fill shades of the Brewer ``blues9`` scheme, lightest first."""


def dot_available() -> bool:
    """Whether Graphviz's ``dot`` is on PATH (``apt-get install graphviz``)."""
    return shutil.which("dot") is not None


def render(graph: graphviz.Digraph, path: Path) -> Path:
    """Write ``path`` (an .svg) and its DOT source ``path.with_suffix('.dot')``."""
    path.with_suffix(".dot").write_text(graph.source, encoding="utf-8")
    path.write_bytes(graph.pipe(format="svg"))
    return path


def _id(*parts: str) -> str:
    return ":".join(parts)


@dataclass(frozen=True)
class MachineUsage:
    """How the approaches used the flattened state machine."""

    states: list[str]
    """the model's states, then any visited state the model does not list."""
    initial: frozenset[str]
    final: frozenset[str]
    transitions: list[Edge]
    """the model's (source, event, target), then any fired transition the model does not list."""
    visits: dict[str, Counter[str]]
    """phase -> state -> visits."""
    fired: dict[str, Counter[Edge]]
    """phase -> transition -> times fired."""
    violations: dict[str, dict[str, Counter[str]]]
    """phase -> state -> constraint -> OCL violations (failing samples)."""


def _ordered_union(first: Sequence, more) -> list:
    seen = dict.fromkeys(first)
    for item in sorted(set(more) - seen.keys()):
        seen[item] = None
    return list(seen)


def machine_usage(phases: Mapping[str, Run], violations: Mapping[str, Mapping[str, Counter[str]]]) -> MachineUsage:
    """From each phase's steps, against the state machine of the first phase's ``model_info``; ``violations``:
    phase -> state -> constraint -> failing samples (:func:`aitester.report.sample_tally`)."""
    first = next(iter(phases.values()), None)
    info = (first.config.get("model_info") if first else None) or {}
    visits: dict[str, Counter[str]] = {}
    fired: dict[str, Counter[Edge]] = {}
    for phase, run in phases.items():
        visits[phase], fired[phase] = Counter(), Counter()
        started: set[int] = set()
        for step in sorted(run.steps, key=lambda s: (s.episode, s.step)):
            if step.episode not in started:
                started.add(step.episode)
                visits[phase][step.state] += 1
            if step.correct:
                visits[phase][step.next_state] += 1
                fired[phase][(step.state, step.event, step.next_state)] += 1
    model_states = [s["name"] for s in info.get("states", [])]
    model_transitions = [(t["source"], t["event"], t["target"]) for t in info.get("transitions", [])]
    used_states = {s for counts in visits.values() for s in counts}
    used_transitions = {t for counts in fired.values() for t in counts}
    return MachineUsage(
        _ordered_union(model_states, used_states),
        frozenset(s["name"] for s in info.get("states", []) if s.get("initial")),
        frozenset(s["name"] for s in info.get("states", []) if s.get("final")),
        _ordered_union(model_transitions, used_transitions), visits, fired,
        {p: {state: Counter(counts) for state, counts in violations.get(p, {}).items()} for p in phases})


def _shade(value: int, top: int) -> int:
    """1 (lightest) .. SHADES by log(1 + value) against log(1 + top)."""
    return 1 if top <= 0 else 1 + round((SHADES - 1) * math.log1p(value) / math.log1p(top))


def _width(count: int, top: int) -> float:
    return 1.0 + 4.0 * math.log1p(count) / math.log1p(max(1, top))


def _new_graph(name: str, title: str) -> graphviz.Digraph:
    graph = graphviz.Digraph(name, graph_attr={"rankdir": "LR", "label": title, "labelloc": "t", "fontsize": "16",
                                               "fontname": "Helvetica", "nodesep": "0.3", "ranksep": "0.6"},
                             node_attr={"shape": "box", "style": "rounded,filled", "fontname": "Helvetica",
                                        "fontsize": "10", "colorscheme": f"blues{SHADES}"},
                             edge_attr={"fontname": "Helvetica", "fontsize": "9"})
    return graph


def _state_shape(usage: MachineUsage, state: str) -> dict[str, str]:
    if state in usage.final:
        return {"peripheries": "2"}
    if state in usage.initial:
        return {"penwidth": "2"}
    return {}


def machine_graph(usage: MachineUsage, title: str) -> graphviz.Digraph:
    """The machine coloured by use (see the module docstring). Node ids are the state names; edge ids are
    ``phase:source:event:target`` for fired edges and ``model:source:event:target`` for the others."""
    graph = _new_graph("machine", title)
    total_visits = Counter()
    for counts in usage.visits.values():
        total_visits.update(counts)
    top = max(total_visits.values(), default=0)
    for state in usage.states:
        lines = [state] + [f"{label(p)}: {usage.visits[p][state]} visits" for p in usage.visits]
        constraints = sorted({c for p in usage.violations for c in usage.violations[p].get(state, {})})
        for c in constraints:
            lines.append(f"{c}: " + ", ".join(f"{label(p)} {usage.violations[p].get(state, Counter())[c]}"
                                              for p in usage.violations))
        shade = _shade(total_visits[state], top)
        graph.node(state, "\n".join(lines), id=state, fillcolor=str(shade),
                   fontcolor="#ffffff" if shade > 6 else "#000000",
                   color=VIOLATION_COLOUR if constraints else "#000000", **_state_shape(usage, state))
    top_fired = max((n for counts in usage.fired.values() for n in counts.values()), default=1)
    for source, event, target in usage.transitions:
        edge = (source, event, target)
        used = [p for p in usage.fired if usage.fired[p][edge]]
        for p in used:
            count = usage.fired[p][edge]
            graph.edge(source, target, f"{event} {count}", id=_id(p, source, event, target),
                       color=to_hex(COLOURS.get(label(p), "black")), fontcolor="#333333",
                       penwidth=f"{_width(count, top_fired):.2f}", tooltip=f"{label(p)}: {event} fired {count} times")
        if not used:
            graph.edge(source, target, id=_id("model", source, event, target), color=UNFIRED, arrowsize="0.5",
                       tooltip=f"{event}: never fired")
    return graph


@dataclass(frozen=True)
class PathPicture:
    """What the picture of one unique violation's shortest path draws."""

    constraint: str
    text: str
    """the constraint's OCL text ("" when the model_info does not record it)."""
    phase: str
    episode: int
    steps: list[StepRecord]
    """the correct steps from the episode start to the violating one, in order."""
    failing_samples: int
    window_samples: int
    values: dict[str, float]
    """the keys the constraint reads (every key when it lists none) in the window's first failing sample."""


def path_picture(run: Run, phase: str, constraint: str, episode: int, step: int,
                 samples: Sequence[SampleRecord]) -> PathPicture:
    """The path of ``constraint``'s violation at ``step`` of ``episode`` of ``phase``; ``samples`` are that
    step's samples."""
    info = {c["id"]: c for c in (run.config.get("model_info") or {}).get("constraints", [])}
    entry = info.get(constraint, {})
    path = [s for s in run.steps_of(episode) if s.correct and s.step <= step]
    failing = [s for s in samples if constraint in s.failed]
    keys = entry.get("keys") or (sorted(failing[0].sample) if failing else [])
    first = failing[0].sample if failing else {}
    return PathPicture(constraint, entry.get("text", ""), phase, episode, path,
                       len(failing), len(samples), {k: first[k] for k in keys if k in first})


def path_graph(picture: PathPicture) -> graphviz.Digraph:
    """The path's states, its transitions numbered in the order flown, and the violation's note."""
    graph = _new_graph("path", f"{picture.constraint}: shortest violating path ({picture.phase}, episode "
                               f"{picture.episode}, {len(picture.steps)} flight events)")
    violating = picture.steps[-1].next_state if picture.steps else None
    for state in dict.fromkeys(s for step in picture.steps for s in (step.state, step.next_state)):
        if state == violating:
            graph.node(state, state, id=state, fillcolor=VIOLATING_FILL, color=VIOLATION_COLOUR, penwidth="2")
        else:
            graph.node(state, state, id=state, fillcolor="3")
    for k, s in enumerate(picture.steps, 1):
        failed = f"\nfailed: {', '.join(s.failed)}" if s.failed else ""
        graph.edge(s.state, s.next_state, f"{k}. {s.event}{failed}", id=_id("step", str(k)),
                   color=VIOLATION_COLOUR if s.failed else "#000000", penwidth="2",
                   fontcolor=VIOLATION_COLOUR if s.failed else "#000000")
    if violating is not None:
        values = "\n".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}"
                           for k, v in picture.values.items())
        note = "\n".join(line for line in (
            f"{picture.constraint} violated in {violating}", picture.text,
            f"failed in {picture.failing_samples} of {picture.window_samples} samples of step "
            f"{picture.steps[-1].step}; first failing sample:", values) if line)
        graph.node("violation", note, id="violation", shape="note", style="filled", fillcolor="#fff2cc",
                   color=VIOLATION_COLOUR)
        graph.edge(violating, "violation", id="violation-edge", style="dashed", color=VIOLATION_COLOUR,
                   arrowhead="none")
    return graph
