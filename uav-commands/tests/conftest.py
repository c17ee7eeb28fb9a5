"""Vehicles for the command-layer tests: the embedded simulator (what CI flies) and, when ``ARDUPILOT_SITL``
names a binary, real ArduCopter SITL. Both listen on 127.0.0.1 only from our side."""

from __future__ import annotations

import importlib.util
import os

import pytest
from uast_testsupport import first_free_instance, start_flight

from uav_commands.vehicles import SITL_COPTER_PARAMETERS, SITL_RANGEFINDER, EmbeddedVehicle, SitlVehicle

SITL_INSTANCE = int(os.environ.get("UAST_SITL_INSTANCE", "3"))
"""SITL -I instance (tcp 5760 + 10 * I), away from 0 so as not to collide with anyone's SITL."""
SITL_SPEEDUP = float(os.environ.get("UAST_SITL_SPEEDUP", "5"))
SITL_FLIP_PARAMETERS = {name: value for name, value in SITL_COPTER_PARAMETERS.items() if name not in SITL_RANGEFINDER}
"""The copter without its rangefinder: past 90 deg of roll (the Flip verb) SITL's simulated rangefinder reads
+inf, which ArduCopter 4.5.6's read_rangefinder converts to uint16 centimetres, and SITL aborts on the
floating-point exception ("ERROR: Floating point exception - aborting"), at any speed-up."""


def embedded_available() -> bool:
    return importlib.util.find_spec("uav_sim.cli") is not None


def start_vehicle(kind: str):
    if kind == "embedded":
        if not embedded_available():
            pytest.skip("uav-sim has no CLI yet (uav_sim.cli missing)")
        simulator = EmbeddedVehicle(instance=first_free_instance(range(20, 200)), speedup=0, seed=7)
    else:
        binary = os.environ.get("ARDUPILOT_SITL")
        if not binary:
            pytest.skip("ARDUPILOT_SITL is not set")
        simulator = SitlVehicle(binary=binary, instance=SITL_INSTANCE, speedup=SITL_SPEEDUP,
                                parameters=SITL_FLIP_PARAMETERS)
    return start_flight(simulator)


VEHICLES = [pytest.param("embedded", marks=pytest.mark.e2e), pytest.param("sitl", marks=pytest.mark.sitl)]


@pytest.fixture(scope="module", params=VEHICLES)
def flight(request):
    """A vehicle for a whole module: the module's tests fly one flight, in file order."""
    f = start_vehicle(request.param)
    yield f
    f.vehicle.close()
    f.simulator.stop()


@pytest.fixture(params=VEHICLES)
def own_flight(request):
    """A vehicle for one test (which may break it)."""
    f = start_vehicle(request.param)
    yield f
    f.vehicle.close()
    f.simulator.stop()
