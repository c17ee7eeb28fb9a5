"""Telemetry streamed only when it is read (``UastVehicle.streams_as_read``): in lockstep the messages that only a
sample reads are streamed at the instants the window samples at, not every 0.1 s, those that only the wait
until armable reads only during that wait, and those the completion checks read at the sample instants too once
a window has nothing left to check; every sample still shows each message as of its own instant and every wait
and check sees what it saw before, so the flights and samples are those of 0.1 s streams, bit for bit."""

from __future__ import annotations

import importlib.util

import pytest
from uast_testsupport import first_free_instance, fly_then_reset

from uav_commands import StateObserver, command_set, connect
from uav_commands.link import ARMABLE_MESSAGES, CHECK_MESSAGES, SAMPLE_ONLY_MESSAGES
from uav_commands.vehicles import EmbeddedVehicle

pytestmark = [pytest.mark.e2e,
              pytest.mark.skipif(importlib.util.find_spec("uav_sim.cli") is None, reason="uav-sim not installed")]

PERIOD = 0.5
FLIGHT = ("Arm", "Takeoff", "Disarm", "TurnRight", "MoveForward", "HoldAltitude", "FlyCircle", "Flip", "Land")
"""Arm waits for the vehicle to become armable and a refused event (Disarm while flying) costs 0.1 s: they move the
next window's sample instants off the previous window's. Disarm has nothing to check, the others finish checking
within their window but Takeoff and Land; Flip's check reads every ATTITUDE from its start (the greatest roll), so
it fails if the window before it leaves a message out of its instants."""
AFTER_RESET = ("Takeoff", "Takeoff", "Arm", "Takeoff", "ChangeRoll")
"""After a reset, whose sample must see the sample-only messages of its instant too, two refused take-offs let the
vehicle become armable unwatched, and Arm, which must then see that at once, is accepted without waiting."""
STAMPED = ("LOCAL_POSITION_NED", "SCALED_IMU", "SCALED_PRESSURE", "DISTANCE_SENSOR", "GLOBAL_POSITION_INT",
           "ATTITUDE")
"""The sample-only and check messages that carry their instant (time_boot_ms)."""


class StampedObserver(StateObserver):
    """Records, with each sample, the vehicle time and the instant of each stamped sample-only message it read."""

    def __init__(self, vehicle, period: float) -> None:
        super().__init__(vehicle, period)
        self.stamps: list[tuple[int, dict[str, int]]] = []

    def sample(self) -> dict[str, float]:
        now_ms = round(self.vehicle.vehicle_time() * 1000)
        self.stamps.append((now_ms, {name: self.vehicle.latest(name).time_boot_ms for name in STAMPED}))
        return super().sample()


def fly(streams_as_read: bool) -> tuple[list[tuple], StampedObserver, int, int, list[tuple[int, int]]]:
    """Fly :data:`FLIGHT`, reset the vehicle, fly :data:`AFTER_RESET`: each event's record, the observer, how
    many sample-only and armable messages and how many check messages arrived, and, stepped 0.1 s at a time
    after the last window, (vehicle time, ATTITUDE's time) in ms."""
    with EmbeddedVehicle(instance=first_free_instance(range(20, 200)), seed=5) as simulator:
        vehicle = connect(simulator.connection_string, timeout=60)
        received = {"read": 0, "checked": 0}

        def count(_vehicle, name, _msg) -> None:
            received["checked" if name in CHECK_MESSAGES else "read"] += 1

        try:
            vehicle.streams_as_read = streams_as_read
            for name in SAMPLE_ONLY_MESSAGES + ARMABLE_MESSAGES + CHECK_MESSAGES:
                vehicle.add_message_listener(name, count)
            commands, observer = command_set(vehicle), StampedObserver(vehicle, period=PERIOD)
            records = fly_then_reset(simulator, commands, observer, FLIGHT, AFTER_RESET)
            after = []
            for _ in range(5):
                vehicle.advance_to(vehicle.vehicle_time() + 0.1)
                after.append((round(vehicle.vehicle_time() * 1000), vehicle.latest("ATTITUDE").time_boot_ms))
            return records, observer, received["read"], received["checked"], after
        finally:
            vehicle.close()


def test_streamed_when_read_flies_and_samples_as_every_step_with_a_quarter_of_those_messages():
    at_samples, observer, fewer, fewer_checked, after = fly(streams_as_read=True)
    every_step, _, all_of_them, all_checked, _ = fly(streams_as_read=False)
    windows = [r for r in at_samples if r[0] != "reset"]
    assert len({round(r[4] * 1000) % round(PERIOD * 1000) for r in windows}) >= 2  # the sample instants moved
    for a, b in zip(at_samples, every_step, strict=True):
        assert a == b, f"{a[0]}: differs"
    assert len(observer.stamps) > 60
    for now_ms, stamps in observer.stamps:
        assert all(t == now_ms for t in stamps.values()), (now_ms, stamps)
    assert fewer < 0.3 * all_of_them, (fewer, all_of_them)
    assert fewer_checked < 0.7 * all_checked, (fewer_checked, all_checked)
    assert all(now == stamp for now, stamp in after), after  # every 0.1 s again after a window
    arms = [r for r in at_samples if r[0] == "Arm"]
    assert arms[0][4] > arms[0][3] and arms[1][4] == arms[1][3]  # the first waited until armable
