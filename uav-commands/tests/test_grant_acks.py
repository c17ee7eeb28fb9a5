"""Lockstep grants acknowledged only when refused (``UastVehicle.ack_every_grant`` off): the simulator sends no
COMMAND_ACK for an accepted grant, whose closing SYSTEM_TIME says it ran, so a lockstep episode costs a quarter
fewer messages; the flights and samples are those of a grant acknowledged every time, bit for bit, and a refused
grant still fails the wait at once (docs/INTERFACES.md "Lockstep")."""

from __future__ import annotations

import importlib.util

import pytest
from uast_testsupport import first_free_instance, fly_then_reset

from uav_commands import StateObserver, VehicleLost, command_set, connect
from uav_commands.link import LOCKSTEP_GRANT_COMMAND
from uav_commands.vehicles import EmbeddedVehicle

pytestmark = [pytest.mark.e2e,
              pytest.mark.skipif(importlib.util.find_spec("uav_sim.cli") is None, reason="uav-sim not installed")]

PERIOD = 0.5
FLIGHT = ("Arm", "Takeoff", "Disarm", "TurnRight", "MoveForward", "HoldAltitude", "FlyCircle", "Flip", "Land")
"""Arm's wait until armable takes one round trip per grant, the others pipeline theirs; Disarm is refused in
flight (a window with nothing to check); TurnRight re-sends its setpoint before every grant."""
AFTER_RESET = ("Arm", "Takeoff", "ChangeRoll")


def fly(ack_every_grant: bool) -> tuple[list[tuple], int, int]:
    """Fly :data:`FLIGHT`, reset the vehicle, fly :data:`AFTER_RESET`: each event's record, the grants sent and
    the COMMAND_ACKs of grants received."""
    with EmbeddedVehicle(instance=first_free_instance(range(20, 200)), seed=5) as simulator:
        vehicle = connect(simulator.connection_string, timeout=60)
        grant_acks = [0]

        def count(_vehicle, _name, msg) -> None:
            if msg.command == LOCKSTEP_GRANT_COMMAND:
                grant_acks[0] += 1

        try:
            vehicle.ack_every_grant = ack_every_grant
            vehicle.add_message_listener("COMMAND_ACK", count)
            commands, observer = command_set(vehicle), StateObserver(vehicle, period=PERIOD)
            grants = vehicle.grants
            records = fly_then_reset(simulator, commands, observer, FLIGHT, AFTER_RESET)
            vehicle.advance_to(vehicle.vehicle_time() + 0.1)  # advance_to's own grant
            return records, vehicle.grants - grants, grant_acks[0]
        finally:
            vehicle.close()


def test_grants_acknowledged_only_when_refused_fly_as_every_grant_acknowledged():
    refusals_only, grants, acks = fly(ack_every_grant=False)
    every_grant, old_grants, old_acks = fly(ack_every_grant=True)
    for a, b in zip(refusals_only, every_grant, strict=True):
        assert a == b, f"{a[0]}: differs"
    assert grants == old_grants > 100
    assert acks == 0
    assert old_acks >= old_grants  # connect's and the reset's grants come before the count starts


def test_a_refused_grant_still_ends_the_wait_with_its_result():
    with EmbeddedVehicle(instance=first_free_instance(range(20, 200)), seed=5) as simulator:
        vehicle = connect(simulator.connection_string, timeout=60)
        try:
            vehicle.advance_to(vehicle.vehicle_time() + 0.1)
            vehicle.parameters["SIM_LOCKSTEP"] = 0  # the simulator runs free now and refuses every grant
            vehicle.wait_wall(lambda: vehicle.parameters["SIM_LOCKSTEP"] == 0, 10, "SIM_LOCKSTEP 0")
            with pytest.raises(VehicleLost, match="refused with DENIED"):
                vehicle.advance_to(vehicle.vehicle_time() + 0.1)
        finally:
            vehicle.close()
