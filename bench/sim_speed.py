"""Real-time factor of the embedded simulator with a client attached at DroneKit's default stream rates
(REQUEST_DATA_STREAM all at 4 Hz), free-running, on the ground and while flying (copter: take-off, hover, circle;
plane: take-off, loiter, circle), and its launch-to-armable time; ArduPilot SITL side by side at the same
speed-ups when ARDUPILOT_SITL (copter) or ARDUPILOT_SITL_PLANE (plane) is set.

    .venv/bin/python bench/sim_speed.py [--vehicle copter|plane] [--speedup 20 0] [--seconds 60] [--seed 1]
                                        [--cpus 1,2] [--client uast,dronekit] [--repeat 1]
    ARDUPILOT_SITL=/work/sitl/bin/arducopter .venv/bin/python bench/sim_speed.py
    ARDUPILOT_SITL_PLANE=/work/sitl/bin/arduplane .venv/bin/python bench/sim_speed.py --vehicle plane

``--client`` names the clients measured, one figure set each, in the given order, in the same run (with
``--repeat N``, N rounds of them alternately for every speed-up and CPU count): ``uast`` is the pipeline's own,
:func:`uav_commands.connect` (its :class:`~uav_commands.link.UastVehicle`: its chunked reads, its message hook,
the fixed receive buffer of a free-running vehicle), with its telemetry put back to the bench's streams once connected
(DroneKit's REQUEST_DATA_STREAM all at 4 Hz and the 1 Hz HEARTBEAT, where the pipeline asks for 10 Hz); ``dronekit``
is a plain ``dronekit.connect``, shown beside it so that nothing is hidden. Both fly the same flight through the
same DroneKit attributes.

``--speedup 0`` runs the embedded simulator as fast as it can, and SITL at ``--speedup`` :data:`SITL_FLAT_OUT`
(SITL has no "as fast as possible" setting; that speed-up is beyond what it reaches). Every phase waits on
vehicle time (the newest time_boot_ms); wall time is only measured. Last line: ``realtime_factor=<n>``, the
embedded simulator's vehicle seconds per wall second while flying at speed-up 0 (else at the last speed-up), with
the pipeline's client (``uast``; DroneKit's if ``--client`` leaves it out), its last round.
``vehicle_s_per_cpu_s`` is the vehicle seconds from armable to the end per CPU second of the simulator's process:
on a loaded machine the wall-time figures measure the load, this one the simulator; the load average is printed
before the last line.

``--cpus 1,2`` measures the embedded simulator once per count given, the vehicle "on one core" and "on both
cores": this process (DroneKit's client, whose threads share one GIL) and the simulator it starts (one thread)
pinned together to the first N CPUs this process may run on (``os.sched_setaffinity``, inherited by the
simulator's process and DroneKit's threads). Beside each count's flying ``realtime_factor`` it prints the CPU
microseconds per vehicle second of the simulator and of the client, and ``cpu_bound_rtf``: the real-time factor
those CPU costs allow on N idle cores, vehicle seconds / max((simulator + client CPU s) / N, simulator CPU s,
client CPU s), which does not depend on the load (each process runs on one core at a time; it leaves out the wake-up
latencies, so the flying figure on idle cores is below it). The last line is then the last count's flying
``realtime_factor`` at speed-up 0 (``--cpus 1,2``: both cores'), with the client named above.
"""
from __future__ import annotations

import argparse
import contextlib
import itertools
import os
import socket
import sys
import threading
import time
from dataclasses import dataclass

import dronekit
import psutil
from dronekit import VehicleMode
from pymavlink import mavutil
from uav_commands.link import connect, keep_up_with_free_running
from uav_commands.vehicles import DEFAULT_HOME, EmbeddedVehicle, SitlVehicle

