"""``aitester fly`` on the toy system under test: a scripted flight through the environment, written in the
CSV format of ``model-handler.jar eval-log --log``."""

import csv

import pytest

from aitester.fly import ScriptError, fly_script, parse_events, write_log
from aitester.results import read_run
from aitester_fakes import ALT, FakeVehicle, make_toy_env


def _rows(path):
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_a_scripted_flight_writes_every_sample_with_its_state_and_vehicle_time(tmp_path):
    env = make_toy_env(window=2.0)
    out = tmp_path / "flight.csv"
    try:
        flight = fly_script(env, parse_events("arm, takeoff,climb,climb,land,disarm"), out, seed=5, printer=None)
    finally:
        env.close()
    assert [(s.event, s.next_state) for s in flight.steps] == [
        ("arm", "Ready"), ("takeoff", "Low"), ("climb", "High"), ("climb", "High"), ("land", "Landed"),
        ("disarm", "Done")]
    assert flight.ended == "goal" and flight.rows == 6 * 4
    # C1 (High: altitude <= 12) fails on the second climb, which goes from 10 m to 15 m.
    assert [s.failed for s in flight.steps] == [(), (), (), ("C1",), (), ()]
    rows = _rows(out)
    assert list(rows[0]) == ["state", "time", "Battery.level", ALT, "UAV.airspeed"]
    assert [r["state"] for r in rows] == [s.next_state for s in flight.steps for _ in range(4)]
    assert [float(r["time"]) for r in rows] == [0.5 * (i + 1) for i in range(24)]
    assert float(rows[15][ALT]) == pytest.approx(15.0, abs=0.05)


def test_the_same_seed_writes_the_same_log(tmp_path):
    logs = []
    for name in ("a.csv", "b.csv"):
        env = make_toy_env()
        try:
            fly_script(env, ["arm", "takeoff", "climb"], tmp_path / name, seed=9, printer=None)
        finally:
            env.close()
        logs.append((tmp_path / name).read_text())
    assert logs[0] == logs[1]


def test_an_unknown_event_is_refused_before_anything_flies(tmp_path):
    env = make_toy_env()
    try:
        with pytest.raises(ScriptError, match="hover is not an event of the model; its events are arm, climb"):
            fly_script(env, ["arm", "hover"], tmp_path / "x.csv", seed=1, printer=None)
        assert env._link.executed == []
    finally:
        env.close()


def test_an_event_the_machine_does_not_allow_names_its_position_state_and_the_allowed_ones(tmp_path):
    env = make_toy_env()
    try:
        with pytest.raises(ScriptError, match=r"event 2 \(climb\) is not allowed in state Ready; allowed there: "
                                              r"takeoff"):
            fly_script(env, ["arm", "climb"], tmp_path / "x.csv", seed=1, printer=None)
    finally:
        env.close()
    assert not (tmp_path / "x.csv").exists()


class NoClimbVehicle(FakeVehicle):
    """A vehicle of another airframe: it flies every flight event of the toy model but IncreaseAltitude."""

    events = FakeVehicle.events - {"IncreaseAltitude"}


def test_events_the_vehicle_does_not_fly_are_masked_and_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match=r"climb \[.IncreaseAltitude.\]"):
        make_toy_env(vehicle=NoClimbVehicle()).close()
    env = make_toy_env(vehicle=NoClimbVehicle(), unflown_events="mask")
    try:
        assert env.unflown_events == ("climb",)
        assert not any(env.action_mask(state)[env.event_names.index("climb")] for state in env.state_names)
        with pytest.raises(ScriptError, match="the vehicle does not fly climb"):
            fly_script(env, ["arm", "takeoff", "climb"], tmp_path / "x.csv", seed=1, printer=None)
        assert env._link.executed == []
        flight = fly_script(env, ["arm", "takeoff", "land", "disarm"], tmp_path / "y.csv", seed=1, printer=None)
        assert flight.ended == "goal"
    finally:
        env.close()


def test_a_missing_key_is_an_empty_cell_and_a_comma_in_a_state_is_refused(tmp_path):
    path = tmp_path / "log.csv"
    with path.open("w", newline="") as f:
        write_log(f, [("A", 1.0, {"k.x": 1.5}), ("B", 2.0, {"k.y": 2.0})])
    assert path.read_text() == "state,time,k.x,k.y\nA,1.0,1.5,\nB,2.0,,2.0\n"
    with path.open("w") as f, pytest.raises(ValueError, match="holds a comma"):
        write_log(f, [("A,B", 1.0, {})])
    with pytest.raises(ScriptError, match="no event given"):
        parse_events(" , ")


def test_training_records_the_vehicle_time_of_every_sample(tmp_path):
    from aitester.config import RunConfig
    from aitester.train import train
    cfg = RunConfig(run_dir=tmp_path / "run", agent="random", phase="random", episodes=2, max_episode_steps=5,
                    tensorboard=False, progress=False)
    train(cfg, env=make_toy_env(max_episode_steps=5))
    samples = read_run(cfg.run_dir).samples
    assert samples and all(s.t_vehicle is not None for s in samples)
    by_step = {}
    for s in samples:
        by_step.setdefault((s.episode, s.step), []).append(s.t_vehicle)
    assert all(t == sorted(t) for t in by_step.values())
