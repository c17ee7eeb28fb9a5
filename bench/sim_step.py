"""The copter simulator's hot path alone: physics, controllers, wind and battery stepped in this process (no
sockets, no MAVLink) through a scripted flight (take-off, GUIDED position, LOITER, CIRCLE, POSHOLD, ALT_HOLD,
RTL, LAND) in wind with turbulence and gusts. Prints CPU microseconds per 5 ms physics step, vehicle seconds per
CPU second, and a digest of the vehicle's whole state once per vehicle second: equal digests mean the same
floats, bit for bit (from two checkouts: ``PYTHONPATH=<other checkout>/uav-sim/src``).

The compiled step (uav_sim.compiled) is measured, then the same flights interpreted from the same sources in a
second process (``--interpreted`` alone runs only that): both figures, their ratio and whether the digests are
equal. Last line ``vehicle_s_per_cpu_s=<n>`` (of the first way measured).

    .venv/bin/python bench/sim_step.py [--seed 7] [--repeat 3] [--interpreted | --compiled-only]
"""
from __future__ import annotations

import argparse
import hashlib
import os
import subprocess
import sys
import time

from uav_sim import compiled

HOME_ARGS = (-35.363261, 149.165230, 584.0, 353.0)
FLIGHT = (("GUIDED", 5.0), ("takeoff", 15.0), ("goto", 15.0), ("LOITER", 10.0), ("CIRCLE", 20.0),
          ("POSHOLD", 5.0), ("ALT_HOLD", 5.0), ("RTL", 30.0), ("LAND", 15.0))
"""(what to do, vehicle seconds to fly after it)."""


def fly(seed: int) -> tuple[int, float, str]:
    """Steps, CPU seconds inside ``step`` and the state digest of one scripted flight."""
    from uav_sim.vehicles import vehicle_class
    from uav_sim.world import DT, Home

    vehicle = vehicle_class("copter")(Home(*HOME_ARGS))
    for name, value in (("SIM_SEED", seed), ("SIM_WIND_SPD", 3), ("SIM_WIND_TURB", 1), ("SIM_FLT_GUST", 1)):
        vehicle.params.set(name, value)
    vehicle.on_params_changed()
    vehicle.reboot()
    modes = {name: number for number, name in vehicle.MODE_NAMES.items()}
    digest = hashlib.sha256()
    steps, cpu = 0, 0.0
    for action, seconds in FLIGHT:
        if action == "takeoff":
            if not (vehicle.arm() and vehicle.takeoff(10.0)):
                raise RuntimeError("the scripted copter did not arm and take off")
        elif action == "goto":
            vehicle.guided_position(30.0, 20.0, 15.0)
        else:
            vehicle.set_mode(modes[action])
        for _ in range(round(seconds / DT)):
            t0 = time.process_time()
            vehicle.step()
            cpu += time.process_time() - t0
            steps += 1
            if steps % round(1.0 / DT) == 0:
                digest.update(compiled.state(vehicle))
    return steps, cpu, digest.hexdigest()[:16]


def measure(seed: int, repeat: int, label: str) -> tuple[float, str]:
    """Vehicle seconds per CPU second of the fastest of ``repeat`` flights, and their digest."""
    from uav_sim.world import DT

    best, digests = None, set()
    for _ in range(repeat):
        steps, cpu, digest = fly(seed)
        print(f"{label}: steps={steps} cpu_us_per_step={cpu / steps * 1e6:.1f} digest={digest}", flush=True)
        best = cpu if best is None else min(best, cpu)
        digests.add(digest)
    if len(digests) != 1:
        raise RuntimeError(f"the same flight gave different digests: {sorted(digests)}")
    return steps * DT / best, digests.pop()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--repeat", type=int, default=3, help="flights; the fastest counts (the others show the load)")
    way = ap.add_mutually_exclusive_group()
    way.add_argument("--interpreted", action="store_true", help="only the interpreted step")
    way.add_argument("--compiled-only", action="store_true", help="no interpreted comparison")
    args = ap.parse_args()
    if args.interpreted:
        compiled.run_interpreted()
        speed, _ = measure(args.seed, args.repeat, "interpreted")
    else:
        missing = compiled.not_current()
        if missing:
            print("not compiled or stale (./build.sh build): " + ", ".join(missing), flush=True)
        speed, digest = measure(args.seed, args.repeat, "not built" if missing else "compiled")
        if not args.compiled_only:
            out = subprocess.run([sys.executable, __file__, "--interpreted", "--seed", str(args.seed),
                                  "--repeat", str(args.repeat)], capture_output=True, text=True, check=True).stdout
            flights = [line for line in out.splitlines() if line.startswith("interpreted:")]
            print("\n".join(flights))
            old = float(out.splitlines()[-1].split("=")[1])
            old_digest = flights[-1].rsplit("digest=", 1)[1]
            print(f"interpreted_vehicle_s_per_cpu_s={old:.0f} ratio_compiled_interpreted={speed / old:.2f} "
                  f"same_digest={digest == old_digest}")
    print("load_average=" + "/".join(f"{x:.1f}" for x in os.getloadavg()))
    print(f"vehicle_s_per_cpu_s={speed:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
