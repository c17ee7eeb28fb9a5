"""The vehicles the simulator can be: each a package of its own (modes, control, physics, parameters, faults,
wording) behind the small interface of :class:`uav_sim.vehicles.base.Vehicle`; the server knows none of them."""
from __future__ import annotations

import importlib
from dataclasses import dataclass

DEFAULT_VEHICLE = "copter"
VEHICLE_CLASSES = {"copter": "uav_sim.vehicles.copter.vehicle:Copter", "plane": "uav_sim.vehicles.plane.vehicle:Plane"}
"""--vehicle name -> module:class, imported on demand."""


@dataclass(frozen=True)
class Fault:
    name: str
    param: str
    summary: str


def vehicle_class(name: str):
    """The vehicle class of ``name``; ValueError naming the known vehicles."""
    try:
        module, cls = VEHICLE_CLASSES[name].split(":")
    except KeyError:
        raise ValueError(f"unknown vehicle {name!r}; known vehicles: {', '.join(VEHICLE_CLASSES)}") from None
    return getattr(importlib.import_module(module), cls)


def fault_param(name: str, vehicle: str = DEFAULT_VEHICLE) -> str:
    """The parameter of fault ``name`` of ``vehicle``; raises ValueError naming the vehicle's faults."""
    faults = vehicle_class(vehicle).FAULTS
    for f in faults:
        if f.name == name.upper():
            return f.param
    known = ", ".join(f.name for f in faults)
    raise ValueError(f"unknown fault {name!r}; known faults: {known}") from None
