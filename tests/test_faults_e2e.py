"""The fault table is what the multi-seed report counts (shared-models/ArduCopter/faults.json): every seeded
fault of the embedded simulator, flown through the real gateway on a sequence of model events that exposes it,
violates at least one of the constraints the table lists for it, and the same flight without the fault violates
none of them."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from uast_testsupport import first_free_instance

from aitester.config import SHARED_MODELS, gateway_constraints, system_files
from aitester.env import UASTestEnv
from aitester.fly import fly_script
from aitester.gateway import DEFAULT_JAR, JAR_ENV, ModelGateway

pytestmark = pytest.mark.e2e

JAR = Path(os.environ.get(JAR_ENV) or DEFAULT_JAR)
MODEL, CONSTRAINTS = system_files("ArduCopter")
TABLE = json.loads((SHARED_MODELS / "ArduCopter" / "faults.json").read_text())["faults"]

if not JAR.exists():
    pytest.skip(f"{JAR} is not built yet (./build.sh build)", allow_module_level=True)

WINDOW = 8.0
"""Seconds per event: the take-off window then covers the climb past the target (TAKEOFF_OVERSHOOT), and the
arm window stays under the 10 s after which an armed copter on the ground disarms itself."""

TAKEOFF = ["armUAV", "takeoff"]
EXPOSING = {
    "TAKEOFF_OVERSHOOT": TAKEOFF,
    "CIRCLE_YAW_OVERSHOOT": TAKEOFF + ["flyCircle"],
    "POSHOLD_ROLL_OSC": TAKEOFF + ["holdPosition"],
    "RNGFND_STUCK": TAKEOFF + ["increaseAlt", "increaseAlt"],
    "RNGFND_LIE": TAKEOFF + ["holdPosition"],
    "BATT_CLIFF": TAKEOFF + ["increaseAlt"] + ["holdSpeed"] * 12,   # until the small pack sags
    "GPS_GLITCH": TAKEOFF + ["holdPosition"],                        # the first glitch comes during take-off
    "MOTOR_WEAK": TAKEOFF + ["holdPosition"],
    "GUST": TAKEOFF + ["holdPosition"],
}


@pytest.fixture(scope="module")
def gateway():
    with ModelGateway(MODEL, gateway_constraints(CONSTRAINTS)) as gw:
        yield gw


def violated(gateway, events, faults, tmp_path) -> set[str]:
    env = UASTestEnv(MODEL, CONSTRAINTS, gateway=gateway, seed=1, faults=faults, window=WINDOW,
                     max_episode_steps=len(events) + 1, instance=first_free_instance(range(40, 200)))
    try:
        log = fly_script(env, events, tmp_path / "flight.csv", seed=1, printer=None)
    finally:
        env.close()
    return {c for step in log.steps for c in step.failed}


def test_every_fault_of_the_table_has_an_exposing_flight():
    assert set(EXPOSING) == set(TABLE)


@pytest.mark.parametrize("fault", sorted(TABLE))
def test_the_fault_violates_a_listed_constraint_and_the_flight_without_it_none(gateway, fault, tmp_path):
    listed = set(TABLE[fault]["constraints"])
    with_fault = violated(gateway, EXPOSING[fault], [fault], tmp_path)
    without = violated(gateway, EXPOSING[fault], [], tmp_path)
    assert with_fault & listed, f"{fault}: violated {sorted(with_fault)}, none of {sorted(listed)}"
    assert not without & listed, f"without {fault}: violated {sorted(without & listed)}"