SITL_INSTANCES = (3, 4, 5)
"""-I instances this benchmark may give SITL (tcp 5790..5812); the first whose ports are free is used."""
SITL_FLAT_OUT = 1000.0
STREAM_RATE = 4
"""Hz, DroneKit's default REQUEST_DATA_STREAM rate."""
TAKEOFF_ALTITUDE = 10.0  # m above home, the copter's
PLANE_TAKEOFF_MARGIN = 2.0  # m under TKOFF_ALT at which the plane's take-off counts as done (as its verb waits)
COMMAND_TIMEOUT = 600.0
"""Vehicle seconds a mode change, arming or take-off may take to show: a free-running vehicle flies on while
the client acts, 600 vehicle s is ~5 wall s flat out."""
BENCH_PARAMETERS = {"copter": {"DISARM_DELAY": 0, "RC_OVERRIDE_TIME": 120}, "plane": {"RC_OVERRIDE_TIME": 120}}
"""Set on both vehicles (embedded and SITL) before flying: flat out, the client's take-off may come more than the
default 10 vehicle s after arming (the copter's auto-disarm), and its RC override refresh more than 3 vehicle s
apart."""
SITL_ENVIRONMENT = {"copter": ("ARDUPILOT_SITL", "quad"), "plane": ("ARDUPILOT_SITL_PLANE", "plane")}
"""Per vehicle: the variable naming the SITL binary, and its --model."""
WALL_WATCHDOG = 300.0
"""Wall seconds any one phase may take before the benchmark gives up on the vehicle."""
TIME_MESSAGES = ("SYSTEM_TIME", "ATTITUDE", "GLOBAL_POSITION_INT")
CLIENTS = ("uast", "dronekit")
"""``--client``: the pipeline's (uav_commands.connect), then a plain DroneKit one."""
CONNECT_TIMEOUT = 120.0
"""Wall seconds to connect and see the vehicle ready (its parameters and first telemetry)."""


@dataclass
class Phase:
    name: str
    vehicle_s: float
    wall_s: float

    @property
    def realtime_factor(self) -> float:
        return self.vehicle_s / self.wall_s if self.wall_s > 0 else float("inf")


class VehicleClock:
    """The vehicle's time (newest time_boot_ms of SYSTEM_TIME, ATTITUDE or GLOBAL_POSITION_INT) and waits on it."""

    def __init__(self, vehicle: dronekit.Vehicle):
        self.vehicle = vehicle
        self.ms = 0
        self.cond = threading.Condition()
        for name in TIME_MESSAGES:
            vehicle.add_message_listener(name, self._tick)
        w0 = time.monotonic()
        with self.cond:
            while self.ms == 0:  # a link-level wait: the first stamped message after connecting
                if time.monotonic() - w0 > WALL_WATCHDOG:
                    raise RuntimeError(f"no {'/'.join(TIME_MESSAGES)} within {WALL_WATCHDOG:.0f} wall s")
                self.cond.wait(0.5)

    def _tick(self, _vehicle, _name, msg) -> None:
        with self.cond:
            self.ms = max(self.ms, msg.time_boot_ms)
            self.cond.notify_all()

    @property
    def now(self) -> float:
        return self.ms / 1000.0

    def run(self, name: str, seconds: float, done=lambda: False, each_second=None) -> Phase:
        """Wait until ``done()`` or ``seconds`` of vehicle time passed (calling ``each_second`` every vehicle
        second); the vehicle and wall time it took."""
        w0, t0 = time.monotonic(), self.now
        next_call = t0
        with self.cond:
            while self.now < t0 + seconds and not done():
                if each_second is not None and self.now >= next_call:
                    each_second()
                    next_call = self.now + 1.0
                if time.monotonic() - w0 > WALL_WATCHDOG:
                    raise RuntimeError(f"{name}: vehicle time stuck at {self.now:.1f} s "
                                       f"after {WALL_WATCHDOG:.0f} wall s")
                self.cond.wait(0.5)
        return Phase(name, self.now - t0, time.monotonic() - w0)


def arm_in(vehicle: dronekit.Vehicle, clock: VehicleClock, mode: str, kind: str) -> None:
    for name, value in BENCH_PARAMETERS[kind].items():
        vehicle.parameters[name] = value
    vehicle.mode = VehicleMode(mode)
    clock.run(mode, COMMAND_TIMEOUT, done=lambda: vehicle.mode.name == mode)
    vehicle.armed = True
    clock.run("arm", COMMAND_TIMEOUT, done=lambda: vehicle.armed)
    if not vehicle.armed:
        raise RuntimeError(f"did not arm within {COMMAND_TIMEOUT:.0f} vehicle s (mode {vehicle.mode.name})")


