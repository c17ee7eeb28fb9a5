"""``aitester fly --vehicle plane`` end to end: a scripted flight of the embedded ArduPlane, on the real gateway.
No plane model exists yet in shared-models/, so it flies the ArduCopter model's events, those the plane has verbs
for (the others are never allowed)."""

import csv
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from aitester.config import system_files
from aitester.gateway import DEFAULT_JAR, JAR_ENV

pytestmark = pytest.mark.e2e

JAR = Path(os.environ.get(JAR_ENV) or DEFAULT_JAR)
MODEL, CONSTRAINTS = system_files("ArduCopter")
ALT = "LocationGlobalRelative.altitude_AGL"

if not JAR.exists() or not MODEL.exists():
    pytest.skip(f"{JAR} or {MODEL} does not exist yet (./build.sh build)", allow_module_level=True)


def aitester(*args, returncode=0):
    proc = subprocess.run([sys.executable, "-m", "aitester.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=900)
    assert proc.returncode == returncode, proc.stderr[-3000:]
    return proc


def test_fly_records_a_plane_flight_from_take_off_to_auto_landing(tmp_path):
    log = tmp_path / "plane.csv"
    proc = aitester("fly", "--vehicle", "plane", "--events", "armUAV,takeoff,holdPosition,landUAV,disarmUAV",
                    "--seed", "2", "--csv", log)
    assert "(the flight ended: goal)" in proc.stdout.splitlines()[-1]
    assert "does not fly moveBackward" in proc.stderr  # the copter model's events the plane has no verb for
    with log.open() as f:
        rows = list(csv.DictReader(f))
    assert list(Counter(r["state"] for r in rows)) == ["Armed", "TakeOff", "PositionHold", "Landing", "Landed"]
    climbed = max(float(r[ALT]) for r in rows if r["state"] == "TakeOff")
    assert climbed >= 48.0, "TAKEOFF climbs to TKOFF_ALT (50 m)"
    airspeed = [float(r["UAV.airspeed"]) for r in rows if r["state"] == "PositionHold"]
    assert min(airspeed) > 10.0, "a fixed wing loiters, it does not hover"
    assert float(rows[-1][ALT]) < 1.0


def test_fly_refuses_an_event_the_plane_does_not_fly_and_a_fault_of_the_copter(tmp_path):
    err = aitester("fly", "--vehicle", "plane", "--events", "armUAV,takeoff,moveBackward", "--csv",
                   tmp_path / "x.csv", returncode=2).stderr
    assert "the vehicle does not fly moveBackward" in err
    err = aitester("fly", "--vehicle", "plane", "--faults", "MOTOR_WEAK", "--events", "armUAV", "--csv",
                   tmp_path / "x.csv", returncode=2).stderr
    assert "unknown fault 'MOTOR_WEAK'" in err and "(of the plane)" in err and not (tmp_path / "x.csv").exists()
