"""The fault table is what the multi-seed report counts (shared-models/ArduCopter/faults.json): every seeded
fault of the embedded simulator, flown through the real gateway on a sequence of model events that exposes it,
violates at least one of the constraints the table lists for it, and the same flight without the fault violates
none of them. A deep fault is latent until a condition on the flight holds: its shortest triggering flight
violates a listed constraint, the same flight missing the trigger condition does not, and fault-free neither
does."""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path

import pytest

from aitester.config import SHARED_MODELS, RunConfig, gateway_constraints, system_files
from aitester.env import UASTestEnv
from aitester.fly import fly_script
from aitester.gateway import DEFAULT_JAR, JAR_ENV, ModelGateway
from uav_sim.vehicles.copter.faults import DEEP_FAULTS

pytestmark = pytest.mark.e2e

JAR = Path(os.environ.get(JAR_ENV) or DEFAULT_JAR)
MODEL, DEFAULT_CONSTRAINTS = system_files("ArduCopter")
CONSTRAINTS = (*DEFAULT_CONSTRAINTS, SHARED_MODELS / "ArduCopter" / "deep-faults.ocl")
TABLE = json.loads((SHARED_MODELS / "ArduCopter" / "faults.json").read_text())["faults"]

if not JAR.exists():
    pytest.skip(f"{JAR} is not built yet (./build.sh build)", allow_module_level=True)

WINDOW = RunConfig.window
"""Seconds per event: the window a run flies unless told otherwise (``aitester train``, ``random``,
``experiment``), the one whose violations the multi-seed report counts as faults found."""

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


DEEP_WINDOW = 3.0
"""Seconds per event of the Random agent's episodes (DESIGN.md): the speeds, heights and times the deep faults'
triggers read are those its flights reach (a take-off flies until it is at 10 m)."""

CLIMB = ["armUAV", "takeoff", "increaseAlt"]
HOLD = ["armUAV", "takeoff", "holdAlt"]
DEEP_FLIGHTS = {  # fault: (the shortest flight that triggers and exposes it, the same flight missing its trigger)
    "POSHOLD_ENTRY_SINK": (HOLD + ["moveForward", "holdPosition"], HOLD + ["holdPosition"]),
    "LOITER_CLIMB_CARRY": (CLIMB + ["startLoiter"], ["armUAV", "takeoff", "startLoiter"]),
    "LAND_ENTRY_PLUNGE": (HOLD + ["moveForward", "landUAV"], HOLD + ["landUAV"]),
    "YAW_WINDUP_CW": (HOLD + ["turnRight", "moveForward"] * 4,
                      HOLD + ["turnRight", "moveForward"] * 3 + ["turnLeft", "moveForward"]),
    "AIRBORNE_YAW_DRIFT": (CLIMB + ["moveForward"] * 10 + ["holdPosition"],
                           CLIMB + ["moveForward"] * 5 + ["holdPosition"]),
    "CLIMB_CEILING": (["armUAV", "takeoff"] + ["increaseAlt"] * 7, ["armUAV", "takeoff"] + ["increaseAlt"] * 3),
    "BATT_SAG_WOBBLE": (CLIMB + ["moveForward"] * 8 + ["holdAlt"], CLIMB + ["moveForward"] * 3 + ["holdAlt"]),
    "FAR_DESCENT_CLIMB": (CLIMB + ["moveForward"] * 5 + ["decreaseAlt"], CLIMB + ["moveForward"] * 2 + ["decreaseAlt"]),
    "HIGH_LEFT_TURN_WOBBLE": (["armUAV", "takeoff"] + ["increaseAlt"] * 4 + ["turnLeft"],
                              ["armUAV", "takeoff"] + ["increaseAlt"] * 4 + ["turnRight"]),
    "CIRCLE_HIGH_FAST_SPIN": (["armUAV", "takeoff"] + ["increaseAlt"] * 2 + ["moveForward", "flyCircle"],
                              ["armUAV", "takeoff"] + ["increaseAlt"] * 2 + ["flyCircle"]),
    "ALTHOLD_CLIMB_CARRY": (CLIMB + ["holdAlt"], HOLD),
    "FAR_LOW_POSHOLD_ROLL": (["armUAV", "takeoff", "decreaseAlt"] + ["moveForward"] * 3 + ["holdPosition"],
                             ["armUAV", "takeoff", "decreaseAlt", "moveForward", "holdPosition"]),
    "RNGFND_HIGH_DROPOUT": (HOLD + ["holdPosition", "startLoiter", "holdAlt"],
                            ["armUAV", "takeoff", "decreaseAlt", "holdPosition", "startLoiter", "holdAlt"]),
    "BATT_VOLT_DRIFT": (CLIMB + ["moveForward"] * 5, CLIMB + ["moveForward"]),
}


@pytest.fixture(scope="module")
def gateway():
    with ModelGateway(MODEL, gateway_constraints(CONSTRAINTS)) as gw:
        yield gw


def violated(gateway, events, faults, tmp_path, window=WINDOW) -> set[str]:
    # no instance named: the environment reserves a free one under its lock file (aitester.instances), never one
    # whose lock another session's run holds before its simulator has bound the port
    env = UASTestEnv(MODEL, CONSTRAINTS, gateway=gateway, seed=1, faults=faults, window=window,
                     max_episode_steps=len(events) + 1)
    try:
        log = fly_script(env, events, tmp_path / "flight.csv", seed=1, printer=None)
    finally:
        env.close()
    return {c for step in log.steps for c in step.failed}


