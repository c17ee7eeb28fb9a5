"""Each display fault is seen by comparing the values read back from pixels with the vehicle's; the display
without it shows the same flight correctly (README.md, "Display faults", names each fault's constraint)."""

from __future__ import annotations

import pytest

from gcs_cds.bridge import DisplayBridge, TelemetryFrame
from gcs_cds.calibration import FEET_PER_M as FT
from gcs_cds.calibration import KNOTS_PER_MPS as KT
from gcs_cds.geometry import DISPLAY, FAULTS
from gcs_cds.oracle import Capture, DisplayOracle

LIMIT = DISPLAY["TurnCoordinator"]["limit_deg"]
P = DISPLAY["faults"]


def frame(t: float = 0.0, kt: float = 20.0, ft: float = 1900.0, bank: float = 0.0) -> TelemetryFrame:
    return TelemetryFrame(time_s=t, airspeed_mps=kt / KT, altitude_msl_m=ft / FT, roll_deg=bank, pitch_deg=0.0,
                          heading_deg=0.0, climb_mps=0.0)


def true_kt(c: Capture) -> float:
    return c.vehicle["UAV.airspeed"] * KT


def true_ft(c: Capture) -> float:
    return c.vehicle["LocationGlobal.altitude_MSL"] * FT


def shown(c: Capture, key: str) -> float:
    return c.displayed[key]


# fault -> (the frames flown, the constraint on the last capture that the fault breaks)
SCENARIOS = {
    "asi_split": ([frame(kt=P["asi_split"]["above_kt"] + 10)],
                  lambda c: abs(shown(c, "AirspeedIndicator.needle_kt") - shown(c, "AirspeedIndicator.tape_kt")) <= 2),
    "alt_band": ([frame(ft=(P["alt_band"]["from_ft"] + P["alt_band"]["to_ft"]) / 2)],
                 lambda c: abs(shown(c, "Altimeter.altitude_ft") - true_ft(c)) <= 20),
    "tc_overscale": ([frame(bank=40.0)],
                     lambda c: abs(shown(c, "TurnCoordinator.bank_deg")) <= LIMIT + 1),
    "tc_left_sign": ([frame(bank=-20.0)],
                     lambda c: shown(c, "TurnCoordinator.direction") == (-1 if c.vehicle["Attitude.roll"] < -1 else
                                                                         1 if c.vehicle["Attitude.roll"] > 1 else 0)),
    "asi_frozen": ([frame(t=0, kt=20.0), frame(t=1, kt=45.0)],
                   lambda c: abs(shown(c, "AirspeedIndicator.needle_kt") - true_kt(c)) <= 2),
    "alt_units": ([frame(ft=2100.0)],
                  lambda c: abs(shown(c, "Altimeter.altitude_ft") - true_ft(c)) <= 20),
    "alt_lag": ([frame(t=t, ft=2200.0 + 100 * t) for t in (0.0, 1.0, 2.0, 3.0, 4.0)],
                lambda c: abs(shown(c, "Altimeter.altitude_ft") - true_ft(c)) <= 20),
    "asi_clip": ([frame(kt=P["asi_clip"]["at_kt"] + 15)],
                 lambda c: abs(shown(c, "AirspeedIndicator.needle_kt") - true_kt(c)) <= 2),
    "asi_zorder": ([frame(kt=30.0)],
                   lambda c: "AirspeedIndicator.needle_kt" in c.displayed),
}


def test_every_fault_of_the_display_has_a_scenario():
    assert set(SCENARIOS) == set(FAULTS)


def fly(oracle: DisplayOracle, frames: list[TelemetryFrame]) -> Capture:
    for f in frames[:-1]:
        oracle.show(f)
    return oracle.capture(frames[-1])


@pytest.mark.parametrize("fault", sorted(SCENARIOS))
def test_a_display_fault_breaks_its_constraint_and_the_correct_display_does_not(fault, browser, display):
    frames, constraint = SCENARIOS[fault]
    assert constraint(fly(display, frames)), "the fault-free display breaks the constraint"
    # a bridge of its own: a new page is first sent the bridge's latest frame, which a frozen needle would keep
    with DisplayBridge() as own, DisplayOracle(own, faults=(fault,), browser=browser) as faulty:
        capture = fly(faulty, frames)
    assert not constraint(capture), (capture.displayed, capture.unread)
