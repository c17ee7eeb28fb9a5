"""Each verb's completion names the check messages it reads (``Completion.reads``): in lockstep, while it is
checked, the other check messages are streamed at the sample instants only. Every copter verb is flown with the
check messages every 0.1 s (``UastVehicle.checks_at_samples`` off) and streamed so; every completion check, at
every 0.1 s instant, returns what it returned before, and the outcomes, times and samples are the same, bit for
bit, with fewer check messages. A check that read a message it does not name would see it up to a sample
period old: it returns otherwise at some instant, or (where the flight hides that) is caught reading it."""

from __future__ import annotations

import importlib.util

import pytest
from uast_testsupport import first_free_instance, fly_then_reset

from uav_commands import StateObserver, command_set, connect
from uav_commands.link import CHECK_MESSAGES
from uav_commands.vehicles import EmbeddedVehicle

pytestmark = [pytest.mark.e2e,
              pytest.mark.skipif(importlib.util.find_spec("uav_sim.cli") is None, reason="uav-sim not installed")]

PERIOD = 0.5
FLIGHT = ("Arm", "Takeoff", "IncreaseAltitude", "HoldAltitude", "DecreaseAltitude", "IncreaseThrust",
          "HoldAltitude", "DecreaseThrust", "HoldPosition", "MoveForward", "TurnLeft", "Loiter", "MoveBackward",
          "TurnRight", "IncreaseGroundspeed", "GotoLocation", "DecreaseGroundspeed", "ChangeRoll", "ChangePitch",
          "ChangeYaw", "ChangeVelocity", "IncreaseAirspeed", "FlyCircle", "DecreaseAirspeed", "Flip", "Loiter",
          "ReturnToLaunch", "Disarm")
"""Every copter verb, the thrust and the holds in the modes that make their checks wait, RTL until disarmed."""
AFTER_RESET = ("Arm", "Disarm", "Arm", "Takeoff", "Land")
"""Disarm's check on the ground, and Land's."""


def fly(**settings: bool) -> tuple[list[tuple], dict[str, list[tuple]], int, set[tuple[str, str]]]:
    """Fly :data:`FLIGHT`, reset, :data:`AFTER_RESET` with the vehicle's ``settings`` (``checks_at_samples``,
    ``marked_grants``): each event's record, each event's (vehicle ms, result)
    of every completion check (and Flip's greatest roll, which every ATTITUDE moves), how many check messages
    arrived, and the (event, message) of each message a check read through ``latest`` but does not name."""
    with EmbeddedVehicle(instance=first_free_instance(range(20, 200)), seed=5) as simulator:
        vehicle = connect(simulator.connection_string, timeout=60)
        received = [0]

        def count(_vehicle, _name, _msg) -> None:
            received[0] += 1

        try:
            for name, value in settings.items():
                setattr(vehicle, name, value)
            for name in CHECK_MESSAGES:
                vehicle.add_message_listener(name, count)
            commands, observer = command_set(vehicle), StateObserver(vehicle, period=PERIOD)
            checks: dict[str, list[tuple]] = {}
            unnamed: set[tuple[str, str]] = set()
            checking: list[tuple[str, tuple[str, ...]]] = []  # (event, its reads) while a check runs
            latest = vehicle.latest

            def spied(name: str):
                if checking and name in CHECK_MESSAGES and name not in checking[0][1]:
                    unnamed.add((checking[0][0], name))
                return latest(name)
            vehicle.latest = spied
            for event, verb in list(commands._verbs.items()):  # record every check the window makes
                def recording(event=event, verb=verb):
                    completion = verb()
                    done = completion.done

                    def checked() -> bool:
                        checking.append((event, completion.reads))
                        try:
                            result = done()
                        finally:
                            checking.clear()
                        roll = (vehicle.max_abs_roll,) if event == "Flip" else ()
                        checks.setdefault(event, []).append((round(vehicle.time_or_zero() * 1000), result, *roll))
                        return result
                    completion.done = checked
                    return completion
                commands._verbs[event] = recording
            records = fly_then_reset(simulator, commands, observer, FLIGHT, AFTER_RESET)
            return records, checks, received[0], unnamed, vehicle.grants
        finally:
            vehicle.close()


def test_every_verbs_checks_see_what_they_saw_with_the_check_messages_every_step():
    declared, declared_checks, fewer, unnamed, _ = fly(checks_at_samples=True)
    every_step, every_step_checks, all_of_them, _, _ = fly(checks_at_samples=False)
    assert not unnamed
    for a, b in zip(declared, every_step, strict=True):
        assert a == b, f"{a[0]}: differs"
    assert declared_checks == every_step_checks
    waited = [event for event, results in declared_checks.items() if len(results) > 2]
    assert len(waited) >= 12, waited  # checks that ran through several instants, where stale reads would show
    assert fewer < 0.6 * all_of_them, (fewer, all_of_them)
    outcomes = [r[1].name for r in declared if r[0] != "reset"]
    assert outcomes.count("DONE") >= 25, list(zip(FLIGHT + AFTER_RESET, outcomes))


def test_one_grant_per_sample_where_nothing_is_re_sent_checks_and_flies_as_one_grant_per_check():
    """``UastVehicle.marked_grants``: a window that re-sends nothing grants up to its next sample in one grant,
    which the simulator ends each 0.1 s within with a SYSTEM_TIME, at which the check runs as before."""
    marked, marked_checks, _, _, grants = fly(marked_grants=True)
    one_each, one_each_checks, _, _, old_grants = fly(marked_grants=False)
    for a, b in zip(marked, one_each, strict=True):
        assert a == b, f"{a[0]}: differs"
    assert marked_checks == one_each_checks
    assert grants < 0.6 * old_grants, (grants, old_grants)  # Takeoff, Land, RTL, Goto, Arm re-send nothing
