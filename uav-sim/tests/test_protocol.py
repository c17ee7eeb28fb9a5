"""Protocol level: DroneKit and MAVProxy connect, ACK results and STATUSTEXT of refusals, robustness."""
from __future__ import annotations

import os
import socket

from pymavlink import mavutil
from uav_sim_testkit import Gcs, mavlink


def test_DronekitConnectWaitReadyAndReadsHome(sim):
    from dronekit import connect

    p = sim(lockstep=False, speedup=10)
    assert p.ready_line == f"UAV-SIM READY tcp:127.0.0.1:{p.port}"
    v = connect(f"tcp:127.0.0.1:{p.port}", wait_ready=True, timeout=30)
    try:
        assert v.mode.name == "STABILIZE"
        assert v.parameters["WPNAV_SPEED"] == 1000
        cmds = v.commands
        cmds.download()
        cmds.wait_ready(timeout=10)
        assert abs(v.home_location.lat - (-35.363261)) < 1e-5  # DroneKit downloads float32 MISSION_ITEM
    finally:
        v.close()


def test_RefusedCommandsAreReported(gcs):
    g = gcs()
    g.advance(5.0)
    assert g.set_mode("CIRCLE") == mavlink.MAV_RESULT_ACCEPTED  # disarmed: any mode may be selected
    assert g.arm() == mavlink.MAV_RESULT_FAILED
    g.advance(0.1)
    assert "Arm: CIRCLE mode not armable" in g.texts
    assert g.set_mode("GUIDED") == mavlink.MAV_RESULT_ACCEPTED
    assert g.command(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10) == mavlink.MAV_RESULT_FAILED  # disarmed
    assert g.set_mode("FLIP") == mavlink.MAV_RESULT_FAILED
    g.advance(0.1)
    assert "Mode change to FLIP failed: init failed" in g.texts
    assert g.command(42999) == mavlink.MAV_RESULT_UNSUPPORTED


def test_ArmingWaitsForPositionEstimate(gcs):
    g = gcs()
    g.advance(2.0)
    assert g.set_mode("GUIDED") == mavlink.MAV_RESULT_ACCEPTED
    assert g.arm() == mavlink.MAV_RESULT_FAILED
    g.advance(0.1)
    assert "Arm: Need Position Estimate" in g.texts
    g.advance(3.0)
    assert g.arm() == mavlink.MAV_RESULT_ACCEPTED


def test_LockstepGrantDeniedWhenRunningFree(gcs):
    g = gcs(lockstep=False, speedup=1)
    from uav_sim.server import MAV_CMD_USER_1
    assert g.command(MAV_CMD_USER_1, 1.0) == mavlink.MAV_RESULT_DENIED


def test_GrantsSentTogetherRunBackToBackTakingWhatCameBetweenAtEachGrantsEnd(gcs):
    """A client may send several lockstep grants at once (uav_commands pipelines them): the simulator runs them
    one after the other, each closed by its SYSTEM_TIME, and takes a command sent between two grants at the end
    of the first, the instant it would have been paused at had the client waited for that end."""
    from uav_sim.server import MAV_CMD_USER_1
    g = gcs()
    # only the grants' own SYSTEM_TIMEs, as uav_commands has it in lockstep
    assert g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_SYSTEM_TIME, -1) == 0
    g.advance(1.0)
    t0 = g.boot_ms()
    start = len(g.log)
    for seconds, then_mode in ((0.1, "LOITER"), (0.2, None), (0.1, None)):
        g.m.mav.command_long_send(1, 1, MAV_CMD_USER_1, 0, seconds, 0, 0, 0, 0, 0, 0)
        if then_mode:
            g.m.mav.command_long_send(1, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                      g.modes[then_mode], 0, 0, 0, 0, 0)
    g.wait(lambda m: m.get_type() == "SYSTEM_TIME" and m.time_boot_ms >= t0 + 400, "the third grant's end")
    received = g.log[start:]
    ends = [i for i, m in enumerate(received) if m.get_type() == "SYSTEM_TIME"]
    assert [received[i].time_boot_ms for i in ends] == [t0 + 100, t0 + 300, t0 + 400]
    acks = [(i, m.command, m.result) for i, m in enumerate(received) if m.get_type() == "COMMAND_ACK"]
    assert [a[1:] for a in acks] == [(MAV_CMD_USER_1, mavlink.MAV_RESULT_ACCEPTED),
                                     (mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_RESULT_ACCEPTED),
                                     (MAV_CMD_USER_1, mavlink.MAV_RESULT_ACCEPTED),
                                     (MAV_CMD_USER_1, mavlink.MAV_RESULT_ACCEPTED)]
    mode_ack = acks[1][0]
    assert ends[0] < mode_ack < ends[1], "the mode change was not taken at the first grant's end"


