"""The run directory: round trip, torn last lines, resume, fsync'd appends."""
from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import pytest

from aitester import results
from aitester.results import EpisodeRecord, RunFormatError, RunWriter, StepRecord, read_run


@dataclass(frozen=True)
class _Evaluation:
    failed: tuple[str, ...]
    undefined: tuple[str, ...]
    micros: float = 0.0


def _config(tmp_path: Path, seed: int = 7) -> dict:
    model = tmp_path / "m.uml"
    model.write_text("<uml/>")
    constraints = tmp_path / "c.ocl"
    constraints.write_text("-- none\n")
    return {"agent": "random", "seed": seed, "episodes": 3, "phase": "random", "model": str(model),
            "constraints": str(constraints), "faults": [], "vehicle": "embedded", "window": 3.0,
            "sample_period": 0.5, "max_episode_steps": 60, "hyperparameters": {}, "model_info": {}}


def _step(episode: int, step: int, failed: tuple[str, ...] = ("C1", "C2")) -> StepRecord:
    return StepRecord(episode=episode, step=step, state="Armed", action=2, event="takeoff", correct=True,
                      next_state="Takeoff", reward=1.0 + len(failed), failed=failed, undefined=("C9",),
                      outcome="DONE", t_vehicle=12.25 + step, t_wall=0.1 * step)


def _episode(episode: int) -> EpisodeRecord:
    return EpisodeRecord(episode=episode, ret=4.5, length=2, outcome="goal", path=("Idle", "Armed", "Takeoff"),
                         unique_violations=("C1", "C2"), t_wall=1.5, seed=100 + episode)


def _fly(writer: RunWriter, episode: int, steps: int = 2, finish: bool = True) -> None:
    for s in range(steps):
        writer.write_step(_step(episode, s))
        writer.write_samples(episode, s, "Takeoff", [{"UAV.thrust": 0.5}, {"UAV.thrust": 0.75}],
                             [_Evaluation(("C1",), ()), _Evaluation(("C1", "C2"), ("C9",))],
                             t_vehicle=[1.0, 1.5])
    if finish:
        writer.write_episode(_episode(episode))


def test_round_trip_keeps_every_field(tmp_path):
    run_dir = tmp_path / "run"
    config = _config(tmp_path)
    with RunWriter(run_dir, config) as w:
        _fly(w, 0)
        _fly(w, 1)
    run = read_run(run_dir)
    assert run.config == config
    assert run.meta["seed"] == 7 and run.meta["agent"] == "random"
    assert run.meta["sha256"]["model"] == hashlib.sha256(b"<uml/>").hexdigest()
    assert set(run.meta["versions"]) >= {"python", "torch", "gymnasium", "aitester"}
    assert run.steps == [_step(0, 0), _step(0, 1), _step(1, 0), _step(1, 1)]
    assert run.episodes == [_episode(0), _episode(1)]
    assert [(s.episode, s.step, s.t_vehicle, s.failed, s.undefined, s.sample) for s in run.samples[:2]] == [
        (0, 0, 1.0, ("C1",), (), {"UAV.thrust": 0.5}),
        (0, 0, 1.5, ("C1", "C2"), ("C9",), {"UAV.thrust": 0.75})]
    assert len(run.samples) == 8


def test_files_have_the_agreed_columns_and_separators(tmp_path):
    run_dir = tmp_path / "run"
    with RunWriter(run_dir, _config(tmp_path)) as w:
        _fly(w, 0, steps=1)
    steps = (run_dir / "steps.csv").read_text().splitlines()
    assert steps[0] == ",".join(results.STEPS_COLUMNS)
    assert steps[1] == "0,0,Armed,2,takeoff,1,Takeoff,3.0,C1;C2,C9,DONE,12.25,0.0,,"
    episodes = (run_dir / "episodes.csv").read_text().splitlines()
    assert episodes[0] == "episode,return,length,outcome,path,unique_violations,n_unique,t_wall,seed"
    assert episodes[1] == "0,4.5,2,goal,Idle > Armed > Takeoff,C1;C2,2,1.5,100"
    assert (run_dir / "paths.txt").read_text() == "0\tIdle > Armed > Takeoff\n"
    samples = (run_dir / "samples.csv").read_text().splitlines()
    assert samples[0] == "episode,step,state,t_vehicle,failed,undefined,sample,margins"
    assert samples[1] == '0,0,Takeoff,1.0,C1,,"{""UAV.thrust"": 0.5}",{}'
    meta = json.loads((run_dir / "run.json").read_text())
    digests = meta["sha256"]["constraints"]
    assert list(digests) == [meta["config"]["constraints"]] and len(next(iter(digests.values()))) == 64


