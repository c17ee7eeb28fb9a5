"""The model gateway as a served process: it listens on loopback only, refuses a wrong or missing token,
serves the project's own ArduCopter model, and dies with its parent."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from py4j.java_gateway import GatewayParameters, JavaGateway
from py4j.protocol import Py4JError

from aitester.gateway import DEFAULT_JAR, QUICK_START_JVM_ARGS, READY_PREFIX, REPO_ROOT, TOKEN_ENV, GatewayError, ModelGateway

pytestmark = pytest.mark.e2e

MODEL = REPO_ROOT / "shared-models" / "ArduCopter" / "ArduCopter.uml"
CONSTRAINTS = REPO_ROOT / "shared-models" / "ArduCopter" / "ArduCopter.ocl"
FAULTS = REPO_ROOT / "shared-models" / "ArduCopter" / "ArduCopter-faults.ocl"

if not DEFAULT_JAR.exists() or not MODEL.exists():
    pytest.skip(f"{DEFAULT_JAR} or {MODEL} does not exist yet (./build.sh build)", allow_module_level=True)


@pytest.fixture(scope="module")
def gateway():
    with ModelGateway(MODEL, [CONSTRAINTS, FAULTS], jvm_args=QUICK_START_JVM_ARGS) as gw:
        yield gw


def _listening_addresses(port: int) -> set[str]:
    """Local addresses of the sockets listening on ``port`` (from /proc/net/tcp and tcp6, state 0A)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = open(table).read().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.rsplit(":", 1)
            if int(hex_port, 16) == port and state == "0A":
                found.add(address)
    return found


def test_listens_on_loopback_only(gateway):
    addresses = _listening_addresses(gateway.port)
    # 0100007F is 127.0.0.1 (little-endian); an IPv4-mapped ::ffff:127.0.0.1 is 0000000000000000FFFF00000100007F.
    assert addresses and addresses <= {"0100007F", "0000000000000000FFFF00000100007F"}, addresses
    others = {info[4][0] for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET)} - {"127.0.0.1"}
    for address in others:
        if address.startswith("127."):
            continue
        with pytest.raises(OSError):
            socket.create_connection((address, gateway.port), timeout=2).close()


@pytest.mark.parametrize("token", ["0" * 64, None], ids=["wrong-token", "no-token"])
def test_refuses_a_wrong_or_missing_token(gateway, token):
    intruder = JavaGateway(gateway_parameters=GatewayParameters(address="127.0.0.1", port=gateway.port,
                                                                 auth_token=token, auto_convert=False))
    try:
        with pytest.raises(Py4JError):
            intruder.entry_point.describe()
    finally:
        intruder.close()
    assert gateway.describe()["model"]  # the rightful client is unaffected


def test_serves_the_project_model(gateway):
    d = gateway.describe()
    assert [s["name"] for s in d["states"] if s["initial"]] == ["Disarmed"]
    assert any(s["final"] for s in d["states"])
    assert len(d["events"]) == 23
    assert gateway.check()["errors"] == 0
    # every key 0: no position fix (latitude = longitude = 0) and an empty battery; nothing is left undefined
    rest = {o["key"]: 0.0 for o in d["observations"]}
    result = gateway.evaluate("Disarmed", rest)
    assert (result.failed, result.undefined) == (("C05_position_valid", "C07_battery_level_min"), ())
    fixed = dict(rest, **{"Location.latitude": 45.0, "Location.longitude": 7.6, "Battery.level": 80.0,
                          "Battery.voltage": 12.0})
    assert gateway.evaluate("Disarmed", fixed).failed == ()
    assert gateway.evaluate("TakeOff", dict(fixed, **{"UAV.groundspeed": 3.5})).failed == ("C17_takeoff_groundspeed",)


def test_serves_the_constraints_of_several_files_in_order(gateway):
    d = gateway.describe()
    assert [Path(f) for f in d["constraints_files"]] == [CONSTRAINTS.resolve(), FAULTS.resolve()]
    ids = [c["id"] for c in d["constraints"]]
    assert len(ids) == 51 and ids[47] == "C48_left_yaw"
    assert ids[48:] == ["F01_loiter_yaw_rate", "F02_rangefinder_altitude", "F03_battery_voltage"]
    assert {Path(c["file"]) for c in d["constraints"][48:]} == {FAULTS.resolve()}
    report = gateway.check()
    assert report["counts"]["constraints"] == 51
    assert {Path(f): n for f, n in report["constraints_per_file"].items()} == {CONSTRAINTS.resolve(): 48,
                                                                              FAULTS.resolve(): 3}
    # F03: a pack with 80 % left must hold 10.5 V; the evaluation reaches the second file's constraints.
    rest = {o["key"]: 0.0 for o in d["observations"]}
    low = dict(rest, **{"Battery.level": 80.0, "Battery.voltage": 9.0})
    assert "F03_battery_voltage" in gateway.evaluate("Disarmed", low).failed
    assert "F03_battery_voltage" not in gateway.evaluate("Disarmed", dict(low, **{"Battery.voltage": 12.0})).failed


def test_one_file_alone_holds_the_48_published_checks():
    with ModelGateway(MODEL, CONSTRAINTS, jvm_args=QUICK_START_JVM_ARGS) as gw:
        report = gw.check()
    assert gw.constraints == (str(CONSTRAINTS.resolve()),)
    assert report["counts"]["constraints"] == 48 and report["errors"] == 0


