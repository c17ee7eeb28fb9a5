"""uav-sim command line: start the embedded ArduPilot-compatible vehicle and serve it on loopback."""
from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading
import time

from uav_sim.server import Simulator
from uav_sim.vehicles import DEFAULT_VEHICLE, VEHICLE_CLASSES, fault_param, vehicle_class
from uav_sim.world import Home

DEFAULT_HOME = "-35.363261,149.165230,584,353"  # ArduPilot SITL's CMAC home


def parse_home(text: str) -> Home:
    parts = text.split(",")
    if len(parts) != 4:
        raise argparse.ArgumentTypeError(f"--home wants LAT,LON,ALT,HDG, got {text!r}")
    try:
        lat, lon, alt, hdg = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--home wants four numbers LAT,LON,ALT,HDG, got {text!r}") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise argparse.ArgumentTypeError(f"--home latitude/longitude out of range in {text!r}")
    return Home(lat, lon, alt, hdg)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="uav-sim", description=__doc__)
    ap.add_argument("--instance", type=int, default=0, help="TCP port 5760 + 10 * instance (as SITL's -I)")
    ap.add_argument("--speedup", type=float, default=1.0, help="vehicle seconds per wall second, 0 = flat out")
    ap.add_argument("--seed", type=int, default=0, help="RNG seed (parameter SIM_SEED)")
    ap.add_argument("--home", type=parse_home, default=parse_home(DEFAULT_HOME), help="LAT,LON,ALT,HDG")
    ap.add_argument("--vehicle", choices=sorted(VEHICLE_CLASSES), default=DEFAULT_VEHICLE,
                    help=f"the vehicle to simulate (default {DEFAULT_VEHICLE})")
    faults = "; ".join(f"{name}: " + ", ".join(f.name for f in vehicle_class(name).FAULTS)
                       for name in sorted(VEHICLE_CLASSES))
    ap.add_argument("--fault", type=str.upper, action="append", default=[],
                    help=f"inject a fault of the vehicle ({faults})")
    ap.add_argument("--lockstep", action="store_true", help="advance vehicle time only on MAV_CMD_USER_1")
    ap.add_argument("--udp", type=int, metavar="PORT", help="also serve MAVLink on udp:127.0.0.1:PORT")
    ap.add_argument("--exit-with-parent", action="store_true",
                    help="stop when the process that started this one exits (as tools that own the vehicle want)")
    ap.add_argument("-v", "--verbose", action="store_true", help="log connections and the real-time factor")
    return ap


def watch_parent(sim: Simulator) -> None:
    """Stop ``sim`` once its parent exits: a killed owner (SIGKILL, SIGTERM) runs no clean-up of its own."""
    parent = os.getppid()

    def watch() -> None:
        while not sim.stopped:
            if os.getppid() != parent:  # re-parented: the owner is gone
                sim.stopped = True
                return
            time.sleep(0.5)  # a wall-clock poll of the process table, not flight logic

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    # a southern/western home ("-35.36,...") would read as an option: bind it to --home as SITL's CLI does
    for i, a in enumerate(argv[:-1]):
        if a == "--home":
            argv[i:i + 2] = [f"--home={argv[i + 1]}"]
            break
    parser = build_parser()
    args = parser.parse_args(argv)
    for fault in args.fault:
        try:
            fault_param(fault, args.vehicle)
        except ValueError as e:
            parser.error(f"argument --fault: {e}")
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, stream=sys.stderr,
                        format="uav-sim: %(message)s")
    sim = Simulator(args.home, instance=args.instance, speedup=args.speedup, seed=args.seed,
                    faults=tuple(args.fault), lockstep=args.lockstep, udp_port=args.udp, vehicle=args.vehicle)
    try:
        where = sim.open()
    except OSError as e:
        print(f"uav-sim: cannot listen on port {sim.port}: {e}", file=sys.stderr)
        return 1

    def stop(signum, frame):
        sim.stopped = True

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    if args.exit_with_parent:
        watch_parent(sim)
    print(f"UAV-SIM READY {where}", flush=True)
    try:
        sim.serve_forever()
    finally:
        sim.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
