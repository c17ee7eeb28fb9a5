"""End to end: uav_commands flying the embedded simulator through its lifecycle (start, DroneKit connect,
fly, reset to a new episode, same seed -> same flight)."""

from __future__ import annotations

import importlib.util

import dronekit
from pymavlink import mavutil
import pytest
from uast_testsupport import first_free_instance

from uav_commands import Outcome, StateObserver, command_set, connect
from uav_commands.vehicles import EmbeddedVehicle

pytestmark = [pytest.mark.e2e,
              pytest.mark.skipif(importlib.util.find_spec("uav_sim.cli") is None, reason="uav-sim not installed")]
ALT = "LocationGlobalRelative.altitude_AGL"
mavlink = mavutil.mavlink


EPISODE = (("Arm", 1.0), ("Takeoff", 3.0), ("IncreaseAltitude", 3.0), ("TurnRight", 3.0), ("FlyCircle", 3.0),
           ("Land", 3.0))


def fly_episode(commands, observer):
    """Fly :data:`EPISODE`: every event's outcome, sample times and samples (every key, unrounded)."""
    record = []
    for event, window in EPISODE:
        result = commands.execute(event, observer=observer, window=window)
        assert result.outcome is Outcome.DONE, f"{event}: {result.message}"
        record.append((event, result.outcome, result.t_start, result.t_end, result.sample_times, result.samples))
    return record


def first_difference(a, b) -> str:
    """Where two episode records first differ, for the assertion message."""
    for (event, *rest_a), (_, *rest_b) in zip(a, b):
        if rest_a[:3] != rest_b[:3]:
            return f"{event}: outcome/times {rest_a[:3]} != {rest_b[:3]}"
        if rest_a[3] != rest_b[3]:
            return f"{event}: sample times {rest_a[3]} != {rest_b[3]}"
        for i, (sa, sb) in enumerate(zip(rest_a[4], rest_b[4])):
            keys = sorted(k for k in sa.keys() | sb.keys() if sa.get(k) != sb.get(k))
            if keys:
                return f"{event} sample {i}: " + ", ".join(f"{k} {sa.get(k)} != {sb.get(k)}" for k in keys[:5])
    return "no difference"


def fly_seeded_episodes(seeds, instance=None):
    """One simulator process: for each seed, reset to it and fly :data:`EPISODE`."""
    with EmbeddedVehicle(instance=instance or first_free_instance(range(40, 200)), seed=1) as sim:
        vehicle = connect(sim.connection_string, timeout=30)
        try:
            commands, observer = command_set(vehicle), StateObserver(vehicle, period=0.5)
            records = []
            for seed in seeds:
                sim.reset(seed=seed)  # every episode starts from a reboot, not from our connect
                records.append(fly_episode(commands, observer))
            return records
        finally:
            vehicle.close()


def test_dronekit_connects_with_wait_ready_to_a_free_running_simulator():
    with EmbeddedVehicle(instance=first_free_instance(range(40, 200)), speedup=1, seed=3, lockstep=False) as sim:
        vehicle = dronekit.connect(sim.connection_string, wait_ready=True, timeout=30)
        try:
            assert vehicle.mode.name in ("STABILIZE", "GUIDED")
            assert vehicle.parameters["SIM_SEED"] == 3
            assert vehicle.gps_0.fix_type is not None
            assert not vehicle.armed
        finally:
            vehicle.close()


def test_reset_returns_home_disarmed_with_time_from_boot():
    with EmbeddedVehicle(instance=first_free_instance(range(40, 200)), seed=11) as sim:
        vehicle = connect(sim.connection_string, timeout=30)
        try:
            commands, observer = command_set(vehicle), StateObserver(vehicle, period=0.5)
            fly_episode(commands, observer)
            sim.reset(seed=12)
            assert not vehicle.armed
            assert observer.vehicle_time() < 2.0, "vehicle time starts again from boot"
            s = observer.sample()
            assert abs(s[ALT]) < 0.2 and abs(s["Location.latitude"] + 35.363261) < 1e-4
            assert vehicle.parameters["SIM_SEED"] == 12
        finally:
            vehicle.close()


def test_same_seed_repeats_every_sample_exactly_across_resets_and_processes():
    """Lockstep: the same seed and events give identical episodes (every key of every sample, every sample
    time) after two resets of one simulator and in a second simulator process; another seed does not."""
    first, again, other_seed = fly_seeded_episodes([11, 11, 12])
    assert sum(len(r[5]) for r in first) > 20
    assert again == first, "same seed, second reset: " + first_difference(first, again)
    (other_process,) = fly_seeded_episodes([11])
    assert other_process == first, "same seed, another process: " + first_difference(first, other_process)
    assert other_seed != first, "seed 12 flew exactly like seed 11"
    # the seed drives the sensor noise, not the flight plan: both seeds flew the same events to completion
    assert [r[:2] for r in other_seed] == [r[:2] for r in first]


def test_lockstep_step_ends_with_every_stream_stamped_at_the_paused_time():
    """After each grant, the newest message of every 0.1 s stream is the one of the paused time, and that of every
    sample-only message the one of its latest instant (every 0.5 s from the last window's start): the observer
    samples the state as of the sample time, not a step-old value nor a message still on its way."""
    with EmbeddedVehicle(instance=first_free_instance(range(40, 200)), seed=4) as sim:
        vehicle = connect(sim.connection_string, timeout=30)
        try:
            commands, observer = command_set(vehicle), StateObserver(vehicle, period=0.5)
            commands.execute("Arm", observer=observer, window=1.0)
            start_ms = round(commands.execute("Takeoff", observer=observer, window=1.0).t_accepted * 1000)
            every_step = ("GLOBAL_POSITION_INT", "ATTITUDE")
            at_samples = ("LOCAL_POSITION_NED", "SCALED_IMU", "SCALED_PRESSURE", "DISTANCE_SENSOR")
            stale = []
            for _ in range(100):
                vehicle.advance_to(vehicle.vehicle_time() + 0.1)
                now_ms = round(vehicle.vehicle_time() * 1000)
                sample_ms = now_ms - (now_ms - start_ms) % 500
                stale += [(now_ms, name, vehicle.latest(name).time_boot_ms) for names, want in
                          ((every_step, now_ms), (at_samples, sample_ms)) for name in names
                          if vehicle.latest(name).time_boot_ms != want]
            assert stale == [], f"{len(stale)} stale messages, first {stale[:3]}"
        finally:
            vehicle.close()


def test_a_command_at_the_paused_time_shows_only_in_the_next_step():
    """A disarm acted on while paused is not revealed by the wall-time keepalive HEARTBEAT (whose arrival
    depends on wall time) but by the telemetry of the next step."""
    with EmbeddedVehicle(instance=first_free_instance(range(40, 200)), seed=4) as sim:
        vehicle = connect(sim.connection_string, timeout=30)
        try:
            commands, observer = command_set(vehicle), StateObserver(vehicle, period=0.5)
            assert commands.execute("Arm", observer=observer, window=1.0).outcome is Outcome.DONE
            heartbeats = []
            vehicle.add_message_listener("HEARTBEAT", lambda _v, _n, msg: heartbeats.append(msg))
            assert vehicle.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0) == mavlink.MAV_RESULT_ACCEPTED
            seen = len(heartbeats)
            vehicle.wait_wall(lambda: len(heartbeats) > seen, 3.0, "keepalive HEARTBEAT while paused")
            assert heartbeats[-1].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, "keepalive showed the disarm"
            assert vehicle.armed
            vehicle.advance_to(vehicle.vehicle_time() + 0.1)
            assert not vehicle.armed
        finally:
            vehicle.close()
