"""Pipelined lockstep grants (``UastVehicle.advance_through``): in lockstep an event's window costs one round trip
to the simulator per sample, not one per completion check, and flies exactly as one round trip per grant did:
the same outcomes, times and samples, bit for bit (docs/INTERFACES.md "Lockstep")."""

from __future__ import annotations

import importlib.util

import pytest
from uast_testsupport import first_free_instance

from uav_commands import StateObserver, command_set, connect
from uav_commands.commands import WAIT_STEP
from uav_commands.vehicles import EmbeddedVehicle

pytestmark = [pytest.mark.e2e,
              pytest.mark.skipif(importlib.util.find_spec("uav_sim.cli") is None, reason="uav-sim not installed")]

PERIOD = 0.5
FLIGHT = ("Arm", "Takeoff", "TurnRight", "MoveForward", "ChangeRoll", "HoldAltitude", "FlyCircle", "Flip", "Land")
"""TurnRight re-sends, at every check, a velocity along the nose of the moment it is taken while the vehicle
turns, so the instant each re-send is taken shows in the flight; Flip's completion latches between samples."""
FAULTS = ("CIRCLE_YAW_OVERSHOOT",)


def fly(pipelined: bool) -> tuple[list[tuple], list[tuple[int, int, int]]]:
    """Fly :data:`FLIGHT` on a fresh simulator: each event's record, and its (samples, grants, round trips)."""
    with EmbeddedVehicle(instance=first_free_instance(range(20, 200)), seed=5, faults=FAULTS) as simulator:
        vehicle = connect(simulator.connection_string, timeout=60)
        try:
            vehicle.pipelined_grants = pipelined
            commands, observer = command_set(vehicle), StateObserver(vehicle, period=PERIOD)
            records, costs = [], []
            for event in FLIGHT:
                grants, round_trips = vehicle.grants, vehicle.round_trips
                r = commands.execute(event, observer=observer, window=3.0)
                records.append((event, r.outcome, r.message, r.t_start, r.t_accepted, r.t_end, r.mode, r.armed,
                                r.sample_times, r.samples))
                costs.append((len(r.samples), vehicle.grants - grants, vehicle.round_trips - round_trips))
            return records, costs
        finally:
            vehicle.close()


def test_pipelined_grants_fly_exactly_as_one_round_trip_per_grant():
    pipelined, pipelined_costs = fly(pipelined=True)
    one_each, one_each_costs = fly(pipelined=False)
    for a, b in zip(pipelined, one_each):
        assert a[:8] == b[:8], f"{a[0]}: outcome, message, times, mode, armed differ"
        assert a[8] == b[8], f"{a[0]}: sample times differ"
        assert a[9] == b[9], f"{a[0]}: samples differ"
    assert [r[1].name for r in pipelined].count("DONE") >= len(FLIGHT) - 1, [r[:3] for r in pipelined]
    checks_per_sample = round(PERIOD / WAIT_STEP)
    for event, (samples, grants, round_trips), (_, old_grants, old_round_trips) in zip(
            FLIGHT, pipelined_costs, one_each_costs):
        assert old_grants == old_round_trips and grants <= old_grants, event
        if event != "Arm":  # Arm waits for the vehicle to become armable: one round trip per check
            assert old_grants == samples * checks_per_sample, event
            assert round_trips == samples, f"{event}: one round trip per sample"
    # once armed, Arm has no setpoint to re-send and nothing to check between samples: one grant per sample
    arm = FLIGHT.index("Arm")
    assert pipelined_costs[arm][1] <= one_each_costs[arm][1] - (pipelined_costs[arm][0] - 1) * (checks_per_sample - 1)
