"""Running as fast as it can, the simulator does not run ahead of a TCP client that has not read what it was sent:
it waits for it, as ArduPilot SITL does, and runs on once the client has read. Before, it ran on and queued, so a
client that decodes more slowly than the vehicle flies ended up hundreds of vehicle seconds behind, acting on a
past the vehicle had long left (bench/sim_speed.py: "did not arm within 600 vehicle s", "CIRCLE refused").

The simulator runs in this process, one ``run_once`` at a time, and the client is a real socket that reads only
when the test says so: which of the two goes first is forced, not left to the scheduler."""
from __future__ import annotations

import socket

from pymavlink import mavutil
from uast_testsupport import first_free_instance

from uav_sim.server import CLIENT_BEHIND, PORTS_PER_INSTANCE, TCP_BASE_PORT, Simulator
from uav_sim.world import Home

mavlink = mavutil.mavlink
HOME = Home(-35.363261, 149.165230, 584.0, 353.0)
STREAM_HZ = 50  # every stream, so that the socket's buffers fill within a few hundred vehicle seconds
RUNS = 40_000
"""run_once calls the simulator gets at most while the client does not read: 2,000 vehicle s if it never waits,
enough to fill the socket's buffers many times over at these rates (and to pass the 4 MB after which it dropped a
client that did not read)."""

HELD = 1000
"""run_once calls without a step (0.5 s of CLIENT_WAIT) after which the vehicle counts as waiting for its client: a
burst of messages may hold it until the client's side acknowledges them, as it does without reading, which TCP may
delay by up to 200 ms (TCP_DELACK_MAX)."""


def _free_running_simulator() -> Simulator:
    instance = first_free_instance(range(300, 400), TCP_BASE_PORT, PORTS_PER_INSTANCE)
    sim = Simulator(HOME, instance=instance, speedup=0.0, seed=1, lockstep=False)
    sim.open()
    return sim


def _connect(sim: Simulator) -> tuple[socket.socket, mavlink.MAVLink]:
    """A TCP client whose connection the simulator has accepted, streaming everything at :data:`STREAM_HZ`."""
    client = socket.create_connection(("127.0.0.1", sim.port))
    sim.poll(1.0)  # accept: the ordering is forced, nothing runs in between
    assert len(sim.links) == 1
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=0)
    client.sendall(mav.request_data_stream_encode(1, 1, mavlink.MAV_DATA_STREAM_ALL, STREAM_HZ, 1).pack(mav))
    sim.poll(1.0)
    assert sim.links[0].intervals, "the stream request was taken"
    return client, mav


def _read_all(client: socket.socket) -> bytes:
    """Whatever the socket holds now."""
    client.setblocking(False)
    received = bytearray()
    try:
        while data := client.recv(1 << 20):
            received += data
    except BlockingIOError:
        pass
    return bytes(received)


def test_AsFastAsItCanTheVehicleWaitsForAClientThatHasNotReadAndRunsOnOnceItHas():
    sim = _free_running_simulator()
    client, mav = _connect(sim)
    try:
        held = 0  # run_once calls since the vehicle last moved on
        for _ in range(RUNS):
            t = sim.vehicle.t
            sim.run_once()
            held = held + 1 if sim.vehicle.t == t else 0
            if held == HELD:
                break
        held_at = sim.vehicle.t
        assert held == HELD, f"the vehicle ran on to {held_at:.1f} s ahead of a client that read nothing"
        assert sim.links, "the client is waited for, not dropped"
        link = sim.links[0]
        assert link.unread() >= CLIENT_BEHIND and not link.closed

        # the client reads: the vehicle runs on (the simulator may need a look or two to see the acknowledgement)
        received = _read_all(client)
        for _ in range(1000):
            sim.run_once()
            if sim.vehicle.t > held_at:
                break
        assert sim.vehicle.t > held_at, "the vehicle runs on once its client has read"
        msgs = mav.parse_buffer(received) or []
        times = [m.time_boot_ms for m in msgs if m.get_type() == "ATTITUDE"]
        assert not [m for m in msgs if m.get_type() == "BAD_DATA"], "what was queued arrives whole"
        assert times == sorted(times) and times[-1] / 1000 <= held_at
    finally:
        client.close()
        sim.close()
