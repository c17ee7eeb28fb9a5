"""Export one recorded test path as a standalone pytest file (the paper's "reproducing test paths").

The exported test starts the embedded simulator with the run's seed and faults, resets it for the episode as
:class:`aitester.env.UASTestEnv` did, flies the episode's correct flight events in order through
``uav_commands`` (``connect``, ``command_set``, ``StateObserver``) for the run's action window, evaluates each
window's samples through :class:`aitester.gateway.ModelGateway` in the state the run evaluated them in, and
asserts that every constraint recorded as violated at a step is violated again at that step. Incorrect steps
sent nothing to the vehicle and are left out. The model and constraints files are named relative to the
repository root (absolute only when they lie outside it) and found at run time in the checkout whose aitester
runs the test (``aitester.config.REPO_ROOT``), so the exported file runs from any checkout; each is checked
against the sha256 recorded in run.json, so that a changed model fails loudly instead of testing something
else.

The episode's vehicle seed is what ``UASTestEnv.reset(seed=episode seed)`` draws first from its
``np_random``; the episode seed is the ``seed`` column of episodes.csv.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from aitester.config import constraint_files, relative_to_repo
from aitester.results import Run, StepRecord, read_run, resolve_constraint_paths, resolve_input_path

__all__ = ["ExportedStep", "export_test", "exported_steps", "flight_event_of", "vehicle_seed_of"]

ExportedStep = tuple[int, str, tuple[str, ...], str, tuple[str, ...]]
"""(step, model event, its flight-event stereotypes, state the samples were evaluated in, recorded failed ids).
Like UASTestEnv, the test flies the first of the stereotypes that the vehicle implements."""


def vehicle_seed_of(episode_seed: int) -> int:
    """The simulator seed UASTestEnv.reset(seed=episode_seed) gives the vehicle (its first np_random draw)."""
    from gymnasium.utils import seeding

    rng, _ = seeding.np_random(int(episode_seed))
    return int(rng.integers(0, 2**31 - 1))


def flight_event_of(config: dict, event: str) -> tuple[str, ...]:
    """The flight-event stereotypes (uav_commands verbs) of a model event: the one the run bound it to if the
    config records ``flight_events``, else the event's stereotypes in ``model_info``."""
    mapped = (config.get("flight_events") or {}).get(event)
    if mapped:
        return (str(mapped),)
    for e in (config.get("model_info") or {}).get("events", []):
        if e.get("name") == event and e.get("stereotypes"):
            return tuple(str(s) for s in e["stereotypes"])
    raise ValueError(f"run config: event {event!r} has no flight-event stereotype (neither in 'flight_events' "
                     f"nor in model_info.events)")


def exported_steps(run: Run, episode: int, upto_step: int | None = None) -> list[ExportedStep]:
    """The correct steps of an episode (up to and including ``upto_step``) as the exported test flies them."""
    steps: list[StepRecord] = run.steps_of(episode)
    if not steps:
        raise ValueError(f"{run.run_dir}: episode {episode} has no steps in steps.csv")
    if upto_step is not None and all(s.step != upto_step for s in steps):
        raise ValueError(f"{run.run_dir}: episode {episode} has no step {upto_step}")
    return [(s.step, s.event, flight_event_of(run.config, s.event), s.next_state, tuple(s.failed))
            for s in steps if s.correct and (upto_step is None or s.step <= upto_step)]


def _literal_steps(steps: list[ExportedStep]) -> str:
    return "\n".join(f"    {step!r}," for step in steps)


