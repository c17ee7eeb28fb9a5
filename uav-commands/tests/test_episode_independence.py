"""An episode flies the same whatever episodes the same connection flew before it: what the command layer keeps
of a vehicle's state belongs to the boot it was learnt in, and a reset (a reboot in place) forgets it, as the
vehicle does. Otherwise a resumed run, or a run whose episodes are flown in another order, flies other episodes."""

from __future__ import annotations

import importlib.util

import pytest
from uast_testsupport import first_free_instance

from uav_commands import Outcome, StateObserver, command_set, connect
from uav_commands.vehicles import EmbeddedVehicle

pytestmark = [pytest.mark.e2e,
              pytest.mark.skipif(importlib.util.find_spec("uav_sim.cli") is None, reason="uav-sim not installed")]


def test_a_reset_forgets_the_speed_target_the_previous_episode_set():
    with EmbeddedVehicle(instance=first_free_instance(range(20, 200)), seed=3) as simulator:
        vehicle = connect(simulator.connection_string, timeout=60)
        try:
            commands, observer = command_set(vehicle), StateObserver(vehicle, period=0.5)
            default = vehicle.parameters["WPNAV_SPEED"] / 100.0
            commands.set_mode("Probe", "GUIDED")  # ArduCopter takes DO_CHANGE_SPEED in AUTO, GUIDED and RTL only
            flown = [commands.execute("IncreaseGroundspeed", observer=observer, window=0.5) for _ in range(2)]
            simulator.reset(seed=3)
            commands.set_mode("Probe", "GUIDED")
            flown.append(commands.execute("IncreaseGroundspeed", observer=observer, window=0.5))
        finally:
            vehicle.close()
    assert [r.outcome for r in flown] == [Outcome.DONE] * 3, [r.message for r in flown]
    assert [r.message for r in flown] == [f"speed target {default + 2:.1f} m/s accepted",
                                          f"speed target {default + 4:.1f} m/s accepted",
                                          f"speed target {default + 2:.1f} m/s accepted"]
