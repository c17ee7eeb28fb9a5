"""The gateway client against the real model handler (a child JVM) on the published ArduCopter model and its
48 constraints, read from ``<repo>/../shared/reference`` (never copied)."""

from __future__ import annotations

import logging
import math
import os
import signal
from pathlib import Path

import pytest

from aitester.gateway import DEFAULT_JAR, QUICK_START_JVM_ARGS, REPO_ROOT, EvaluationResult, GatewayError, ModelGateway

PUBLISHED = REPO_ROOT.parent / "shared" / "reference" / "uast-toolset" / "ModelHandler"
MODEL = PUBLISHED / "models" / "ArduCopter-DM.uml"
CONSTRAINTS = PUBLISHED / "constraints" / "copter-constraints.ocl"

if not DEFAULT_JAR.exists():
    pytest.skip(f"{DEFAULT_JAR} is not built (./build.sh build)", allow_module_level=True)
if not PUBLISHED.is_dir():
    pytest.skip(f"the published models are not at {PUBLISHED} (they are not shipped with the repository)",
                allow_module_level=True)

NOMINAL = {"UAV.airspeed": 5.0, "UAV.groundspeed": 5.0, "UAV.thrust": 0.5, "UAV.heading": 50.0,
           "Location.latitude": 45.0, "Location.longitude": 7.6, "LocationGlobalRelative.altitude_AGL": 20.0,
           "Battery.level": 80.0, "Attitude.roll": 2.0, "Attitude.pitch": 2.0, "Attitude.yaw": 2.0,
           "Attitude.roll_speed": 2.0, "Attitude.pitch_speed": 2.0, "Attitude.yaw_speed": 2.0,
           "Attitude.yaw_rate": 2.0}


@pytest.fixture(scope="module")
def gateway():
    with ModelGateway(MODEL, CONSTRAINTS, jvm_args=QUICK_START_JVM_ARGS) as gw:
        yield gw


def test_describe_follows_the_interface(gateway):
    d = gateway.describe()
    assert d["model"] == "ArduCopter"
    # ModelGateway hands Java resolved paths: compare files, not spellings (../shared may be a symlink)
    assert Path(d["model_file"]) == MODEL.resolve()
    assert [Path(f) for f in d["constraints_files"]] == [CONSTRAINTS.resolve()]
    names = [s["name"] for s in d["states"]]
    assert len(names) == 17 and names[0] == "Disarmed"
    climb_left = d["states"][names.index("Climb_TurningLeft")]
    assert climb_left == {"name": "Climb_TurningLeft", "path": ["Climb", "TurningLeft"],
                          "stereotypes": ["Climb", "TurningLeft"], "initial": False, "final": False}
    assert [s["name"] for s in d["states"] if s["initial"]] == ["Disarmed"]
    assert {"source": "TakeOff", "event": "increaseAlt", "target": "Climb_FlyingStraight", "guard": None} \
        in d["transitions"]
    assert {"name": "increaseThurst", "stereotypes": ["DecreaseThurst"], "operation": "increaseThurst"} in d["events"]
    assert {"key": "UAV.thrust", "class": "ArduCopter", "property": "thrust", "type": "Real"} in d["observations"]
    assert len(d["constraints"]) == 48
    c16 = d["constraints"][15]
    assert c16["id"] == "C16" and c16["states"] == ["TakeOff"] and c16["keys"] == ["UAV.airspeed"]
    assert Path(c16["file"]) == CONSTRAINTS.resolve()
    assert d["constraints"][0]["states"] == []


def test_evaluate_reports_failed_and_undefined_apart(gateway):
    assert gateway.evaluate("TakeOff", NOMINAL).failed == ()
    sample = dict(NOMINAL, **{"UAV.groundspeed": 12.0})
    del sample["UAV.airspeed"]
    r = gateway.evaluate("TakeOff", sample)
    assert isinstance(r, EvaluationResult)
    assert r.failed == ("C17",)
    assert r.undefined == ("C1", "C16")
    assert r.micros > 0


def test_evaluate_batch_equals_evaluate_one_by_one(gateway):
    samples = [dict(NOMINAL, **{"Attitude.roll": float(roll)}) for roll in (-31, 0, 4.5, 5.5, 29.999, 30.001)]
    batch = gateway.evaluate_batch("PositionHold", samples)
    single = [gateway.evaluate("PositionHold", s) for s in samples]
    assert [r.failed for r in batch] == [r.failed for r in single]
    assert [r.failed for r in batch] == [("C8", "C31"), (), (), ("C31",), ("C31",), ("C8", "C31")]