def climb(vehicle: dronekit.Vehicle, clock: VehicleClock, altitude: float, margin: float) -> Phase:
    height = lambda: vehicle.location.global_relative_frame.alt or 0.0  # noqa: E731
    phase = clock.run("takeoff", COMMAND_TIMEOUT, done=lambda: height() >= altitude - margin)
    if height() < altitude - 2 * margin:
        raise RuntimeError(f"take-off reached only {height():.1f} m in {COMMAND_TIMEOUT:.0f} vehicle s")
    return phase


def circle(vehicle: dronekit.Vehicle, clock: VehicleClock, seconds: float) -> Phase:
    """CIRCLE with the throttle stick centred by RC override, refreshed every vehicle second (the simulated
    transmitter holds it at the bottom)."""
    centre_throttle = lambda: vehicle.channels.overrides.__setitem__("3", 1500)  # noqa: E731
    centre_throttle()
    vehicle.mode = VehicleMode("CIRCLE")
    phase = clock.run("circle", seconds, each_second=centre_throttle)
    if vehicle.mode.name != "CIRCLE":
        raise RuntimeError(f"CIRCLE refused: mode is {vehicle.mode.name}")
    return phase


def fly_copter(vehicle: dronekit.Vehicle, clock: VehicleClock, seconds: float) -> list[Phase]:
    """Ground, then GUIDED take-off to 10 m, hover, and CIRCLE."""
    phases = [clock.run("ground", seconds)]
    arm_in(vehicle, clock, "GUIDED", "copter")
    vehicle.simple_takeoff(TAKEOFF_ALTITUDE)
    phases.append(climb(vehicle, clock, TAKEOFF_ALTITUDE, 0.5))
    phases.append(clock.run("hover", seconds))
    phases.append(circle(vehicle, clock, seconds))
    return phases


def fly_plane(vehicle: dronekit.Vehicle, clock: VehicleClock, seconds: float) -> list[Phase]:
    """Ground, then armed in MANUAL, a TAKEOFF-mode take-off to TKOFF_ALT, LOITER, and CIRCLE."""
    phases = [clock.run("ground", seconds)]
    arm_in(vehicle, clock, "MANUAL", "plane")
    vehicle.mode = VehicleMode("TAKEOFF")
    phases.append(climb(vehicle, clock, vehicle.parameters["TKOFF_ALT"], PLANE_TAKEOFF_MARGIN))
    vehicle.mode = VehicleMode("LOITER")
    phases.append(clock.run("loiter", seconds))
    phases.append(circle(vehicle, clock, seconds))
    return phases


FLIGHTS = {"copter": fly_copter, "plane": fly_plane}


def connect_client(client: str, connection: str) -> dronekit.Vehicle:
    """The ``client`` (:data:`CLIENTS`) connected to ``connection``, ready, streaming DroneKit's 4 Hz."""
    if client == "uast":
        vehicle = connect(connection, timeout=CONNECT_TIMEOUT, rate=STREAM_RATE)
        # back to what DroneKit's connect asked for: every stream at 4 Hz, HEARTBEAT at its default rate (interval
        # 0: 1 Hz), where connect's request_telemetry asked for 10 Hz
        vehicle._master.mav.request_data_stream_send(0, 0, mavutil.mavlink.MAV_DATA_STREAM_ALL, STREAM_RATE, 1)
        vehicle.command_long(mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavutil.mavlink.MAVLINK_MSG_ID_HEARTBEAT, 0)
        return vehicle
    vehicle = dronekit.connect(connection, wait_ready=False, heartbeat_timeout=60, rate=STREAM_RATE)
    try:
        # before the parameters and streams flood in: a vehicle running flat out otherwise runs far ahead
        keep_up_with_free_running(vehicle._handler.master)
        vehicle.wait_ready(True, timeout=CONNECT_TIMEOUT)
    except BaseException:
        vehicle.close()
        raise
    return vehicle


