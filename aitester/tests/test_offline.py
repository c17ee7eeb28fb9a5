"""The offline oracle (``aitester eval-log``) on flights the project records itself: a flight with seeded faults
flown live on the embedded simulator through the environment and the real gateway, its telemetry recorded as a
.tlog (and turned into a DataFlash .bin by tests/dataflash_writer.py), then checked offline: the same samples,
the same constraints failing in the same states as live."""

from __future__ import annotations

import csv
import json
import os
import random
import shutil
from pathlib import Path

import pytest

from aitester import cli
from aitester.config import system_files
from aitester.env import UASTestEnv
from aitester.fly import fly_script, parse_events
from aitester.gateway import ModelGateway
from aitester.offline import StateInference, evaluate_log, infer_log, uninferred_runs
from dataflash_writer import tlog_to_dataflash
from uav_commands.flightlog import DATAFLASH_MISSING, FlightLogError, LogSample, read_samples

pytestmark = pytest.mark.e2e

MODEL, CONSTRAINTS = system_files("ArduCopter")
FAULTS = ("POSHOLD_ROLL_OSC", "CIRCLE_YAW_OVERSHOOT")
EVENTS = "armUAV,takeoff,holdPosition,flyCircle,landUAV,disarmUAV"


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    """The flight flown live, its eval-log CSV and its .tlog."""
    folder = tmp_path_factory.mktemp("live")
    env = UASTestEnv(MODEL, CONSTRAINTS, faults=FAULTS, seed=3, max_episode_steps=10)
    try:
        flight = fly_script(env, parse_events(EVENTS), folder / "live.csv", seed=3, printer=None,
                            tlog=folder / "flight.tlog")
    finally:
        env.close()
    assert flight.ended == "goal"
    return flight, folder / "flight.tlog"


@pytest.fixture(scope="module")
def states():
    with ModelGateway(model=MODEL, constraints=[str(c) for c in CONSTRAINTS]) as gateway:
        return gateway.describe()["states"]


def live_failures(flight) -> set[tuple[str, str]]:
    return {(step.next_state, c) for step in flight.steps for c in step.failed}


def offline_failures(capfd, log: Path, **options) -> set[tuple[str, str]]:
    capfd.readouterr()
    assert evaluate_log(log, MODEL, CONSTRAINTS, json=True, **options) == 0
    table = json.loads(capfd.readouterr().out)
    return {(row["state"], c) for row in table for c in row["failed"]}


def test_a_tlog_sampled_offline_gives_the_samples_taken_live(live):
    flight, tlog = live
    with flight.path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    taken_live: dict[float, dict[str, str]] = {}
    for row in rows:
        taken_live.setdefault(float(row["time"]), row)  # a window's first sample repeats the previous one's last
    offline = {s.time: s.sample for s in read_samples(tlog)}
    assert set(taken_live) <= set(offline)
    for t, row in taken_live.items():
        want = {k: float(v) for k, v in row.items() if k not in ("state", "time") and v != ""}
        assert offline[t] == want, f"sample at {t} s"


def test_the_live_violations_are_found_offline_in_the_same_states(live, capfd, tmp_path):
    flight, tlog = live
    found_live = live_failures(flight)
    assert {("PositionHold", "C31_poshold_roll"), ("Loitering_FlyingStraight", "F01_loiter_yaw_rate")} <= found_live
    capfd.readouterr()
    csv_out, per_sample = tmp_path / "samples.csv", tmp_path / "verdicts.csv"
    assert cli.main(["eval-log", "--log", str(tlog), "--json", "--csv-out", str(csv_out),
                     "--per-sample", str(per_sample)]) == 0
    out = capfd.readouterr()
    assert {(r["state"], c) for r in json.loads(out.out) for c in r["failed"]} == found_live
    with csv_out.open(newline="") as f:
        written = list(csv.DictReader(f))
    assert [r["state"] for r in written][:1] == ["Disarmed"] and written[-1]["state"] == "Landed"
    assert f"{len(written)} with an inferred state" in out.err
    assert "maps to no flight-data key" not in out.err  # only the model's keys are written
    with per_sample.open(newline="") as f:
        verdicts = list(csv.DictReader(f))
    assert [(v["state"], float(v["time"])) for v in verdicts] == [(r["state"], float(r["time"])) for r in written]
    assert {v["state"] for v in verdicts if v["C31_poshold_roll"] == "failed"} == {"PositionHold"}


def test_a_dataflash_log_of_the_flight_finds_the_same_violations(live, capfd, tmp_path):
    flight, tlog = live
    dataflash = tlog_to_dataflash(tlog, tmp_path / "flight.bin")
    assert offline_failures(capfd, dataflash) == live_failures(flight)
    from_tlog = {s.time: s for s in read_samples(tlog)}
    from_bin = list(read_samples(dataflash))
    assert [s.time for s in from_bin] == sorted(from_tlog)
    for s in from_bin:
        assert (s.mode, s.armed) == (from_tlog[s.time].mode, from_tlog[s.time].armed)
        assert set(from_tlog[s.time].sample) - set(s.sample) == {"UAV.airspeed", "RangeFinder.voltage"}
        assert s.sample["Attitude.roll"] == pytest.approx(from_tlog[s.time].sample["Attitude.roll"], abs=0.01)
    assert {"UAV.airspeed", "RangeFinder.voltage"} <= set(DATAFLASH_MISSING)


