"""What a flight event and the autopilot said during each step reaches steps.csv (``message`` and
``autopilot``), one physical line per row, and runs recorded before those columns still read and resume."""

from __future__ import annotations

import logging

from aitester.results import STEPS_COLUMNS, STEPS_COLUMNS_BEFORE_MESSAGES, RunWriter, StepRecord, \
    format_statustexts, read_run

REFUSAL = "DENIED: PreArm: RTL mode not armable"
TEXTS = [(4.04, "CRITICAL", "PreArm: RTL mode not armable"), (4.1, "INFO", "two\nlines")]


def config(tmp_path) -> dict:
    model = tmp_path / "m.uml"
    model.write_text("<uml/>")
    return {"agent": "random", "seed": 3, "episodes": 1, "phase": "random", "model": str(model),
            "constraints": str(model), "faults": [], "vehicle": "embedded", "window": 3.0, "sample_period": 0.5,
            "max_episode_steps": 60, "hyperparameters": {}, "model_info": {}}


def step(number: int, **kw) -> StepRecord:
    return StepRecord(episode=0, step=number, state="Disarmed", action=10, event="armUAV", correct=True,
                      next_state="Armed", reward=1.0, failed=(), undefined=(), outcome="REFUSED", t_vehicle=4.6,
                      t_wall=0.01, **kw)


def test_the_autopilot_column_gives_time_severity_and_text_on_one_line():
    assert format_statustexts(TEXTS) == "4.0 s CRITICAL: PreArm: RTL mode not armable | 4.1 s INFO: two lines"
    assert format_statustexts([]) == ""


def test_message_and_autopilot_round_trip_one_row_per_line(tmp_path):
    run_dir = tmp_path / "run"
    recorded = step(0, message=REFUSAL + "\n(second line)", autopilot=format_statustexts(TEXTS))
    with RunWriter(run_dir, config(tmp_path)) as writer:
        writer.write_step(recorded)
    lines = (run_dir / "steps.csv").read_text().splitlines()
    assert len(lines) == 2 and lines[0].endswith(",message,autopilot")
    (read,) = read_run(run_dir).steps
    assert read.message == REFUSAL + " (second line)"
    assert read.autopilot == "4.0 s CRITICAL: PreArm: RTL mode not armable | 4.1 s INFO: two lines"


def test_a_run_recorded_before_the_message_columns_reads_and_resumes(tmp_path):
    run_dir = tmp_path / "run"
    with RunWriter(run_dir, config(tmp_path)) as writer:
        writer.write_step(step(0))
    steps_csv = run_dir / "steps.csv"
    old_row = "0,0,Disarmed,10,armUAV,1,Armed,1.0,,,REFUSED,4.6,0.01"
    steps_csv.write_text(",".join(STEPS_COLUMNS_BEFORE_MESSAGES) + "\n" + old_row + "\n")
    (run_dir / "episodes.csv").write_text("episode,return,length,outcome,path,unique_violations,n_unique,t_wall,"
                                          "seed\n0,1.0,1,truncated,Disarmed > Armed,,0,0.5,9\n")
    assert read_run(run_dir).steps == [step(0)]
    with RunWriter(run_dir, config(tmp_path), resume=True) as writer:
        writer.write_step(step(1, message=REFUSAL))
    lines = steps_csv.read_text().splitlines()
    assert lines[0] == ",".join(STEPS_COLUMNS) and lines[1] == old_row + ",,"
    assert [s.message for s in read_run(run_dir).steps] == ["", REFUSAL]


def test_run_log_records_the_warnings_and_autopilot_messages_of_the_run_while_it_is_open(tmp_path):
    run_dir = tmp_path / "run"
    with RunWriter(run_dir, config(tmp_path)):
        logging.getLogger("autopilot").critical("PreArm: RTL mode not armable")
        logging.getLogger("aitester.env").warning("vehicle stopped answering; episode aborted")
    logging.getLogger("aitester.env").warning("after the run")
    log = (run_dir / "run.log").read_text()
    assert "CRITICAL autopilot: PreArm: RTL mode not armable" in log
    assert "WARNING aitester.env: vehicle stopped answering; episode aborted" in log
    assert "after the run" not in log
