"""One ArduPlane flight through every verb, in flight order, each test asserting on the telemetry the verb
produced: on the embedded plane (``uav-sim --vehicle plane``, in CI) and, when ``ARDUPILOT_SITL_PLANE`` (or
``ARDUPILOT_SITL`` naming an ``arduplane`` binary) is set, on real ArduPlane SITL, with the same assertions.
How much the two differ per verb (both logged here with ``--log-cli-level=INFO``) is the table of uav-sim/README.md,
"Plane differences from ArduPlane SITL": chiefly SITL's plane cruises at 19-22 m/s, the embedded one at 15 m/s."""

from __future__ import annotations

import logging
import math
import os
from pathlib import Path

import pytest
from uast_testsupport import Flight, first_free_instance, start_flight

from uav_commands import Outcome
from uav_commands.observer import wrap_180
from uav_commands.vehicles import EmbeddedVehicle, SitlVehicle

ALT = "LocationGlobalRelative.altitude_AGL"
PLANE_INSTANCE = int(os.environ.get("UAST_SITL_PLANE_INSTANCE", "4"))
"""SITL -I instance (tcp 5760 + 10 * I) of the plane, beside the copter's."""
PLANE_SPEEDUP = float(os.environ.get("UAST_SITL_PLANE_SPEEDUP", "10"))
log = logging.getLogger("uav_commands.figures")
"""What each verb achieved, for the record (``--log-cli-level=INFO`` prints it)."""


def plane_binary() -> str | None:
    binary = os.environ.get("ARDUPILOT_SITL_PLANE")
    if binary:
        return binary
    binary = os.environ.get("ARDUPILOT_SITL")
    return binary if binary and "plane" in Path(binary).name else None


def ground_velocity(sample) -> float:
    return math.hypot(sample["Velocity.vx"], sample["Velocity.vy"])


class LoggedFlight(Flight):
    """A flight that logs what each verb achieved."""

    def execute(self, event: str, window: float = 3.0):
        result = super().execute(event, window)
        first, last = result.samples[0], result.samples[-1]
        log.info("%s: %s in %.1f s (%s, %s), altitude %.1f -> %.1f m, heading %.0f -> %.0f deg, "
                 "airspeed %.1f -> %.1f m/s, ground velocity %.1f m/s, thrust %.2f -> %.2f", event,
                 result.outcome.value, result.t_end - result.t_start, result.mode, result.message, first[ALT],
                 last[ALT], first["UAV.heading"], last["UAV.heading"], first["UAV.airspeed"], last["UAV.airspeed"],
                 ground_velocity(last), first["UAV.thrust"], last["UAV.thrust"])
        return result


def plane_simulator(kind: str):
    if kind == "embedded":
        return EmbeddedVehicle(instance=first_free_instance(range(20, 200)), speedup=0, seed=7, vehicle="plane")
    binary = plane_binary()
    if not binary:
        pytest.skip("neither ARDUPILOT_SITL_PLANE nor an ARDUPILOT_SITL arduplane binary is set")
    return SitlVehicle(binary=binary, instance=PLANE_INSTANCE, speedup=PLANE_SPEEDUP, model="plane")


@pytest.fixture(scope="module", params=[pytest.param("embedded", marks=pytest.mark.e2e),
                                        pytest.param("sitl", marks=pytest.mark.sitl)])
def plane(request):
    flight = start_flight(plane_simulator(request.param), LoggedFlight)
    yield flight
    flight.vehicle.close()
    flight.simulator.stop()


def test_the_plane_gets_the_plane_command_set(plane):
    assert plane.commands.vehicle_kind == "ArduPlane"
    assert {"StartTaxi", "EndTaxi", "Takeoff", "Land"} <= set(plane.commands.events)


def test_arm(plane):
    result = plane.execute("Arm", window=1.0)
    assert result.outcome is Outcome.DONE, result.message
    assert result.armed and result.mode == "MANUAL"


def test_start_taxi_rolls_along_the_ground(plane):
    result = plane.execute("StartTaxi", window=5.0)
    assert result.outcome is Outcome.DONE, result.message
    assert ground_velocity(result.samples[-1]) >= 1.0
    assert max(s[ALT] for s in result.samples) < 1.0, "a taxi stays on the ground"


def test_end_taxi_rolls_to_a_stop(plane):
    result = plane.execute("EndTaxi", window=2.0)
    assert result.outcome is Outcome.DONE, result.message
    assert ground_velocity(result.samples[-1]) < 0.3
    assert result.armed


def test_takeoff_climbs_to_its_altitude(plane):
    altitude = plane.vehicle.parameters["TKOFF_ALT"]
    result = plane.execute("Takeoff", window=5.0)
    assert result.outcome is Outcome.DONE, result.message
    assert result.samples[-1][ALT] >= altitude - 2.0
    assert result.samples[-1]["UAV.airspeed"] > 8.0, "flying, not hanging on the propeller"


