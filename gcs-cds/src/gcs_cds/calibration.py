"""The calibration sweep: frames over each instrument's whole scale, what a correct display shows for each, and
each reading's resolution (the tolerance the image oracle must meet)."""

from __future__ import annotations

from gcs_cds.bridge import TelemetryFrame
from gcs_cds.geometry import DISPLAY

KNOTS_PER_MPS = 3600 / 1852
FEET_PER_M = 1 / 0.3048

RESOLUTION = {"AirspeedIndicator.needle_kt": 1.0, "AirspeedIndicator.tape_kt": 0.5, "Altimeter.altitude_ft": 0.5,
              "TurnCoordinator.bank_deg": 1.0}
"""Half a digit for the readouts (they show whole numbers); one scale unit for the needle and the symbol."""


def expected(frame: TelemetryFrame) -> dict[str, float]:
    """What a correct display shows for ``frame``, in the CDS keys."""
    limit = DISPLAY["TurnCoordinator"]["limit_deg"]
    kt = frame.airspeed_mps * KNOTS_PER_MPS
    return {"AirspeedIndicator.needle_kt": kt, "AirspeedIndicator.tape_kt": round(kt),
            "Altimeter.altitude_ft": round(frame.altitude_msl_m * FEET_PER_M),
            "TurnCoordinator.bank_deg": max(-limit, min(limit, frame.roll_deg))}


def sweep(n: int) -> list[TelemetryFrame]:
    """``n`` frames spread over each instrument's whole scale, the instruments out of step with one another
    (low-discrepancy steps), the bank beyond the turn coordinator's limit on both sides."""
    asi = DISPLAY["AirspeedIndicator"]
    frames = []
    for i in range(n):
        kt = asi["min_kt"] + (asi["max_kt"] - asi["min_kt"]) * ((i * 0.37) % 1.0)
        ft = 1500 + 1700 * ((i * 0.61) % 1.0)
        bank = -50 + 100 * ((i * 0.23) % 1.0)
        frames.append(TelemetryFrame(time_s=float(i), airspeed_mps=kt / KNOTS_PER_MPS, altitude_msl_m=ft / FEET_PER_M,
                                     roll_deg=bank, pitch_deg=0.0, heading_deg=0.0, climb_mps=0.0))
    return frames