def sample(t, mode, armed, altitude=0.0, climb=0.0, yaw_rate=0.0, boot=0):
    return LogSample(t, boot, {"LocationGlobalRelative.altitude_AGL": altitude, "Barometer.climb_rate": climb,
                               "Attitude.yaw_rate": yaw_rate}, mode, armed)


def test_states_are_inferred_from_arming_modes_and_vertical_motion_and_unknown_ones_are_reported(states):
    flight = [
        sample(0.0, None, None),
        sample(0.5, "STABILIZE", False),
        sample(1.0, "GUIDED", True),
        sample(1.5, "GUIDED", True, 0.3, 1.0),
        sample(2.0, "GUIDED", True, 10.0, 0.1),
        sample(2.5, "GUIDED", True, 10.0, 0.1),
        sample(3.0, "GUIDED", True, 12.0, 1.0, yaw_rate=-30.0),
        sample(3.5, "GUIDED", True, 11.0, -1.0),
        sample(4.0, "LOITER", True, 11.0, 0.0, yaw_rate=30.0),
        sample(4.5, "CIRCLE", True, 11.0, 0.0, yaw_rate=60.0),
        sample(5.0, "POSHOLD", True, 11.0),
        sample(5.5, "AUTOTUNE", True, 11.0),
        sample(6.0, "LAND", True, 0.0, -0.5),
        sample(6.5, "LAND", False),
        sample(0.5, "STABILIZE", False, boot=1),
        sample(0.5, "GUIDED", True, 20.0, 1.0, boot=2),  # a log that begins in the air saw no take-off
    ]
    inferred = StateInference(states).infer(flight)
    assert [i.state for i in inferred] == [
        None, "Disarmed", "Armed", "TakeOff", None, None, "Climb_TurningLeft", "Descent_FlyingStraight",
        "Loitering_TurningRight", "Loitering_FlyingStraight", "PositionHold", None, "Landing", "Landed",
        "Disarmed", "Climb_FlyingStraight"]
    assert "armed" in inferred[0].reason
    assert "the event flown" in inferred[4].reason
    assert "AUTOTUNE is no phase" in inferred[11].reason
    runs = uninferred_runs(inferred)
    assert len(runs) == 3 and runs[1].startswith("boot 0, t=2.0..2.5 s: 2 samples in mode GUIDED")


def test_a_log_that_cannot_be_read_is_an_error_naming_the_file(tmp_path, capfd, states):
    for seed in range(20):  # noise that pymavlink's .tlog index and parser each trip over in their own way
        not_a_log = tmp_path / f"noise-{seed}.tlog"
        not_a_log.write_bytes(random.Random(seed).randbytes(4096))
        with pytest.raises(FlightLogError, match=str(not_a_log)):
            infer_log(not_a_log, states)
    not_dataflash = tmp_path / "noise.bin"
    not_dataflash.write_bytes(random.Random(1).randbytes(4096))
    with pytest.raises(FlightLogError, match=str(not_dataflash)):
        infer_log(not_dataflash, states)
    (tmp_path / "flight.txt").write_text("x")
    for name in ("missing.bin", "flight.txt"):
        assert cli.main(["eval-log", "--log", str(tmp_path / name)]) == 2
        assert str(tmp_path / name) in capfd.readouterr().err


@pytest.mark.sitl
@pytest.mark.skipif(not os.environ.get("ARDUPILOT_SITL"), reason="needs ARDUPILOT_SITL (an ArduCopter SITL binary)")
def test_the_dataflash_log_of_real_sitl_is_read_with_the_states_flown(tmp_path, states):
    env = UASTestEnv(MODEL, CONSTRAINTS, vehicle="sitl", seed=1, max_episode_steps=10)
    try:
        fly_script(env, parse_events("armUAV,takeoff,holdPosition,landUAV"), tmp_path / "live.csv", seed=1,
                   printer=None)
        logs = sorted(Path(env._link._simulator.workdir, "logs").glob("*.BIN"), key=lambda p: p.stat().st_mtime)
        assert logs, "SITL wrote no DataFlash log"
        dataflash = Path(shutil.copy(logs[-1], tmp_path / "sitl.bin"))
    finally:
        env.close()
    inferred = infer_log(dataflash, states)
    flown = [i.state for i in inferred if i.state is not None]
    order = [s for n, s in enumerate(flown) if n == 0 or flown[n - 1] != s]
    assert [s for s in order if s in ("Armed", "TakeOff", "PositionHold", "Landing")] == [
        "Armed", "TakeOff", "PositionHold", "Landing"]
    keys = set().union(*(i.sample.sample for i in inferred))
    assert {"Attitude.roll", "LocationGlobalRelative.altitude_AGL", "Battery.voltage", "UAV.groundspeed"} <= keys
