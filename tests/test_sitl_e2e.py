"""AITester on real ArduCopter SITL (``$ARDUPILOT_SITL``): one boot per command, two experiments side by side on
their own instances, and the false-alarm audit of shared-models/ArduCopter/ (every event flown on the fault-free
autopilot breaks no shipped constraint; shared-models/ArduCopter/README.md holds the audit's table)."""

from __future__ import annotations

import json
import logging
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from uast_testsupport import SIM_TCP_BASE_PORT, first_free_instance

from aitester.config import gateway_constraints, system_files
from aitester.gateway import DEFAULT_JAR, JAR_ENV

pytestmark = pytest.mark.sitl
BINARY = os.environ.get("ARDUPILOT_SITL")
JAR = Path(os.environ.get(JAR_ENV) or DEFAULT_JAR)
MODEL, CONSTRAINTS = system_files("ArduCopter")
INSTANCES = range(60, 100)
"""SITL instances of this module (tcp 6360 and up), apart from the other SITL tests' 3-6 and 30-59."""

if not BINARY:
    pytest.skip("ARDUPILOT_SITL is not set (path of an ArduCopter SITL binary)", allow_module_level=True)
if not JAR.exists():
    pytest.skip(f"{JAR} is not built yet (./build.sh build)", allow_module_level=True)

AUDIT_FLIGHTS = {
    # every event of ArduCopter.uml at least once; two throttle climbs first give the throttle descent (8-9 m/s
    # after 3 s) the height to stop in
    "events": ["armUAV", "takeoff", "increaseAlt", "turnLeft", "moveForward", "turnRight", "moveBackward",
               "increaseSpeed", "decreaseSpeed", "increaseGroundspeed", "decreaseGroundspeed", "holdSpeed",
               "changePitch", "startLoiter", "turnRight", "moveForward", "turnLeft", "moveBackward", "holdAlt",
               "increaseThrust", "holdAlt", "increaseThrust", "holdAlt", "turnLeft", "moveForward", "flyCircle",
               "holdPosition", "holdAlt", "decreaseThrust", "holdAlt", "decreaseAlt", "turnRight", "moveBackward",
               "landUAV", "disarmUAV"],
    # the published throttle take-off, and a return to launch
    "throttle take-off, RTL": ["armUAV", "increaseThrust", "holdAlt", "RTL", "disarmUAV"],
    "arm, disarm": ["armUAV", "disarmUAV"],
}


@pytest.fixture(scope="module")
def gateway():
    from aitester.gateway import ModelGateway
    with ModelGateway(model=str(MODEL), constraints=gateway_constraints(CONSTRAINTS)) as gw:
        yield gw


def sitl_env(gateway, **kw):
    from aitester.env import UASTestEnv
    return UASTestEnv(MODEL, CONSTRAINTS, gateway=gateway, vehicle="sitl", instance=first_free_instance(INSTANCES),
                      seed=1, **kw)


def boots(caplog) -> int:
    return sum(1 for r in caplog.records if r.name == "uav_commands.vehicles"
               and r.getMessage().startswith(f"starting {BINARY} "))


def test_sitl_boots_once_per_command_and_again_only_after_a_flight(gateway, caplog):
    caplog.set_level(logging.INFO, logger="uav_commands.vehicles")
    env = sitl_env(gateway, max_episode_steps=4)
    try:
        env.reset(seed=1)
        assert boots(caplog) == 1, "the first episode boots SITL again right after its start"
        env.step(env.event_names.index("armUAV"))
        env.reset(seed=2)
        assert boots(caplog) == 2, "a flown SITL is booted again for the next episode"
        _, info = env.reset(seed=3)
        assert boots(caplog) == 2, "a SITL nothing flew since its boot is booted again"
        assert info["state"] == env.initial_state
    finally:
        env.close()


def listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def test_two_experiments_on_different_instances_run_at_once(tmp_path):
    """Two ``aitester experiment --sitl`` with their own --instance: both SITLs serve at the same time, both
    experiments complete, each on its instance."""
    first = first_free_instance(INSTANCES)
    second = first_free_instance(i for i in INSTANCES if i > first)
    runs = {}
    for instance in (first, second):
        out = tmp_path / f"instance-{instance}"
        runs[instance] = (out, subprocess.Popen(
            [sys.executable, "-m", "aitester.cli", "experiment", "--sitl", "--instance", str(instance),
             "--episodes", "1", "--eval-episodes", "1", "--max-episode-steps", "3", "--seed", str(instance),
             "--no-progress", "--no-tensorboard", "--run-dir", str(out)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    both_served = False
    while all(p.poll() is None for _, p in runs.values()) and not both_served:
        both_served = all(listening(SIM_TCP_BASE_PORT + 10 * i) for i in runs)
        time.sleep(0.2)
    for instance, (out, process) in runs.items():
        stdout, stderr = process.communicate(timeout=900)
        assert process.returncode == 0, stderr[-3000:]
        record = json.loads((out / "experiment.json").read_text())
        assert record["vehicle"] == "sitl"
        run = json.loads((out / "aitester-train" / "run.json").read_text())["config"]
        assert run["vehicle"] == "sitl" and run["episodes"] == 1
        assert (out / "report" / "report.md").exists()
    assert both_served, "the two SITLs never served at the same time"


@pytest.mark.parametrize("flight", list(AUDIT_FLIGHTS))
def test_the_fault_free_autopilot_breaks_no_shipped_constraint(gateway, flight):
    """The audit: fault-free ArduCopter SITL flies the events; no constraint of ArduCopter.ocl and
    ArduCopter-faults.ocl fails in any sample, and the rangefinder check F02 is judged in flight."""
    events = AUDIT_FLIGHTS[flight]
    env = sitl_env(gateway, max_episode_steps=len(events))
    failures, f02_judged = [], 0
    try:
        env.reset(seed=1)
        for position, event in enumerate(events, start=1):
            state = env.state
            _, _, terminated, truncated, info = env.step(env.event_names.index(event))
            assert info["correct"], f"{event} is not allowed in {state}"
            assert info["outcome"] == "DONE", f"event {position} {event} in {state}: {info['outcome']} {info['message']}"
            failures += [f"event {position} {event} -> {info['next_state']}: {c}" for c in info["failed"]]
            f02_judged += sum(1 for sample, verdict in zip(info["samples"], info["results"])
                              if 1 <= sample.get("LocationGlobalRelative.altitude_AGL", 0) <= 30
                              and "F02_rangefinder_altitude" not in verdict.undefined)
            assert position == len(events) or not (terminated or truncated), \
                f"the flight ended after event {position} {event}: {info.get('episode_outcome')}"
    finally:
        env.close()
    assert not failures, "\n".join(failures)
    assert f02_judged or flight == "arm, disarm", "F02 was never judged in flight (no rangefinder?)"
