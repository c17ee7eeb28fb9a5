"""Reading displayed values back from an instrument's pixels (an RGB screenshot of one element, numpy HxWx3).

Each reader returns the value in the instrument's unit, or raises :class:`ReadError` naming what it could not
find (no needle, no digits): a value the display does not show is absent, never guessed.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytesseract

from gcs_cds.geometry import DISPLAY


class ReadError(ValueError):
    """An instrument's value could not be read from its pixels; the message says which and why."""


def decode_png(png: bytes) -> np.ndarray:
    image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise ReadError("the screenshot is not a PNG image")
    return image  # BGR, as OpenCV keeps it


def _needle_angle_deg(mask: np.ndarray, centre: tuple[float, float], r_min: float, r_max: float,
                      instrument: str) -> float:
    """The screen angle (degrees clockwise from +x) of the needle pixels in ``mask``, from their circular mean
    about ``centre`` within the annulus [r_min, r_max] (inside it is the knob, outside the scale)."""
    ys, xs = np.nonzero(mask)
    dx, dy = xs - centre[0], ys - centre[1]
    r = np.hypot(dx, dy)
    keep = (r >= r_min) & (r <= r_max)
    if keep.sum() < 20:
        raise ReadError(f"{instrument}: no needle visible ({int(keep.sum())} needle pixels)")
    # weight by radius: the needle's far end fixes its direction better than pixels near the hub
    w = r[keep]
    angle = math.degrees(math.atan2(float((w * dy[keep] / r[keep]).sum()), float((w * dx[keep] / r[keep]).sum())))
    return angle % 360.0


def airspeed_needle_kt(image: np.ndarray) -> float:
    """The airspeed dial's red needle → knots, from the dial's linear scale (display.json)."""
    scale = DISPLAY["AirspeedIndicator"]
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    red = cv2.inRange(hsv, (0, 90, 90), (8, 255, 255)) | cv2.inRange(hsv, (165, 90, 90), (180, 255, 255))
    h, w = red.shape
    angle = _needle_angle_deg(red, ((w - 1) / 2, (h - 1) / 2), 0.12 * w, 0.36 * w, "AirspeedIndicator needle")
    fraction = ((angle - scale["zero_angle_deg"]) % 360.0) / scale["sweep_deg"]
    if fraction > 1.0:  # in the dial's free sector: below zero or above the end stop
        fraction = 0.0 if fraction > 1.0 + (360.0 / scale["sweep_deg"] - 1.0) / 2 else 1.0
    return scale["min_kt"] + fraction * (scale["max_kt"] - scale["min_kt"])


def ocr_number(image: np.ndarray, instrument: str, dark_digits: bool) -> float:
    """Digits of a readout window → a number, by Tesseract (one text line, digits and minus only)."""
    grey = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    grey = cv2.resize(grey, None, fx=3, fy=3, interpolation=cv2.INTER_CUBIC)
    # a fixed mid-grey threshold: Otsu splits a readout's bevel gradient from its face instead
    _, binary = cv2.threshold(grey, 128, 255, cv2.THRESH_BINARY if dark_digits else cv2.THRESH_BINARY_INV)
    binary = cv2.copyMakeBorder(binary, 20, 20, 20, 20, cv2.BORDER_CONSTANT, value=255)
    text = pytesseract.image_to_string(binary, config="--psm 7 -c tessedit_char_whitelist=-0123456789").strip()
    if not text or not any(c.isdigit() for c in text):
        raise ReadError(f"{instrument}: OCR read no digits in the readout")
    try:
        return float(text.replace(" ", ""))
    except ValueError:
        raise ReadError(f"{instrument}: OCR read {text!r}, not a number") from None


def airspeed_tape_kt(image: np.ndarray) -> float:
    """The airspeed tape's readout window (white, black digits, centred on the tape) → knots."""
    scale = DISPLAY["AirspeedIndicator"]
    mid = scale["tape_height_px"] // 2
    window = image[mid - 17:mid + 17, 7:scale["tape_width_px"] - 19]
    return ocr_number(window, "AirspeedIndicator tape", dark_digits=True)


def turn_coordinator_bank_deg(image: np.ndarray) -> float:
    """The turn coordinator's amber aircraft symbol → bank angle in degrees (right wing down > 0), from the
    principal axis of the symbol's pixels."""
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    amber = cv2.inRange(hsv, (12, 150, 150), (24, 255, 255))
    ys, xs = np.nonzero(amber)
    if len(xs) < 200:
        raise ReadError(f"TurnCoordinator: no aircraft symbol visible ({len(xs)} symbol pixels)")
    points = np.stack([xs, ys]).astype(float)
    points -= points.mean(axis=1, keepdims=True)
    eigenvalues, eigenvectors = np.linalg.eigh(points @ points.T)
    vx, vy = eigenvectors[:, int(np.argmax(eigenvalues))]
    bank = math.degrees(math.atan2(vy, vx))
    return (bank + 90.0) % 180.0 - 90.0  # the wings' axis has no head: fold into [-90, 90)


def turn_direction(bank_deg: float) -> int:
    """-1 left, 0 wings level (within the symbol's 1° reading resolution), +1 right."""
    return 0 if abs(bank_deg) < 1.0 else (1 if bank_deg > 0 else -1)


def altimeter_ft(image: np.ndarray) -> float:
    """The altimeter's digital readout (white digits on black, below the dial) → feet."""
    return ocr_number(image[4:-4, 4:-4], "Altimeter readout", dark_digits=False)
