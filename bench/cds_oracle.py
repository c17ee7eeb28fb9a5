"""The GCS-CDS image oracle: screenshots read per second per instrument, and calibration accuracy per instrument
(the error between the value set through the bridge and the value read back from the pixels, over a sweep of
each instrument's whole scale; target: within the instrument's resolution on >= 99 % of frames).

    .venv/bin/python bench/cds_oracle.py [--frames 200]

One headless Debian Chromium, the fault-free display, frames driven through the bridge. Per instrument, the
rate counts one element screenshot plus its reading (OpenCV or Tesseract) per frame; ``capture_per_s`` is the
whole capture (draw the frame, screenshot and read every instrument). Last line: ``capture_per_s=<n>``.
"""
from __future__ import annotations

import argparse
import time

from gcs_cds import readers
from gcs_cds.bridge import DisplayBridge
from gcs_cds.calibration import RESOLUTION, expected, sweep
from gcs_cds.oracle import READINGS, DisplayOracle


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=200, help="calibration frames (default 200)")
    args = parser.parse_args()
    frames = sweep(args.frames)
    seconds = {key: 0.0 for key in READINGS}
    errors: dict[str, list[float]] = {key: [] for key in READINGS}
    unread = {key: 0 for key in READINGS}
    with DisplayBridge() as bridge, DisplayOracle(bridge) as oracle:
        start = time.perf_counter()
        for frame in frames:
            oracle.show(frame)
            want = expected(frame)
            for key, (selector, read) in READINGS.items():
                t0 = time.perf_counter()
                png = oracle.screenshot(selector)
                try:
                    errors[key].append(abs(read(readers.decode_png(png)) - want[key]))
                except readers.ReadError:
                    unread[key] += 1
                seconds[key] += time.perf_counter() - t0
        total = time.perf_counter() - start
    print(f"{'instrument key':30} {'reads/s':>8} {'within res':>11} {'resolution':>10} {'mean err':>9} "
          f"{'max err':>8} {'unread':>6}")
    for key in READINGS:
        within = sum(e <= RESOLUTION[key] for e in errors[key]) / len(frames)
        mean = sum(errors[key]) / len(errors[key]) if errors[key] else float("nan")
        print(f"{key:30} {len(frames) / seconds[key]:8.2f} {100 * within:10.2f}% {RESOLUTION[key]:10g} "
              f"{mean:9.3f} {max(errors[key], default=float('nan')):8.3f} {unread[key]:6d}")
    print(f"frames={len(frames)} wall_s={total:.1f}")
    print(f"capture_per_s={len(frames) / total:.2f}")


if __name__ == "__main__":
    main()