def measure(label: str, start, stop, connection: str, seconds: float, kind: str, pid, client: str,
            cpus: int | None = None) -> dict[str, float]:
    """Launch (``start``), connect the ``client``, wait armable, fly; figures of one configuration. ``pid()``:
    the vehicle's process id once started; ``cpus``: the CPUs this process and the vehicle are pinned to, for
    ``cpu_bound_rtf``."""
    w0 = time.monotonic()
    start()
    try:
        launched = time.monotonic() - w0
        vehicle = connect_client(client, connection)
        try:
            clock = VehicleClock(vehicle)
            armable = clock.run("armable", 300.0, done=lambda: vehicle.is_armable)
            if not vehicle.is_armable:
                raise RuntimeError(f"{label}: not armable after {armable.vehicle_s:.0f} vehicle s")
            figures = {"launch_s": launched, "launch_to_armable_s": time.monotonic() - w0,
                       "armable_at_vehicle_s": clock.now}
            process, client = psutil.Process(pid()), psutil.Process()
            cpu0, client0, t0 = sum(process.cpu_times()[:2]), sum(client.cpu_times()[:2]), clock.now
            phases = FLIGHTS[kind](vehicle, clock, seconds)
            vehicle_s = clock.now - t0
            vehicle_cpu = max(sum(process.cpu_times()[:2]) - cpu0, 1e-9)
            client_cpu = max(sum(client.cpu_times()[:2]) - client0, 1e-9)
            figures["vehicle_s_per_cpu_s"] = vehicle_s / vehicle_cpu
            if cpus is not None:
                figures["vehicle_cpu_us_per_vehicle_s"] = 1e6 * vehicle_cpu / vehicle_s
                figures["client_cpu_us_per_vehicle_s"] = 1e6 * client_cpu / vehicle_s
                figures["cpu_bound_rtf"] = vehicle_s / max((vehicle_cpu + client_cpu) / cpus, vehicle_cpu,
                                                           client_cpu)
        finally:
            vehicle.close()
    finally:
        stop()
    for p in phases:
        figures[f"{p.name}_rtf"] = p.realtime_factor
    flying = phases[1:]
    figures["flying_rtf"] = sum(p.vehicle_s for p in flying) / sum(p.wall_s for p in flying)
    return figures


def report(label: str, figures: dict[str, float]) -> None:
    print(f"{label}: " + " ".join(f"{k}={v:.1f}" for k, v in figures.items()), flush=True)


@contextlib.contextmanager
def pinned(cpus: int | None):
    """This process (and the processes and threads it starts meanwhile) on the first ``cpus`` CPUs it may run on;
    None leaves it as it is."""
    if cpus is None:
        yield
        return
    allowed = os.sched_getaffinity(0)
    if cpus > len(allowed):
        raise SystemExit(f"--cpus {cpus}: this process may run on {len(allowed)} CPUs only ({sorted(allowed)})")
    os.sched_setaffinity(0, sorted(allowed)[:cpus])
    try:
        yield
    finally:
        os.sched_setaffinity(0, allowed)