_TEMPLATE = '''"""Replay of {run_dir}, episode {episode}{upto}, exported by UAST (aitester.export).

Flies the episode's {n} flight events on the embedded simulator (seed {sim_seed}, faults {faults}, episode
seed {episode_seed} -> vehicle seed {vehicle_seed}) and asserts that each step violates again the constraints
it violated when it was recorded ({n_violating} of the steps violated at least one).
"""
import hashlib

from aitester.config import gateway_constraints, resolve_repo_path
from aitester.gateway import ModelGateway
from aitester.vehicle_link import free_embedded_instance
from uav_commands import StateObserver, command_set, connect
from uav_commands.vehicles import EmbeddedVehicle

# relative to the root of the checkout that runs this file (absolute: outside any checkout)
MODEL = resolve_repo_path({model!r})
MODEL_SHA256 = {model_sha!r}
CONSTRAINTS = [resolve_repo_path(p) for p in {constraints!r}]
CONSTRAINTS_SHA256 = {constraints_sha!r}
SIM_SEED = {sim_seed!r}
VEHICLE_SEED = {vehicle_seed!r}
FAULTS = {faults!r}
WINDOW = {window!r}
SAMPLE_PERIOD = {sample_period!r}
STEPS = [
    # (step, model event, flight-event stereotypes, state evaluated, constraints violated when recorded)
{steps}
]


def _sha256(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def {test_name}():
    """{test_doc}"""
    for path, recorded in ((MODEL, MODEL_SHA256), *zip(CONSTRAINTS, CONSTRAINTS_SHA256)):
        assert recorded is None or _sha256(path) == recorded, f"{{path}} changed since the run was recorded"
    missing = []
    with ModelGateway(model=str(MODEL), constraints=gateway_constraints(CONSTRAINTS)) as gateway, \\
            EmbeddedVehicle(instance=free_embedded_instance(), seed=SIM_SEED, faults=FAULTS) as simulator:
        vehicle = connect(simulator.connection_string, timeout=60.0)
        try:
            commands = command_set(vehicle)
            observer = StateObserver(vehicle, period=SAMPLE_PERIOD)
            simulator.reset(seed=VEHICLE_SEED)
            for step, event, stereotypes, state, recorded in STEPS:
                implemented = [s for s in stereotypes if s in commands.events]
                assert implemented, f"step {{step}}: the vehicle implements none of {{stereotypes}} ({{event}})"
                result = commands.execute(implemented[0], observer=observer, window=WINDOW)
                samples = [dict(s) for s in result.samples]
                results = gateway.evaluate_batch(state, samples) if samples else []
                replayed = {{c for r in results for c in r.failed}}
                lost = sorted(set(recorded) - replayed)
                if lost:
                    missing.append(f"step {{step}} ({{event}} -> {{state}}): recorded {{sorted(recorded)}}, "
                                   f"replayed {{sorted(replayed)}}, not violated again {{lost}}")
        finally:
            vehicle.close()
    assert not missing, "\\n".join(missing)
'''


def export_test(run_dir: Path | str, episode: int, out: Path | str, *, upto_step: int | None = None) -> Path:
    """Write a standalone pytest file replaying ``episode`` of the run (up to ``upto_step`` inclusive, if given).

    :returns: the path written (``out``; its parent directories are created).
    """
    run = read_run(run_dir)
    record = run.episode(episode)
    steps = exported_steps(run, episode, upto_step)
    config: dict[str, Any] = run.config
    model = resolve_input_path(config.get("model"))
    constraints = resolve_constraint_paths(config.get("constraints"))
    if model is None or not constraints:
        raise ValueError(f"{run.run_dir}/run.json: the config names no model or constraints file")
    sim_seed = 0 if config.get("seed") is None else int(config["seed"])
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    phase = str(config.get("phase") or run.run_dir.name).replace("-", "_")
    test_name = f"test_replay_{phase}_episode_{episode}" + ("" if upto_step is None else f"_to_step_{upto_step}")
    hashes = run.meta.get("sha256", {})
    # run.json of a run with a single constraint file before several were accepted holds one digest.
    recorded = hashes.get("constraints")
    names = [str(n) for n in constraint_files(config.get("constraints"))]
    constraint_hashes = ([recorded.get(n) for n in names] if isinstance(recorded, dict)
                         else [recorded] * len(constraints))
    source = _TEMPLATE.format(
        run_dir=relative_to_repo(run.run_dir), episode=episode,
        upto="" if upto_step is None else f" up to step {upto_step}", n=len(steps),
        sim_seed=sim_seed, faults=list(config.get("faults") or []), episode_seed=record.seed,
        vehicle_seed=vehicle_seed_of(record.seed), n_violating=sum(1 for s in steps if s[4]),
        model=relative_to_repo(model), model_sha=hashes.get("model"),
        constraints=[relative_to_repo(p) for p in constraints],
        constraints_sha=constraint_hashes, window=float(config.get("window", 3.0)),
        sample_period=float(config.get("sample_period", 0.5)), steps=_literal_steps(steps), test_name=test_name,
        test_doc=f"Episode {episode} of {run.run_dir.name} violates its recorded constraints again.")
    out.write_text(source, encoding="utf-8")
    return out
