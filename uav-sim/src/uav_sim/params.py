"""The parameter table of a vehicle: ArduPilot's names, MAVLink types and defaults, in a stable order.

Each vehicle lists its own parameters (``uav_sim/vehicles/<name>/params.py``); the simulation parameters below
and one switch per fault are common to all. MAVLink limits names to 16 characters.
"""
from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

INT8 = mavlink.MAV_PARAM_TYPE_INT8
INT16 = mavlink.MAV_PARAM_TYPE_INT16
INT32 = mavlink.MAV_PARAM_TYPE_INT32
REAL32 = mavlink.MAV_PARAM_TYPE_REAL32

PARAM_NAME_MAX_CHARS = 16


@dataclass(frozen=True)
class ParamDef:
    name: str
    default: float
    type: int
    doc: str


SIMULATION_DEFS = [
    ParamDef("SIM_SEED", 0, INT32, "RNG seed used at every (re)boot"),
    ParamDef("SIM_LOCKSTEP", 0, INT8, "1 = vehicle time advances only on MAV_CMD_USER_1 grants"),
    ParamDef("SIM_SPEEDUP", 1, REAL32, "vehicle seconds per wall second, 0 = as fast as possible"),
    ParamDef("SIM_WIND_SPD", 0, REAL32, "m/s mean wind speed"),
    ParamDef("SIM_WIND_DIR", 180, REAL32, "deg direction the wind blows from"),
    ParamDef("SIM_WIND_TURB", 0, REAL32, "m/s turbulence amplitude"),
    ParamDef("SIM_BATT_VOLTAGE", 12.6, REAL32, "V, full-pack open-circuit voltage"),
    ParamDef("SIM_BATT_CAP_AH", 3.3, REAL32, "Ah, true pack capacity"),
    ParamDef("SIM_GPS_NOISE", 0.05, REAL32, "m, GPS position noise (one sigma)"),
]


def vehicle_params(defs: list[ParamDef], faults) -> ParamStore:
    """A vehicle's table at its defaults: its own parameters, the simulation's, then one switch per fault."""
    return ParamStore(defs + SIMULATION_DEFS
                      + [ParamDef(f.param, 0, INT8, f"fault {f.name}: {f.summary}") for f in faults])


class UnknownParameter(KeyError):
    pass


class ParamStore:
    """A vehicle's parameter table, in a stable order (the PARAM_VALUE index)."""

    def __init__(self, defs: list[ParamDef]) -> None:
        self.defs = list(defs)
        for d in self.defs:
            assert len(d.name) <= PARAM_NAME_MAX_CHARS, d.name
        self.index = {d.name: i for i, d in enumerate(self.defs)}
        self.values = {d.name: float(d.default) for d in self.defs}

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    def __len__(self) -> int:
        return len(self.defs)

    def __contains__(self, name: str) -> bool:
        return name in self.index

    def set(self, name: str, value: float) -> float:
        """Store a value as ArduPilot does: integer types are rounded. Returns the stored value."""
        if name not in self.index:
            raise UnknownParameter(name)
        d = self.defs[self.index[name]]
        stored = float(round(value)) if d.type != REAL32 else float(value)
        self.values[name] = stored
        return stored