def test_GrantAskingForRefusalAcksOnlyIsClosedBySystemTimeAloneAndARefusalIsStillAcked(gcs):
    """param2 = GRANT_ACKS_REFUSALS_ONLY: an accepted grant sends no COMMAND_ACK (its SYSTEM_TIME says it ran), a
    refused one its ACK as before."""
    from uav_sim.server import GRANT_ACKS_REFUSALS_ONLY, MAV_CMD_USER_1
    g = gcs()
    assert g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_SYSTEM_TIME, -1) == 0
    g.advance(1.0)
    t0 = g.boot_ms()
    start = len(g.log)
    g.m.mav.command_long_send(1, 1, MAV_CMD_USER_1, 0, 0.2, GRANT_ACKS_REFUSALS_ONLY, 0, 0, 0, 0, 0)
    g.wait(lambda m: m.get_type() == "SYSTEM_TIME" and m.time_boot_ms == t0 + 200, "the grant's end")
    assert not [m for m in g.log[start:] if m.get_type() == "COMMAND_ACK"]
    assert g.command(MAV_CMD_USER_1, 0.0, GRANT_ACKS_REFUSALS_ONLY) == mavlink.MAV_RESULT_DENIED


def test_GrantWithMarksEndsEachOfThemWithASystemTimeAfterThatInstantsTelemetry(gcs):
    """param3 (GRANT_MARKS_PARAM) = 0.1: a 0.3 s grant sends a SYSTEM_TIME at 0.1 and 0.2 s as well as at its end,
    each after the messages of its instant, as three 0.1 s grants sent together would."""
    from uav_sim.server import GRANT_ACKS_REFUSALS_ONLY, MAV_CMD_USER_1
    g = gcs()
    assert g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_SYSTEM_TIME, -1) == 0
    assert g.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ATTITUDE, 100_000) == 0
    g.advance(1.0)
    t0 = g.boot_ms()
    start = len(g.log)
    g.m.mav.command_long_send(1, 1, MAV_CMD_USER_1, 0, 0.3, GRANT_ACKS_REFUSALS_ONLY, 0.1, 0, 0, 0, 0)
    g.wait(lambda m: m.get_type() == "SYSTEM_TIME" and m.time_boot_ms == t0 + 300, "the grant's end")
    received = [m for m in g.log[start:] if m.get_type() in ("SYSTEM_TIME", "ATTITUDE")]
    assert [(m.get_type(), m.time_boot_ms - t0) for m in received] == [
        ("ATTITUDE", 100), ("SYSTEM_TIME", 100), ("ATTITUDE", 200), ("SYSTEM_TIME", 200),
        ("ATTITUDE", 300), ("SYSTEM_TIME", 300)]


def test_RebootReturnsHomeDisarmedAtTimeZero(gcs):
    g = gcs()
    g.takeoff(10.0, settle=5.0)
    assert g.command(mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1) == mavlink.MAV_RESULT_ACCEPTED
    del g.last["SYSTEM_TIME"]  # the clock restarted at zero
    g.advance(1.0)
    assert g.last["SYSTEM_TIME"].time_boot_ms == 1000
    assert g.last["GLOBAL_POSITION_INT"].relative_alt == 0
    assert not g.last["HEARTBEAT"].base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED


def test_ParameterListAndUnknownParameter(gcs):
    g = gcs()
    g.m.mav.param_request_list_send(1, 1)
    first = g.wait(lambda m: m.get_type() == "PARAM_VALUE", "PARAM_VALUE")
    names = {first.param_id}
    while len(names) < first.param_count:
        names.add(g.wait(lambda m: m.get_type() == "PARAM_VALUE", "PARAM_VALUE").param_id)
    assert {"RTL_ALT", "CIRCLE_RADIUS", "BATT_CAPACITY", "SIM_SEED", "SIM_FLT_GUST"} <= names
    g.m.mav.param_set_send(1, 1, b"NO_SUCH_PARAM", 1, mavlink.MAV_PARAM_TYPE_REAL32)
    g.advance(0.1)
    assert "Param write denied (NO_SUCH_PARAM)" in g.texts


def test_BadFramesAndVanishedClientsLeaveItServing(sim):
    p = sim()
    for junk in (os.urandom(4096), b"\xfd\xff" + os.urandom(300), b"\xfe\x05" + b"\x00" * 20):
        with socket.create_connection(("127.0.0.1", p.port)) as s:
            s.sendall(junk)
    s = socket.create_connection(("127.0.0.1", p.port))
    s.close()  # vanished without a word
    g = Gcs(p.port)
    g.advance(1.0)
    assert g.last["SYSTEM_TIME"].time_boot_ms == 1000
    g.close()
    assert p.proc.poll() is None


def test_MavlinkOneClientIsAnsweredInMavlinkOne(sim):
    p = sim()
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{p.port}", source_system=255, dialect="ardupilotmega")
    m.write(m.mav.heartbeat_encode(6, 8, 0, 0, 0).pack(m.mav, force_mavlink1=True))
    m.write(m.mav.param_request_read_encode(1, 1, b"RTL_ALT", -1).pack(m.mav, force_mavlink1=True))
    pv = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=10)
    assert pv is not None and pv.param_id == "RTL_ALT"
    assert pv.get_msgbuf()[0] == 0xFE  # answered in MAVLink 1
    m.close()


def test_ArdupilotProtocolChecksHoldRunningFree(sim):
    """The checks test_sitl.py runs against ArduPilot SITL, here against the embedded simulator."""
    from ardupilot_checks import CHECKS, Client

    p = sim(lockstep=False, speedup=10)
    c = Client(f"tcp:127.0.0.1:{p.port}")
    try:
        for check in CHECKS:
            check(c)
    finally:
        c.close()


def test_SimulatorStopsWhenItsOwnerIsKilled():
    """--exit-with-parent: an owner killed by SIGKILL (no clean-up runs) leaves no vehicle serving."""
    import signal
    import subprocess
    import sys
    import time

    from uast_testsupport import first_free_instance
    from uav_sim.server import PORTS_PER_INSTANCE, TCP_BASE_PORT

    instance = first_free_instance(range(60, 80))
    owner = subprocess.Popen(
        [sys.executable, "-c",
         "import subprocess, sys, time\n"
         f"sim = subprocess.Popen([sys.executable, '-m', 'uav_sim.cli', '--instance', '{instance}', '--lockstep',"
         " '--exit-with-parent'], stdout=subprocess.PIPE, text=True)\n"
         "print(sim.pid, sim.stdout.readline().strip(), flush=True)\n"
         "time.sleep(600)\n"],
        stdout=subprocess.PIPE, text=True)
    try:
        sim_pid, ready = owner.stdout.readline().split(" ", 1)
        assert ready.strip() == f"UAV-SIM READY tcp:127.0.0.1:{TCP_BASE_PORT + PORTS_PER_INSTANCE * instance}"
        owner.send_signal(signal.SIGKILL)
        owner.wait(10)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and os.path.exists(f"/proc/{sim_pid}") \
                and "zombie" not in open(f"/proc/{sim_pid}/status").read():
            time.sleep(0.1)
        assert not os.path.exists(f"/proc/{sim_pid}") or "zombie" in open(f"/proc/{sim_pid}/status").read(), \
            f"uav-sim {sim_pid} still serving 10 s after its owner was killed"
    finally:
        owner.kill()