def test_increase_altitude_climbs(plane):
    before = plane.observer.sample()[ALT]
    result = plane.execute("IncreaseAltitude", window=20.0)
    assert result.outcome is Outcome.DONE, result.message
    assert result.mode == "GUIDED"
    assert result.samples[-1][ALT] >= before + 10.0


def test_decrease_altitude_descends(plane):
    before = plane.observer.sample()[ALT]
    result = plane.execute("DecreaseAltitude", window=20.0)
    assert result.outcome is Outcome.DONE, result.message
    assert result.samples[-1][ALT] <= before - 10.0


def test_hold_altitude_cruises_level(plane):
    result = plane.execute("HoldAltitude", window=8.0)
    assert result.outcome is Outcome.DONE, result.message
    assert result.mode == "CRUISE"
    altitudes = [s[ALT] for s in result.samples[4:]]
    assert max(altitudes) - min(altitudes) < 5.0
    assert abs(result.samples[-1]["Attitude.roll"]) < 10.0


@pytest.mark.parametrize("event, sign", [("TurnRight", +1), ("TurnLeft", -1)])
def test_turns_bank_and_turn_the_right_way(plane, event, sign):
    result = plane.execute(event, window=6.0)
    assert result.outcome is Outcome.DONE, result.message
    assert result.mode == "FBWA"
    change = wrap_180(result.samples[-1]["UAV.heading"] - result.samples[0]["UAV.heading"])
    log.info("%s: heading change %+.0f deg, roll %.0f deg", event, change, result.samples[-1]["Attitude.roll"])
    assert sign * change > 20.0
    assert sign * result.samples[-1]["Attitude.roll"] > 10.0


def test_move_forward_flies_straight(plane):
    result = plane.execute("MoveForward", window=8.0)
    assert result.outcome is Outcome.DONE, result.message
    assert result.mode == "FBWB"
    assert abs(result.samples[-1]["Attitude.roll"]) < 10.0
    steady = result.samples[6:]
    assert abs(wrap_180(steady[-1]["UAV.heading"] - steady[0]["UAV.heading"])) < 15.0


def test_increase_thrust_raises_throttle(plane):
    before = plane.observer.sample()["UAV.thrust"]
    result = plane.execute("IncreaseThrust", window=3.0)
    assert result.outcome is Outcome.DONE, result.message
    assert max(s["UAV.thrust"] for s in result.samples) >= before + 0.05


def test_decrease_thrust_lowers_throttle(plane):
    before = plane.observer.sample()["UAV.thrust"]
    result = plane.execute("DecreaseThrust", window=3.0)
    assert result.outcome is Outcome.DONE, result.message
    assert min(s["UAV.thrust"] for s in result.samples) <= before - 0.05


@pytest.mark.parametrize("event, mode", [("Loiter", "LOITER"), ("HoldPosition", "LOITER"), ("FlyCircle", "CIRCLE")])
def test_circling_modes_circle(plane, event, mode):
    result = plane.execute(event, window=20.0)
    assert result.outcome is Outcome.DONE, result.message
    assert result.mode == mode
    turned = sum(abs(wrap_180(b["UAV.heading"] - a["UAV.heading"]))
                 for a, b in zip(result.samples, result.samples[1:]))
    duration = result.sample_times[-1] - result.sample_times[0]
    speed = sum(ground_velocity(s) for s in result.samples) / len(result.samples)
    log.info("%s: turned %.0f deg in %.0f s at %.1f m/s: radius %.0f m", event, turned, duration, speed,
             speed * duration / math.radians(turned) if turned else math.inf)
    assert turned > 90.0
    assert min(s[ALT] for s in result.samples) > 20.0


@pytest.mark.parametrize("event", ["IncreaseAirspeed", "DecreaseAirspeed", "IncreaseGroundspeed",
                                   "DecreaseGroundspeed"])
def test_speed_changes_are_accepted(plane, event):
    result = plane.execute(event, window=2.0)
    assert result.outcome is Outcome.DONE, result.message


def test_goto_location_arrives(plane):
    result = plane.execute("GotoLocation", window=5.0)
    assert result.outcome is Outcome.DONE, result.message
    assert result.mode == "GUIDED"


def test_return_to_launch_comes_home(plane):
    result = plane.execute("ReturnToLaunch", window=5.0)
    assert result.outcome is Outcome.DONE, result.message
    assert result.mode == "RTL"


def test_land_ends_disarmed_at_home(plane):
    result = plane.execute("Land", window=5.0)
    assert result.outcome is Outcome.DONE, result.message
    assert not result.armed
    assert result.samples[-1][ALT] < 2.0
    assert not result.crashed