@pytest.fixture(scope="module")
def fault_free(gateway, tmp_path_factory):
    """The constraints a deep-window flight violates with no fault, flown once per event sequence."""
    @functools.cache
    def fly(events: tuple[str, ...]) -> frozenset[str]:
        return frozenset(violated(gateway, list(events), [], tmp_path_factory.mktemp("free"), DEEP_WINDOW))
    return lambda events: fly(tuple(events))


def test_every_fault_of_the_table_has_an_exposing_flight():
    assert set(EXPOSING) | set(DEEP_FLIGHTS) == set(TABLE)
    assert set(DEEP_FLIGHTS) == {f.name for f in DEEP_FAULTS}
    assert {f: TABLE[f]["depth"] for f in DEEP_FLIGHTS} == {f: len(DEEP_FLIGHTS[f][0]) for f in DEEP_FLIGHTS}


@pytest.mark.parametrize("fault", sorted(EXPOSING))
def test_the_fault_violates_a_listed_constraint_and_the_flight_without_it_none(gateway, fault, tmp_path):
    listed = set(TABLE[fault]["constraints"])
    with_fault = violated(gateway, EXPOSING[fault], [fault], tmp_path)
    without = violated(gateway, EXPOSING[fault], [], tmp_path)
    assert with_fault & listed, f"{fault}: violated {sorted(with_fault)}, none of {sorted(listed)}"
    assert not without & listed, f"without {fault}: violated {sorted(without & listed)}"


@pytest.mark.parametrize("fault", sorted(DEEP_FLIGHTS))
def test_a_deep_fault_violates_a_listed_constraint_only_once_its_trigger_held(gateway, fault_free, fault, tmp_path):
    exposing, missing = DEEP_FLIGHTS[fault]
    listed = set(TABLE[fault]["constraints"])
    triggered = violated(gateway, exposing, [fault], tmp_path, DEEP_WINDOW)
    assert triggered & listed, f"{fault}: {exposing} violated {sorted(triggered)}, none of {sorted(listed)}"
    latent = violated(gateway, missing, [fault], tmp_path, DEEP_WINDOW)
    assert not latent & listed, f"{fault}: {missing} (trigger missed) violated {sorted(latent & listed)}"
    for events in (exposing, missing):
        assert not fault_free(events) & listed, f"without {fault}: {events} violated {sorted(fault_free(events) & listed)}"


FAULT_FREE_ANOMALIES = {  # a fault-free Random flight of seed 1 (episode) that violated constraints: why it no longer does
    "RTL after a speed change (episode 66)": (
        ["armUAV", "increaseThrust", "increaseAlt", "turnRight", "startLoiter", "increaseSpeed", "increaseAlt",
         "moveForward", "increaseAlt", "holdSpeed", "changePitch", "holdSpeed", "increaseGroundspeed", "increaseAlt",
         "increaseGroundspeed", "flyCircle", "turnRight", "RTL", "disarmUAV"],
        "C19/C20 at 12.1-13.8 m/s: RTL flew home at the 16 m/s of increaseGroundspeed, not at WPNAV_SPEED's 10"),
    "GUIDED entered in a fast descent (episode 78)": (
        ["armUAV", "increaseThrust", "holdAlt", "decreaseThrust", "turnLeft", "startLoiter"],
        "C08/C46/C40 at 90 deg on the ground: GUIDED stopped a 6.9 m/s descent at WPNAV_ACCEL_Z alone and it tipped "
        "over on impact"),
}


@pytest.mark.parametrize("flight", sorted(FAULT_FREE_ANOMALIES))
def test_a_fault_free_flight_that_once_violated_now_violates_nothing(gateway, flight, tmp_path):
    """Judged by the constraints a run loads by default (``aitester random``, ``experiment``), whose violations
    the report counts."""
    events, why = FAULT_FREE_ANOMALIES[flight]
    run_files = {str(f.resolve()) for f in DEFAULT_CONSTRAINTS}
    run_constraints = {c["id"] for c in gateway.describe()["constraints"] if str(Path(c["file"]).resolve()) in run_files}
    assert violated(gateway, events, [], tmp_path) & run_constraints == set(), why


THROTTLE_TAKE_OFF_HOLD = ["armUAV", "increaseThrust", "holdAlt"]
"""ALT_HOLD entered at the 8 m/s climb of the throttle take-off (IncreaseThrust from Armed), the fastest climb the
model's events fly."""


def test_althold_brakes_a_throttle_take_off_without_a_false_alarm_and_the_carry_fault_still_shows(gateway, fault_free,
                                                                                                   tmp_path):
    """Fault-free, ALT_HOLD brakes the climb within AltitudeHold's settle time (ArduCopter.settle.json) and holds
    its altitude without flying back down: D10_althold_climb_rate holds. With ALTHOLD_CLIMB_CARRY on, the same
    flight carries on climbing, and D10 fails."""
    assert "D10_althold_climb_rate" not in fault_free(THROTTLE_TAKE_OFF_HOLD)
    assert "D10_althold_climb_rate" in violated(gateway, THROTTLE_TAKE_OFF_HOLD, ["ALTHOLD_CLIMB_CARRY"], tmp_path,
                                                DEEP_WINDOW)