def test_torn_last_line_is_ignored_by_the_reader(tmp_path):
    run_dir = tmp_path / "run"
    with RunWriter(run_dir, _config(tmp_path)) as w:
        _fly(w, 0)
    with (run_dir / "steps.csv").open("a") as f:
        f.write("1,0,Armed,2,take")  # killed mid-write
    with (run_dir / "episodes.csv").open("a") as f:
        f.write("1,4.5,2,go")
    run = read_run(run_dir)
    assert [(s.episode, s.step) for s in run.steps] == [(0, 0), (0, 1)]
    assert [e.episode for e in run.episodes] == [0]


def test_resume_drops_the_incomplete_episode_and_torn_lines(tmp_path):
    run_dir = tmp_path / "run"
    config = _config(tmp_path)
    w = RunWriter(run_dir, config)
    _fly(w, 0)
    _fly(w, 1, finish=False)  # killed during episode 1
    w.close()
    with (run_dir / "samples.csv").open("a") as f:
        f.write('1,2,Takeoff,2.0,C1,,"{""UAV.th')
    with RunWriter(run_dir, config, resume=True) as w:
        assert w.completed_episodes() == [0]
        _fly(w, 1)
    run = read_run(run_dir)
    assert [(s.episode, s.step) for s in run.steps] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert [(s.episode, s.step) for s in run.samples] == [(0, 0)] * 2 + [(0, 1)] * 2 + [(1, 0)] * 2 + [(1, 1)] * 2
    assert [e.episode for e in run.episodes] == [0, 1]
    assert (run_dir / "paths.txt").read_text().splitlines() == ["0\tIdle > Armed > Takeoff",
                                                               "1\tIdle > Armed > Takeoff"]
    assert len(run.meta["resumed"]) == 1 and run.meta["resumed"][0]["completed_episodes"] == 1


def test_resume_refuses_another_seed(tmp_path):
    run_dir = tmp_path / "run"
    with RunWriter(run_dir, _config(tmp_path, seed=1)) as w:
        _fly(w, 0)
    with pytest.raises(ValueError, match="cannot resume with seed 2, the run was started with seed 1"):
        RunWriter(run_dir, _config(tmp_path, seed=2), resume=True)


@pytest.mark.parametrize("recorded, started, other", [
    (None, "paper", "novelty"),      # recorded before run.json held the reward: it paid Eq. 1
    ("novelty", "novelty", "paper")])  # the reward recorded in run.json
def test_resume_keeps_the_runs_reward_and_a_run_recorded_without_one_paid_eq_1(tmp_path, recorded, started, other):
    run_dir = tmp_path / "run"
    config = _config(tmp_path) if recorded is None else {**_config(tmp_path), "reward": recorded}
    with RunWriter(run_dir, config) as w:
        _fly(w, 0)
    with pytest.raises(ValueError, match=f"cannot resume with reward '{other}', the run was started with reward "
                                         f"'{started}' \\(pass --reward {started}\\)"):
        RunWriter(run_dir, {**_config(tmp_path), "reward": other}, resume=True)
    with RunWriter(run_dir, {**_config(tmp_path), "reward": started}, resume=True) as w:
        assert w.completed_episodes() == [0]


def test_new_run_refuses_a_directory_with_episodes(tmp_path):
    run_dir = tmp_path / "run"
    with RunWriter(run_dir, _config(tmp_path)) as w:
        _fly(w, 0)
    with pytest.raises(FileExistsError, match="holds a run already"):
        RunWriter(run_dir, _config(tmp_path))


def test_every_append_is_fsynced_before_returning(tmp_path, monkeypatch):
    run_dir = tmp_path / "run"
    synced: list[str] = []
    real_fsync = os.fsync

    def recording_fsync(fd: int) -> None:
        synced.append(os.readlink(f"/proc/self/fd/{fd}"))
        real_fsync(fd)

    w = RunWriter(run_dir, _config(tmp_path))
    monkeypatch.setattr(results.os, "fsync", recording_fsync)
    w.write_step(_step(0, 0))
    assert [Path(p).name for p in synced] == ["steps.csv"]
    # what an fsync'd append guarantees: another reader sees the row at once, with the writer still open
    assert [(s.episode, s.step) for s in read_run(run_dir).steps] == [(0, 0)]
    w.write_samples(0, 0, "Takeoff", [{"UAV.thrust": 0.5}], [_Evaluation((), ())])
    w.write_episode(_episode(0))
    assert [Path(p).name for p in synced] == ["steps.csv", "samples.csv", "episodes.csv", "paths.txt"]
    w.close()


