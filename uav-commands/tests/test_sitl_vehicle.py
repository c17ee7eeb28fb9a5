"""The SITL launcher's lifecycle against real ArduCopter SITL: a stop never waits for SIGTERM's grace (SITL whose
client closed its link with data queued ignores SIGTERM), a boot prints nothing to the terminal, and the copter
has a rangefinder."""

from __future__ import annotations

import logging
import os

import pytest
from uast_testsupport import first_free_instance

from uav_commands import StateObserver, command_set, connect
from uav_commands.vehicles import SitlVehicle

pytestmark = pytest.mark.sitl
SPEEDUP = float(os.environ.get("UAST_SITL_SPEEDUP", "0")) or None
"""SITL's speed-up here; unset: the launcher's default."""


@pytest.fixture
def binary() -> str:
    path = os.environ.get("ARDUPILOT_SITL")
    if not path:
        pytest.skip("ARDUPILOT_SITL is not set")
    return path


def sitl(binary: str) -> SitlVehicle:
    instance = first_free_instance(range(30, 60))
    return SitlVehicle(binary=binary, instance=instance) if SPEEDUP is None else \
        SitlVehicle(binary=binary, instance=instance, speedup=SPEEDUP)


def test_a_reset_after_the_client_closed_its_link_in_flight_never_waits_for_a_kill(binary, caplog):
    """The order that stalled SITL: the client's link is closed while SITL streams to it (take-off in
    progress), then SITL is reset. The old process is gone when reset returns, without the SIGTERM grace
    running out, and the new one flies again."""
    caplog.set_level(logging.INFO, logger="uav_commands.vehicles")
    vehicle_process = sitl(binary)
    with vehicle_process:
        for boot in range(2):
            vehicle = connect(vehicle_process.connection_string, timeout=60.0)
            observer, commands = StateObserver(vehicle), command_set(vehicle)
            result = commands.execute("Arm", observer=observer, window=1.0)
            assert result.outcome.name == "DONE", result.message
            commands.execute("Takeoff", observer=observer, window=1.0)
            vehicle.close()  # data queued for this link: SITL at speed-up > 1 stops draining it
            old = vehicle_process.process
            vehicle_process.reset(seed=boot)
            assert old.poll() is not None, "the old SITL process still runs after reset"
    assert not [r for r in caplog.records if "did not exit on SIGTERM" in r.getMessage()]
    # SITL's port is free again (RuntimeError otherwise)
    assert first_free_instance([vehicle_process.instance]) == vehicle_process.instance


def test_a_boot_prints_nothing_to_the_terminal(binary, capfd):
    """pymavlink's connect retries print "[Errno 111] Connection refused sleeping" while SITL boots: the
    launcher retries itself and logs."""
    with sitl(binary):
        pass
    out, err = capfd.readouterr()
    assert "Connection refused" not in out + err and "sleeping" not in out + err, out + err


def test_the_copter_has_a_rangefinder_reading_its_height(binary):
    """RNGFND1_TYPE 100 (SITL's simulated rangefinder): on the ground it reads its minimum, the RangeFinder
    keys exist."""
    with sitl(binary) as vehicle_process:
        vehicle = connect(vehicle_process.connection_string, timeout=60.0)
        try:
            vehicle.advance_to(vehicle.vehicle_time() + 2.0)
            sample = StateObserver(vehicle).sample()
        finally:
            vehicle.close()
    assert "RangeFinder.distance" in sample, sorted(sample)
    assert 0.0 <= sample["RangeFinder.distance"] < 1.0, sample["RangeFinder.distance"]
