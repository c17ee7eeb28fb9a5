"""The model's settle file (aitester.settle): which states a step enters and how long they settle, and clear
errors naming the file, line, column and element of a bad file."""

from __future__ import annotations

import json

import pytest

from aitester.config import system_files
from aitester.settle import SettleFileError, load_settle_times, settle_file

STATES = [
    {"name": "Armed", "path": ["Armed"], "stereotypes": ["Armed"]},
    {"name": "Climb_FlyingStraight", "path": ["Climb", "FlyingStraight"], "stereotypes": ["Climb", "FlyingStraight"]},
    {"name": "Climb_TurningLeft", "path": ["Climb", "TurningLeft"], "stereotypes": ["Climb", "TurningLeft"]},
    {"name": "Hover", "path": ["Hover"], "stereotypes": ["PositionHold"]},
]
BY_NAME = {s["name"]: s for s in STATES}


def model_with(tmp_path, text: str):
    model = tmp_path / "Copter.uml"
    model.write_text("<uml/>")
    settle_file(model).write_text(text)
    return model


def entry(seconds, why="the controller's ramp"):
    return {"seconds": seconds, "why": why}


def test_a_step_settles_for_the_longest_settle_time_of_the_parts_it_enters(tmp_path):
    model = model_with(tmp_path, json.dumps({"settle": {"Climb": entry(1.0), "TurningLeft": entry(0.5),
                                                        "PositionHold": entry(2.0)}}))
    times = load_settle_times(model, STATES)
    assert times.entering(BY_NAME["Armed"], BY_NAME["Climb_TurningLeft"]) == 1.0
    assert times.entering(BY_NAME["Climb_FlyingStraight"], BY_NAME["Climb_TurningLeft"]) == 0.5
    assert times.entering(BY_NAME["Climb_TurningLeft"], BY_NAME["Climb_TurningLeft"]) == 0.0
    assert times.entering(BY_NAME["Climb_TurningLeft"], BY_NAME["Hover"]) == 2.0  # named by its stereotype
    assert times.entering(BY_NAME["Hover"], BY_NAME["Armed"]) == 0.0              # not listed


def test_a_model_without_a_settle_file_settles_nowhere(tmp_path):
    model = tmp_path / "Copter.uml"
    model.write_text("<uml/>")
    times = load_settle_times(model, STATES)
    assert times.source is None and times.entering(BY_NAME["Armed"], BY_NAME["Hover"]) == 0.0


@pytest.mark.parametrize("text, where, says", [
    ('{"settle": {"Climb": {"seconds": 1.0, "why": "ramp"},}}', ":1:54>", "Expecting property name"),
    ('{"settle": {\n  "Climb": {"seconds": 1.0, "why": "ramp"},\n  "Cruise": {"seconds": 1.0, "why": "x"}}}',
     ":3:3>", "no state of the machine is named 'Cruise'"),
    ('{"settle": {\n  "Climb": {"seconds": -1, "why": "ramp"}}}', ":2:3>", "must be a number of vehicle seconds"),
    ('{"settle": {\n  "Climb": {"seconds": "1", "why": "ramp"}}}', ":2:3>", "got '1'"),
    ('{"settle": {\n  "Climb": {"seconds": 1.0}}}', ":2:3>", "\"why\" must say what the settle time rests on"),
    ('["Climb"]', ":1:1>", "expected an object with a \"settle\" object"),
])
def test_a_bad_settle_file_is_refused_naming_file_line_column_and_element(tmp_path, text, where, says):
    model = model_with(tmp_path, text)
    with pytest.raises(SettleFileError) as refused:
        load_settle_times(model, STATES)
    message = str(refused.value)
    assert message.startswith(f"<{settle_file(model)}{where}"), message
    assert says in message


def test_the_arducopter_settle_file_names_states_of_its_model():
    """Every entry of the project's settle file is a state or stereotype of ArduCopter.uml's machine (the
    flattened names are the product of the model's states, so the file is checked against them by name)."""
    model, _ = system_files("ArduCopter")
    names = json.loads(settle_file(model).read_text())["settle"]
    states = [{"name": n, "path": [n], "stereotypes": []} for n in names]
    times = load_settle_times(model, states)
    assert times.source == settle_file(model) and set(times.seconds) == set(names)
    assert all(0 < s <= 3.0 for s in times.seconds.values()), "a settle time longer than a window judges nothing"