def test_bad_row_names_file_line_and_column(tmp_path):
    run_dir = tmp_path / "run"
    with RunWriter(run_dir, _config(tmp_path)) as w:
        _fly(w, 0, steps=1)
    path = run_dir / "steps.csv"
    lines = path.read_text().splitlines()
    lines[1] = lines[1].replace(",2,takeoff,", ",two,takeoff,")
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(RunFormatError) as e:
        read_run(run_dir)
    assert str(e.value) == f"{path}:2:4: column 'action': 'two' is not a int"


def test_bad_episode_outcome_is_rejected():
    with pytest.raises(ValueError, match="'exploded' is not one of"):
        EpisodeRecord(episode=0, ret=0.0, length=0, outcome="exploded", path=(), unique_violations=(),
                      t_wall=0.0, seed=0)


def test_mismatched_samples_and_results_are_rejected(tmp_path):
    with RunWriter(tmp_path / "run", _config(tmp_path)) as w:
        with pytest.raises(ValueError, match=r"write_samples\(episode=0, step=3\): 2 samples but 1 results"):
            w.write_samples(0, 3, "Takeoff", [{}, {}], [_Evaluation((), ())])
        with pytest.raises(ValueError, match=r"^write_samples\(episode=1, step=2\): 2 samples but 3 vehicle times$"):
            w.write_samples(1, 2, "Takeoff", [{}, {}], [_Evaluation((), ())] * 2, t_vehicle=[1.0, 1.5, 2.0])


def test_without_vehicle_times_each_sample_s_own_time_is_recorded(tmp_path):
    run_dir = tmp_path / "run"
    with RunWriter(run_dir, _config(tmp_path)) as w:
        w.write_samples(0, 0, "Takeoff", [{"t_vehicle": 4.5, "UAV.thrust": 0.5}, {"UAV.thrust": 0.5}],
                        [_Evaluation((), ())] * 2)
    assert [s.t_vehicle for s in read_run(run_dir).samples] == [4.5, None]


def test_non_finite_sample_values_and_margins_are_recorded_not_refused(tmp_path):
    """A sensor reading NaN or infinity (the environment observes it as absent) and an infinite margin are
    kept in samples.csv: nothing of a run is lost to a value JSON's standard has no literal for."""
    import math
    run_dir = tmp_path / "run"
    with RunWriter(run_dir, _config(tmp_path)) as w:
        w.write_samples(0, 0, "Takeoff", [{"UAV.thrust": math.nan, "Battery.level": math.inf}],
                        [{"failed": ("C1",), "undefined": (), "margins": {"C1": -math.inf, "C2": math.nan}}],
                        t_vehicle=[1.0])
    (sample,) = read_run(run_dir).samples
    assert math.isnan(sample.sample["UAV.thrust"]) and sample.sample["Battery.level"] == math.inf
    assert sample.margins["C1"] == -math.inf and math.isnan(sample.margins["C2"])


def test_margins_round_trip_in_constraint_order_with_undefined_as_null(tmp_path):
    from aitester.gateway import EvaluationResult
    run_dir = tmp_path / "run"
    margins = {"C2": -0.25, "C1": 1e-9, "C9": None}
    with RunWriter(run_dir, _config(tmp_path)) as w:
        w.write_samples(0, 0, "Takeoff", [{"UAV.thrust": 0.5}],
                        [EvaluationResult(("C2",), ("C9",), 12.0, margins)], t_vehicle=[1.0])
    line = (run_dir / "samples.csv").read_text().splitlines()[1]
    assert line.endswith(',"{""C2"": -0.25, ""C1"": 1e-09, ""C9"": null}"')
    (sample,) = read_run(run_dir).samples
    assert sample.margins == margins and list(sample.margins) == ["C2", "C1", "C9"]


def test_samples_written_before_margins_are_read_and_resumed(tmp_path):
    run_dir = tmp_path / "run"
    config = _config(tmp_path)
    with RunWriter(run_dir, config) as w:
        _fly(w, 0)
    path = run_dir / "samples.csv"
    old = [line.rsplit(",", 1)[0] for line in path.read_text().splitlines()]  # drop the margins cell
    path.write_text("".join(line + "\n" for line in old))
    assert old[0] == ",".join(results.SAMPLES_COLUMNS_BEFORE_MARGINS)
    assert [(s.sample, s.margins) for s in read_run(run_dir).samples][:1] == [({"UAV.thrust": 0.5}, {})]
    with RunWriter(run_dir, config, resume=True) as w:
        w.write_samples(1, 0, "Takeoff", [{"UAV.thrust": 0.5}], [{"failed": (), "undefined": (), "margins": {"C1": 0.5}}])
    run = read_run(run_dir)
    assert len(run.samples) == 5
    assert [s.margins for s in run.samples] == [{}] * 4 + [{"C1": 0.5}]