def test_an_id_in_two_files_is_refused_naming_both(tmp_path):
    again = tmp_path / "again.ocl"
    again.write_text("package ArduCopter context ArduCopter\ninv F01_loiter_yaw_rate: self.airspeed >= 0\nendpackage\n")
    with pytest.raises(GatewayError) as e:
        ModelGateway(MODEL, (CONSTRAINTS, FAULTS, again), jvm_args=QUICK_START_JVM_ARGS)
    first = next(n for n, line in enumerate(FAULTS.read_text().splitlines(), 1) if line.startswith("inv F01_"))
    assert (f"<{again}:2:26>: duplicate constraint id F01_loiter_yaw_rate, first at <{FAULTS}:{first}:26> "
            "[F01_loiter_yaw_rate]") in str(e.value)


def test_no_constraint_file_is_refused_before_starting_a_jvm():
    with pytest.raises(GatewayError, match="no constraint file given"):
        ModelGateway(MODEL, [])


def test_serve_refuses_to_start_without_a_token():
    env = {k: v for k, v in os.environ.items() if k != TOKEN_ENV}
    proc = subprocess.run(["java", *QUICK_START_JVM_ARGS, "-jar", str(DEFAULT_JAR), "serve", "--model", str(MODEL),
                           "--constraints", str(CONSTRAINTS)], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    assert f"serve: set {TOKEN_ENV} to the auth token clients must present" in proc.stderr
    assert READY_PREFIX not in proc.stdout


def test_the_gateway_dies_with_its_parent(tmp_path):
    """A Python parent starts the gateway and is killed; the JVM notices stdin EOF / the parent's exit and ends."""
    script = tmp_path / "parent.py"
    script.write_text(textwrap.dedent(f"""
        import sys
        from aitester.gateway import ModelGateway
        gw = ModelGateway({str(MODEL)!r}, {str(CONSTRAINTS)!r}, jvm_args={QUICK_START_JVM_ARGS!r})
        print(gw.pid, flush=True)
        sys.stdin.read()
    """))
    parent = subprocess.Popen([sys.executable, str(script)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    jvm = int(parent.stdout.readline())
    parent.kill()
    parent.wait()
    # The JVM is the parent's child, not ours: watch /proc until it is gone (or a zombie awaiting init).
    for _ in range(300):
        if not os.path.exists(f"/proc/{jvm}") or open(f"/proc/{jvm}/stat").read().split()[2] == "Z":
            break
        time.sleep(0.1)
    else:
        os.kill(jvm, 9)
        pytest.fail(f"the gateway (pid {jvm}) outlived its parent")
    parent.stdout.close()
    parent.stdin.close()


def test_a_closed_gateway_refuses_calls():
    gw = ModelGateway(MODEL, CONSTRAINTS, jvm_args=QUICK_START_JVM_ARGS)
    gw.close()
    with pytest.raises(GatewayError, match="the gateway is closed"):
        gw.describe()


def test_a_gateway_killed_during_a_call_repeats_that_call_on_a_new_one(caplog):
    """The JVM dies while a batch is being evaluated: the client restarts it and repeats the call, which gives
    what the call gives on a live gateway. The warning names the call, so a kill that came too late (the call
    already answered) fails the test rather than passing it."""
    import signal
    import threading

    with ModelGateway(MODEL, CONSTRAINTS, jvm_args=QUICK_START_JVM_ARGS) as gw:
        keys = [o["key"] for o in gw.describe()["observations"]]
        # one request (under the request limit) that keeps the JVM busy for seconds; JSON encoding is a small
        # part of it, so half-way through the call the JVM is evaluating
        samples = [{k: float((i * 7 + j) % 40) for j, k in enumerate(keys)} for i in range(8000)]
        started = time.monotonic()
        expected = gw.evaluate_batch("Climb_TurningLeft", samples)
        duration = time.monotonic() - started
        assert any(r.failed for r in expected) and any(not r.failed for r in expected)
        first = gw.pid
        killer = threading.Timer(duration / 2, os.kill, (first, signal.SIGKILL))
        with caplog.at_level("WARNING", logger="aitester.gateway"):
            killer.start()
            again = gw.evaluate_batch("Climb_TurningLeft", samples)
        killer.join()
        assert [(r.failed, r.undefined) for r in again] == [(r.failed, r.undefined) for r in expected]
        assert gw.restarts == 1 and gw.pid != first
        assert any("during evaluate" in r.getMessage() for r in caplog.records), caplog.text


def test_a_gateway_killed_with_a_call_unread_repeats_that_call_on_a_new_one():
    """The JVM dies with a call in its socket that it never read: the kernel resets the connection, and py4j gives
    up on the call with a bare Py4JError (its ERROR answer), not the Py4JNetworkError of a JVM that closed its
    socket. The client restarts the JVM and repeats the call all the same (tests/test_env_e2e.py's gateway killed
    mid-episode met either, by the timing of the kill)."""
    import signal
    import threading

    with ModelGateway(MODEL, CONSTRAINTS, jvm_args=QUICK_START_JVM_ARGS) as gw:
        expected = gw.describe()
        first = gw.pid
        os.kill(first, signal.SIGSTOP)  # stopped, the JVM cannot read the call that follows
        answered: list = []
        call = threading.Thread(target=lambda: answered.append(gw.describe()))
        call.start()
        # the call is written to the socket at once (were it not yet, the kill would meet the other case)
        time.sleep(1.0)
        os.kill(first, signal.SIGKILL)
        call.join(timeout=120)
        assert answered == [expected]
        assert gw.restarts == 1 and gw.pid != first
