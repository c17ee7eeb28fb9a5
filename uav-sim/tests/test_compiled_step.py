"""The compiled step (uav_sim.compiled: Cython builds of the copter's loop, physics and controllers, the world and
the maths) is what runs, is current, and flies exactly as the interpreted sources do: the same floats, bit for
bit, at every physics step of a flight through every mode with turbulence, gusts and faults on."""
from __future__ import annotations

import json
import os
import subprocess
import sys

from uav_sim import compiled

FLIGHT = os.path.join(os.path.dirname(__file__), "all_modes_flight.py")


def test_the_copter_step_is_compiled_from_the_current_sources():
    assert compiled.not_current() == [], "build them: ./build.sh build"


def test_compiled_and_interpreted_steps_give_the_same_state_at_every_step():
    runs = [subprocess.Popen([sys.executable, FLIGHT, *way], stdout=subprocess.PIPE, text=True)
            for way in ((), ("--interpreted",))]
    compiled_run, interpreted_run = (json.loads(p.communicate(timeout=600)[0]) for p in runs)
    assert compiled_run["not_current"] == []
    assert len(interpreted_run["not_current"]) == len(compiled.COMPILED)  # the reference really ran interpreted
    flown = {p["mode"] for p in compiled_run["phases"] if p["armed"]}
    assert flown >= {"GUIDED", "LOITER", "POSHOLD", "ALT_HOLD", "STABILIZE", "DRIFT", "BRAKE", "CIRCLE", "RTL",
                     "LAND"}
    assert max(p["alt"] for p in compiled_run["phases"]) > 15.0
    for ours, reference in zip(compiled_run["phases"], interpreted_run["phases"], strict=True):
        assert ours == reference, ours["phase"]