def free(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def free_embedded_instance() -> int:
    for instance in range(8, 200):
        if free(5760 + 10 * instance):
            return instance
    raise RuntimeError("no free simulator port")


def free_sitl_instance() -> int | None:
    for instance in SITL_INSTANCES:
        if free(5760 + 10 * instance) and free(5762 + 10 * instance):
            return instance
    return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--speedup", type=float, nargs="+", default=[20.0, 0.0], help="0 = as fast as possible")
    ap.add_argument("--seconds", type=float, default=60.0, help="vehicle seconds of the ground, hover and circle phases")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--vehicle", choices=sorted(FLIGHTS), default="copter")
    ap.add_argument("--cpus", metavar="N[,N...]",
                    help="the embedded simulator and this client pinned to N CPUs, once per N given (1,2: one core, "
                         "both cores)")
    ap.add_argument("--client", default=",".join(CLIENTS), metavar="NAME[,NAME...]",
                    help=f"the clients measured, one figure set each, in this order ({', '.join(CLIENTS)}: the "
                         "pipeline's uav_commands.connect, a plain dronekit.connect)")
    ap.add_argument("--repeat", type=int, default=1, help="rounds of the clients, alternately")
    args = ap.parse_args()
    cpu_counts = [int(n) for n in args.cpus.split(",")] if args.cpus else [None]
    clients = args.client.split(",")
    if not clients or any(c not in CLIENTS for c in clients):
        ap.error(f"--client {args.client}: choose among {', '.join(CLIENTS)}")
    reported = "uast" if "uast" in clients else clients[0]
    kind = args.vehicle
    sitl_variable, sitl_model = SITL_ENVIRONMENT[kind]
    sitl = os.environ.get(sitl_variable)
    flight = (f"take-off {TAKEOFF_ALTITUDE:g} m, hover {args.seconds:g} s" if kind == "copter" else
              f"take-off to TKOFF_ALT, loiter {args.seconds:g} s")
    phases = (f"ground {args.seconds:g} s, {flight}, circle {args.seconds:g} s; "
              f"{' '.join(f'{k}={v}' for k, v in BENCH_PARAMETERS[kind].items())}")
    flying_rtf: dict[float, float] = {}
    for speedup in args.speedup:
        for cpus, _, client in itertools.product(cpu_counts, range(args.repeat), clients):
            instance = free_embedded_instance()
            sim = EmbeddedVehicle(instance=instance, speedup=speedup, seed=args.seed, home=DEFAULT_HOME,
                                  lockstep=False, vehicle=kind)
            on = "" if cpus is None else f" cpus={cpus}"
            print(f"config: vehicle=uav-sim --vehicle {kind} instance={instance} speedup={speedup:g} lockstep=off "
                  f"seed={args.seed} client={client} rate={STREAM_RATE}Hz{on} phases=[{phases}]", flush=True)
            with pinned(cpus):
                figures = measure("uav-sim", sim.start, sim.stop, sim.connection_string, args.seconds, kind,
                                  lambda: sim.process.pid, client, cpus)
            report(f"uav-sim speedup={speedup:g}{on} client={client}", figures)
            if cpus is not None:
                print(f"cpus={cpus} client={client}: realtime_factor={figures['flying_rtf']:.1f} (flying, wall) "
                      f"cpu_bound_rtf={figures['cpu_bound_rtf']:.1f} (CPU) speedup={speedup:g} "
                      f"load_average={os.getloadavg()[0]:.1f}", flush=True)
            if client == reported:
                flying_rtf[speedup] = figures["flying_rtf"]
        if not sitl:
            print(f"config: vehicle=ardupilot-sitl skipped ({sitl_variable} not set)", flush=True)
            continue
        sitl_instance = free_sitl_instance()
        sitl_speedup = speedup or SITL_FLAT_OUT
        if sitl_instance is None:
            print(f"config: vehicle=ardupilot-sitl skipped (instances {SITL_INSTANCES} all in use)", flush=True)
            continue
        vehicle = SitlVehicle(binary=sitl, instance=sitl_instance, speedup=sitl_speedup, home=DEFAULT_HOME,
                              model=sitl_model)
        for client in clients:
            print(f"config: vehicle=ardupilot-sitl binary={sitl} instance={sitl_instance} speedup={sitl_speedup:g} "
                  f"model={sitl_model} client={client} rate={STREAM_RATE}Hz phases=[{phases}]", flush=True)
            report(f"ardupilot-sitl speedup={sitl_speedup:g} client={client}",
                   measure("ardupilot-sitl", vehicle.start, vehicle.stop, vehicle.connection_string, args.seconds,
                           kind, lambda: vehicle.process.pid, client))
    print("load_average=" + "/".join(f"{x:.1f}" for x in os.getloadavg()) + " (the machine's, as it ended)")
    print(f"realtime_factor={flying_rtf.get(0.0, flying_rtf[args.speedup[-1]]):.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
