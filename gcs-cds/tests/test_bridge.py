"""The bridge serves the page on loopback and carries the embedded plane's MAVLink telemetry to it."""

from __future__ import annotations

import time
import urllib.error
import urllib.request

import pytest
from uast_testsupport import first_free_instance, start_flight
from uav_commands import Outcome
from uav_commands.vehicles import DEFAULT_HOME, EmbeddedVehicle

from gcs_cds.bridge import MavlinkFeed
from gcs_cds.calibration import FEET_PER_M as FT
from gcs_cds.calibration import KNOTS_PER_MPS as KT
from gcs_cds.oracle import DisplayOracle



def test_the_page_is_served_on_loopback_and_nothing_outside_its_folder(bridge):
    host, port = bridge.url().split("/")[2].split(":")
    assert host == "127.0.0.1"
    with urllib.request.urlopen(bridge.url(), timeout=5) as response:
        assert b"<steelseries-altimeter" in response.read()
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(f"http://127.0.0.1:{port}/..%2F..%2Fpyproject.toml", timeout=5)
    assert refused.value.code == 404


@pytest.mark.e2e
def test_the_embedded_plane_s_telemetry_reaches_the_instruments(bridge, browser):
    instance = first_free_instance(range(40, 60))
    with EmbeddedVehicle(instance=instance, speedup=1.0, seed=3, lockstep=False, vehicle="plane") as plane, \
            DisplayOracle(bridge, browser=browser) as display, \
            MavlinkFeed(bridge, plane.connection_string) as feed:
        deadline = time.monotonic() + 30
        while feed.frames < 5 and time.monotonic() < deadline:
            time.sleep(0.1)
        feed.stop()  # hold the last frame on the display while it is read
        assert feed.frames >= 5, "no telemetry frames from the plane"
        display.wait_rendered(bridge.seq)
        capture = display.read(feed.last)
    # on the ground at home, wings level, engine off
    assert capture.vehicle["LocationGlobal.altitude_MSL"] == pytest.approx(DEFAULT_HOME[2], abs=2)
    assert capture.displayed["Altimeter.altitude_ft"] == round(feed.last.altitude_msl_m * FT)
    assert capture.displayed["AirspeedIndicator.tape_kt"] == round(feed.last.airspeed_mps * KT)
    assert capture.displayed["TurnCoordinator.bank_deg"] == pytest.approx(feed.last.roll_deg, abs=1)


@pytest.mark.e2e
def test_a_banking_plane_is_shown_banking_left_at_its_airspeed_and_altitude(bridge, browser):
    """The plane flown by uav-commands (lockstep: vehicle time stands still between verbs, so the last frame is
    what the vehicle is doing while the display is read)."""
    flight = start_flight(EmbeddedVehicle(instance=first_free_instance(range(60, 80)), speedup=0, seed=5,
                                          vehicle="plane"))
    try:
        with DisplayOracle(bridge, browser=browser) as display, \
                MavlinkFeed(bridge, flight.simulator.connection_string) as feed:
            for event, window in (("Arm", 3.0), ("Takeoff", 30.0), ("TurnLeft", 6.0)):
                result = flight.execute(event, window=window)
                assert result.outcome is Outcome.DONE, (event, result.message)
            time.sleep(1.0)  # the feed has read what the vehicle sent up to the pause
            feed.stop()
            display.wait_rendered(bridge.seq)
            capture = display.read(feed.last)
    finally:
        flight.vehicle.close()
        flight.simulator.stop()
    assert feed.last.airspeed_mps > 8 and feed.last.roll_deg < -10, feed.last
    assert capture.displayed["AirspeedIndicator.tape_kt"] == round(feed.last.airspeed_mps * KT)
    assert abs(capture.displayed["AirspeedIndicator.needle_kt"] - feed.last.airspeed_mps * KT) <= 1
    assert capture.displayed["Altimeter.altitude_ft"] == round(feed.last.altitude_msl_m * FT)
    assert capture.displayed["TurnCoordinator.bank_deg"] == pytest.approx(feed.last.roll_deg, abs=1)
    assert capture.displayed["TurnCoordinator.direction"] == -1