def test_margins_are_signed_by_the_verdicts_and_none_where_undefined(gateway):
    applicable = [c["id"] for c in gateway.describe()["constraints"] if not c["states"] or "TakeOff" in c["states"]]
    samples = [NOMINAL, dict(NOMINAL, **{"UAV.groundspeed": 12.0, "UAV.airspeed": 0.0}),
               {k: v for k, v in NOMINAL.items() if k != "UAV.airspeed"}]
    for r in gateway.evaluate_batch("TakeOff", samples):
        assert list(r.margins) == applicable
        for cid, margin in r.margins.items():
            assert (margin is None) == (cid in r.undefined), cid
            assert margin is None or (margin < 0) == (cid in r.failed), (cid, margin)
    violated = gateway.evaluate("TakeOff", samples[1]).margins
    assert violated["C17"] == pytest.approx(-0.02)  # min(12 - 0, 10 - 12) / 100, groundspeed's bounds span 100
    assert violated["C1"] < 0 and abs(violated["C1"]) < 1e-6  # airspeed > 0 at 0: on the bound, excluded


def test_resolve_and_check(gateway):
    assert gateway.resolve("TakeOff", "increaseAlt", NOMINAL) == "Climb_FlyingStraight"
    assert gateway.resolve("Climb_FlyingStraight", "turnLeft", NOMINAL) == "Climb_TurningLeft"
    report = gateway.check()
    assert report["counts"]["constraints"] == 48
    texts = [f["text"] for f in report["findings"] if f["severity"] == "error"]
    assert any("event increaseThurst is stereotyped «DecreaseThurst», the opposite of its name" in t for t in texts)


def test_bad_input_raises_the_java_message_and_the_gateway_stays_up(gateway):
    with pytest.raises(GatewayError) as e:
        gateway.evaluate("Hovering", NOMINAL)
    assert str(e.value) == "<request>: unknown state Hovering [Hovering]"
    with pytest.raises(GatewayError) as e:
        gateway.evaluate("TakeOff", {"UAV.airspeed": math.nan, "UAV.thrust": math.inf})
    assert sorted(e.value.diagnostics) == ["<sample>: sample value is not a finite number: Infinity [UAV.thrust]",
                                           "<sample>: sample value is not a finite number: NaN [UAV.airspeed]"]
    with pytest.raises(GatewayError) as e:
        gateway.resolve("Disarmed", "takeoff", NOMINAL)
    assert str(e.value) == "<request>: no transition on takeoff from Disarmed [takeoff]"
    with pytest.raises(GatewayError) as e:
        gateway.evaluate_batch("TakeOff", [NOMINAL] * 2 + [{f"K.k{i}": 1.0 for i in range(5000)}])
    assert str(e.value) == "<samples[2]>: oversized sample: 5000 keys, at most 4096 [samples[2]]"
    assert gateway.evaluate("TakeOff", NOMINAL).failed == ()


def test_save_instance_model(gateway, tmp_path):
    gateway.evaluate("TakeOff", dict(NOMINAL, **{"UAV.thrust": 0.375}))
    path = gateway.save_instance_model(tmp_path / "instances.uml")
    text = path.read_text()
    assert 'value="0.375"' in text and "uml:InstanceSpecification" in text


def test_a_dead_gateway_is_restarted_on_the_next_call(caplog):
    with ModelGateway(MODEL, CONSTRAINTS, jvm_args=QUICK_START_JVM_ARGS) as gw:
        first = gw.pid
        os.kill(first, signal.SIGKILL)
        gw._process.wait()
        with caplog.at_level(logging.WARNING, logger="aitester.gateway"):
            assert gw.evaluate("Armed", dict(NOMINAL, **{"Battery.level": 5.0})).failed == ("C7", "C15")
        assert gw.restarts == 1
        assert gw.pid != first
        assert any("model gateway died" in r.getMessage() and "restarting" in r.getMessage() for r in caplog.records)
    assert gw.pid is None


def test_start_failure_carries_the_java_error(tmp_path):
    bad = tmp_path / "bad.ocl"
    bad.write_text("context ArduCopter inv broken: self.airspeed > > 0\n")
    with pytest.raises(GatewayError) as e:
        ModelGateway(MODEL, bad, jvm_args=QUICK_START_JVM_ARGS)
    assert "exited with code 1 before it was ready" in str(e.value)
    assert f"<{bad}:1:48>: OCL: \">\" unexpected token(s) [broken]" in str(e.value)

