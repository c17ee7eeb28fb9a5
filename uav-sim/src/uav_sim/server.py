"""The MAVLink side of the simulator: links (TCP clients, UDP peers), streams, message handling, time keeping.

One thread runs everything: physics steps, stream emission and message handling interleave on vehicle time,
so that the same seed and the same command sequence give the same flight in lockstep (docs/INTERFACES.md).
"""
from __future__ import annotations

import array
import fcntl
import logging
import math
import random
import selectors
import socket
import struct
import termios
import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from uav_sim.params import UnknownParameter
from uav_sim.vehicles import DEFAULT_VEHICLE, fault_param, vehicle_class
from uav_sim.vehicles.base import FORCE_ARM_MAGIC, FORCE_DISARM_MAGIC, SEVERITY_INFO, SEVERITY_WARNING
from uav_sim.world import DT, GRAVITY, Home

log = logging.getLogger("uav_sim")

LOOPBACK = "127.0.0.1"
TCP_BASE_PORT = 5760
PORTS_PER_INSTANCE = 10
HEARTBEAT_PERIOD = 1.0  # s (vehicle time while running, wall time while paused)
FREE_RUN_CHUNK = 10  # physics steps between socket polls when running as fast as possible
# physics steps between socket polls while a lockstep grant runs as fast as possible: what clients send during a
# grant waits for its end anyway, so a short grant runs in one go and its telemetry leaves in one send
GRANT_CHUNK = 200
MAX_BACKLOG = 4 * 1024 * 1024  # bytes queued for a client that does not read, before it is dropped
CLIENT_BEHIND = 4096
"""Bytes a TCP client may leave unread (sent, not acknowledged by its side) before a simulator running as fast as it
can waits for it: ArduPilot SITL's own test of its TCP out-queue (SITL_State::wait_clock), with four times its 1 KB.
Without it the vehicle ran hundreds of vehicle seconds ahead of a client that decodes more slowly (the kernel's send
queue grows to megabytes), which then acts on, and waits for, a past the vehicle left long ago. At 1 KB, two or
three writes the client has not yet acknowledged (its ACKs may be delayed) already stopped the vehicle while the
client had little left to decode: measured alternately, bench/sim_speed.py --cpus 1,2 --client uast, seeds 1-3,
flying 225-296 -> 243-312x on one core and 282-410 -> 428-665x on two (docs/PERFORMANCE.md, "The targets, end of
the fifth session"). 4 KB is about 1.7 vehicle s of DroneKit's 4 Hz streams, 0.7 s of the pipeline's 10 Hz."""
CLIENT_WAIT = 0.0005  # wall s between looks at a client that is behind (ArduPilot SITL sleeps 1 ms)
RTF_LOG_PERIOD = 10.0  # wall seconds between real-time-factor log lines
MAV_CMD_USER_1 = 31010
GRANT_ACKS_REFUSALS_ONLY = 1
"""``param2`` of a lockstep grant asking for a COMMAND_ACK only if the grant is refused: its closing SYSTEM_TIME
says it ran, and an ACK per grant would be a quarter of the messages of a lockstep episode."""
GRANT_MARKS_PARAM = 2
"""Index of the grant's ``param3``: vehicle seconds (> 0) at whose every multiple within the grant the simulator
also sends a SYSTEM_TIME, after every message of that instant, as if the grant were that many grants of it sent
together: a client that only reads between them needs one grant instead of several."""
GCS_SYSID = 255  # ArduPilot's SYSID_MYGCS: the ground station whose HEARTBEATs the GCS failsafe watches

S = mavlink
STREAM_GROUPS = {
    S.MAV_DATA_STREAM_RAW_SENSORS: ("SCALED_IMU", "SCALED_PRESSURE"),
    S.MAV_DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS", "GPS_RAW_INT"),
    S.MAV_DATA_STREAM_RC_CHANNELS: ("RC_CHANNELS", "SERVO_OUTPUT_RAW"),
    S.MAV_DATA_STREAM_POSITION: ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"),
    S.MAV_DATA_STREAM_EXTRA1: ("ATTITUDE",),
    S.MAV_DATA_STREAM_EXTRA2: ("VFR_HUD",),
    S.MAV_DATA_STREAM_EXTRA3: ("SYSTEM_TIME", "RANGEFINDER", "DISTANCE_SENSOR", "BATTERY_STATUS",
                               "EKF_STATUS_REPORT"),
}
STREAMABLE = {name for names in STREAM_GROUPS.values() for name in names} | {"HOME_POSITION", "GPS_GLOBAL_ORIGIN",
                                                                               "HEARTBEAT",
                                                                               "AUTOPILOT_VERSION"}
MSG_IDS = {name: getattr(S, f"MAVLINK_MSG_ID_{name}") for name in STREAMABLE}
MSG_NAMES = {v: k for k, v in MSG_IDS.items()}
# ArduPilot's capabilities less the ones not simulated: FTP, terrain, flight termination, compass
# calibration, fence and rally missions
CAPABILITIES = (S.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | S.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | S.MAV_PROTOCOL_CAPABILITY_MISSION_INT | S.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | S.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | S.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                | S.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET | S.MAV_PROTOCOL_CAPABILITY_MAVLINK2)
RANGEFINDER_READING = "rangefinder reading"  # its key among the messages built at an instant
EARTH_MAG = (0.22, 0.05, -0.45)  # gauss, NED field near the default home
ACCEPTED, FAILED, DENIED = S.MAV_RESULT_ACCEPTED, S.MAV_RESULT_FAILED, S.MAV_RESULT_DENIED
UNSUPPORTED, TEMP_REJECTED = S.MAV_RESULT_UNSUPPORTED, S.MAV_RESULT_TEMPORARILY_REJECTED


class Link:
    """One client: a TCP connection or a UDP peer, with its own parser, sequence numbers and stream rates."""

    def __init__(self, server: "Simulator", name: str, sock: socket.socket, udp_peer=None) -> None:
        self.name = name
        self.sock = sock
        self.udp_peer = udp_peer
        self.mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.mav.robust_parsing = True
        self.mavlink1 = False
        self.seen_v2 = False
        self.out = bytearray()
        self._queued = array.array("i", [0])  # SIOCOUTQ's answer (unread)
        self.intervals: dict[str, float] = {}  # message name -> s, from REQUEST_DATA_STREAM/SET_MESSAGE_INTERVAL
        self.next_due: dict[str, float] = {}
        self.next_any = math.inf
        self.closed = False

    def set_interval(self, name: str, interval: float, now: float) -> None:
        """Stream ``name`` every ``interval`` s (none for 0). A new stream falls due at once (with the next step);
        one already streamed falls due ``interval`` after ``now``: a client that changes its interval or phase
        while paused gets no message of the next step, which it did not ask for and already has the instant of."""
        if interval > 0:
            self.next_due[name] = now + interval if name in self.intervals else now
            self.intervals[name] = interval
        else:
            self.intervals.pop(name, None)
            self.next_due.pop(name, None)
        self.next_any = min(self.next_due.values(), default=math.inf)

    def parse(self, data: bytes) -> list:
        """Messages in data; bad frames are skipped. The link answers in MAVLink 1 while the client only
        speaks MAVLink 1, as ArduPilot does."""
        try:
            msgs = self.mav.parse_buffer(data) or []
        except mavlink.MAVError as e:
            log.debug("%s: bad frame: %s", self.name, e)
            return []
        good = [m for m in msgs if m.get_type() != "BAD_DATA"]
        if good and not self.seen_v2:
            if any(m.get_msgbuf()[0] == mavlink.PROTOCOL_MARKER_V2 for m in good):
                self.seen_v2 = True
                self.mavlink1 = False
            else:
                self.mavlink1 = True
        return good

    def send(self, msg) -> None:
        if self.closed or msg is None:  # None: a message this vehicle does not have (no rangefinder)
            return
        self.out += msg.pack(self.mav, force_mavlink1=self.mavlink1)

    def unread(self) -> int:
        """Bytes sent to this TCP client that it has not acknowledged: what waits here and what the kernel holds
        unacknowledged (SIOCOUTQ, the ioctl ArduPilot SITL reads). 0 for a UDP peer, which has no flow control."""
        if self.udp_peer is not None or self.closed:
            return 0
        fcntl.ioctl(self.sock.fileno(), termios.TIOCOUTQ, self._queued, True)
        return len(self.out) + self._queued[0]

    def flush(self) -> None:
        if not self.out or self.closed:
            return
        try:
            if self.udp_peer is not None:
                self.sock.sendto(bytes(self.out), self.udp_peer)
                self.out.clear()
                return
            n = self.sock.send(self.out)
            del self.out[:n]
        except BlockingIOError:
            pass
        except OSError:
            self.closed = True
        if len(self.out) > MAX_BACKLOG:
            log.warning("%s: client does not read; dropping it", self.name)
            self.closed = True


class Simulator:
    def __init__(self, home: Home, instance: int = 0, speedup: float = 1.0, seed: int = 0,
                 faults: tuple[str, ...] = (), lockstep: bool = False, udp_port: int | None = None,
                 vehicle: str = DEFAULT_VEHICLE) -> None:
        cls = vehicle_class(vehicle)
        self.params = cls.default_params()
        self.params.set("SIM_SEED", seed)
        self.params.set("SIM_SPEEDUP", speedup)
        self.params.set("SIM_LOCKSTEP", 1 if lockstep else 0)
        for f in faults:
            self.params.set(fault_param(f, vehicle), 1)
        self.vehicle = cls(home, self.params)
        self.port = TCP_BASE_PORT + PORTS_PER_INSTANCE * instance
        self.udp_port = udp_port
        self.sel = selectors.DefaultSelector()
        self.links: list[Link] = []
        self.udp_links: dict[tuple, Link] = {}
        self.listener: socket.socket | None = None
        self.udp_sock: socket.socket | None = None
        self.grant_until: float | None = None  # lockstep: vehicle time the current grant runs to
        self.grant_mark: float | None = None  # vehicle time of the current grant's next SYSTEM_TIME before its end
        self.grant_mark_every = 0.0
        self.deferred: list[tuple[Link, object]] = []
        self.next_heartbeat = 0.0
        self.wall_heartbeat = 0.0
        self.anchor_wall = time.monotonic()
        self.anchor_t = 0.0
        self.rtf_wall = time.monotonic()
        self.rtf_t = 0.0
        self.realtime_factor = 0.0
        self.upload: tuple[Link, int, list] | None = None
        self.stopped = False
        self._cache_t = -1.0
        self._cache: dict[str, object] = {}
        self._builders = {name: getattr(self, "_" + name.lower()) for name in STREAMABLE}
        self.noise_seed = int(self.params["SIM_SEED"])  # as of the last boot, as the vehicle's own RNG takes it
        self._noise_rng = random.Random()
        # HEARTBEAT's fields (vehicle.heartbeat()) as of the newest physics step: the wall-time keepalive while
        # paused sends them, so that a command acted on at the paused time shows in telemetry only from the next
        # step, however long the pause lasts in wall time (otherwise when a client learns e.g. "armed" would
        # depend on wall time). The fields, not the message: they are taken after every run of steps, and the
        # message is built only where a keepalive is sent.
        self.paused_heartbeat = self.vehicle.heartbeat()

    # -- sockets -----------------------------------------------------------------------------------------
    def open(self) -> str:
        ls = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        ls.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        ls.bind((LOOPBACK, self.port))
        ls.listen(8)
        ls.setblocking(False)
        self.listener = ls
        self.sel.register(ls, selectors.EVENT_READ, "accept")
        where = f"tcp:{LOOPBACK}:{self.port}"
        if self.udp_port is not None:
            us = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            us.bind((LOOPBACK, self.udp_port))
            us.setblocking(False)
            self.udp_sock = us
            self.sel.register(us, selectors.EVENT_READ, "udp")
            where += f" udp:{LOOPBACK}:{self.udp_port}"
        return where

    def close(self) -> None:
        for link in self.links:
            self._drop(link)
        for s in (self.listener, self.udp_sock):
            if s is not None:
                self.sel.unregister(s)
                s.close()
        self.sel.close()

    def _drop(self, link: Link) -> None:
        link.closed = True
        if link in self.links:
            self.links.remove(link)
        if link.udp_peer is None:
            try:
                self.sel.unregister(link.sock)
            except (KeyError, ValueError):
                pass
            link.sock.close()
        else:
            self.udp_links.pop(link.udp_peer, None)
        log.info("%s: disconnected", link.name)

    def poll(self, timeout: float) -> None:
        """Accept, read and handle (or, while a lockstep grant runs, queue) what clients sent."""
        for key, _ in self.sel.select(timeout):
            if key.data == "accept":
                try:
                    sock, addr = self.listener.accept()
                except OSError:
                    continue
                sock.setblocking(False)
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                link = Link(self, f"tcp {addr[0]}:{addr[1]}", sock)
                self.links.append(link)
                self.sel.register(sock, selectors.EVENT_READ, link)
                log.info("%s: connected", link.name)
                self._send_heartbeat(link)
            elif key.data == "udp":
                try:
                    data, peer = self.udp_sock.recvfrom(65536)
                except OSError:
                    continue
                link = self.udp_links.get(peer)
                if link is None:
                    link = Link(self, f"udp {peer[0]}:{peer[1]}", self.udp_sock, udp_peer=peer)
                    self.udp_links[peer] = link
                    self.links.append(link)
                self._receive(link, data)
            else:
                link = key.data
                try:
                    data = link.sock.recv(65536)
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:
                    data = b""
                if not data:
                    self._drop(link)
                    continue
                self._receive(link, data)
        if not self._grant_ends_within_chunk():
            self._flush()

    def _grant_ends_within_chunk(self) -> bool:
        """A flat-out lockstep grant that ends within one chunk of steps: what it sends (its ACK first) leaves
        in one write at its end, a few physics steps later, so that the client wakes once per grant."""
        return (self.grant_until is not None and self.params["SIM_SPEEDUP"] <= 0
                and self.grant_until - self.vehicle.t <= GRANT_CHUNK * DT)

    def _receive(self, link: Link, data: bytes) -> None:
        for msg in link.parse(data):
            if self.grant_until is not None:
                self.deferred.append((link, msg))
            else:
                self._handle_safely(link, msg)

    def _handle_safely(self, link: Link, msg) -> None:
        try:
            self.handle(link, msg)
        except Exception:  # a bad message must never stop the vehicle
            log.exception("%s: error handling %s", link.name, msg.get_type())

    def _flush(self) -> None:
        for link in list(self.links):
            link.flush()
            if link.closed:
                self._drop(link)

    def broadcast(self, msg) -> None:
        for link in self.links:
            link.send(msg)

    # -- time ------------------------------------------------------------------------------------------
    @property
    def lockstep(self) -> bool:
        return self.params["SIM_LOCKSTEP"] >= 0.5

    def serve_forever(self) -> None:
        while not self.stopped:
            self.run_once()

    def run_once(self) -> None:
        c = self.vehicle
        speedup = self.params["SIM_SPEEDUP"]
        if self.lockstep and self.grant_until is None:
            now = time.monotonic()
            if now >= self.wall_heartbeat:
                self.wall_heartbeat = now + HEARTBEAT_PERIOD
                keepalive = self._heartbeat_of(self.paused_heartbeat)
                for link in self.links:
                    link.send(keepalive)
            self.poll(max(0.0, self.wall_heartbeat - now))
            self.anchor_wall, self.anchor_t = time.monotonic(), c.t
            return
        if speedup > 0:
            now = time.monotonic()
            target = self.anchor_t + (now - self.anchor_wall) * speedup
            if target - c.t > 0.5:  # cannot keep up: do not try to catch up in a burst
                self.anchor_wall, self.anchor_t = now, c.t
                target = c.t + FREE_RUN_CHUNK * DT
            steps = min(int((target - c.t) / DT), 200)
            if steps <= 0:
                self.poll((c.t + DT - target) / speedup)
                return
        elif self.grant_until is None:
            if any(link.unread() >= CLIENT_BEHIND for link in self.links):
                self.poll(CLIENT_WAIT)  # as fast as it can is as fast as its clients read
                return
            steps = FREE_RUN_CHUNK
        else:
            steps = GRANT_CHUNK
        if self.grant_until is not None:
            steps = min(steps, max(0, round((self.grant_until - c.t) / DT)))
            if self.grant_mark is not None:
                steps = min(steps, max(0, round((self.grant_mark - c.t) / DT)))
        due = self._next_due()
        for _ in range(steps):
            c.step()
            # what falls due within half a step of now is due now: sums of intervals drift from steps * DT by a
            # few ulps, which would otherwise send a message one step after the paused time a client samples at
            due_by = c.t + DT / 2
            # most steps send nothing: tested here, as calling _after_step to find that out cost about a tenth of
            # a free-running step's CPU
            if due_by >= due or c.texts:
                due = self._after_step(due_by)
        self.paused_heartbeat = c.heartbeat()
        if self.grant_until is not None and c.t >= self.grant_until - DT / 2:
            self._end_grant()
        elif self.grant_mark is not None and c.t >= self.grant_mark - DT / 2:
            self.broadcast(self._system_time())
            self._set_grant_mark(self.grant_mark + self.grant_mark_every)
        self.poll(0.0)
        self._track_rtf()

    def _set_grant_mark(self, at: float) -> None:
        """The current grant's next SYSTEM_TIME before its end at vehicle time ``at``, if it is before the end."""
        self.grant_mark = at if self.grant_until is not None and at < self.grant_until - DT / 2 else None

    def _end_grant(self) -> None:
        """Close the grant with SYSTEM_TIME, then take what came during it at this instant, as if paused here, up
        to the next grant among it: a client that sent several grants at once (pipelined, each after what it
        wanted taken before it) gets them back to back, and what followed the next grant waits for that grant's
        end. What they produced leaves in one write once the last of them ended (paused): one wake-up of the
        client per round trip instead of one per grant, which cost both sides more CPU than decoding one grant
        while the next runs saved."""
        self.grant_until = self.grant_mark = None
        self.broadcast(self._system_time())
        deferred, self.deferred = self.deferred, []
        for i, (link, m) in enumerate(deferred):
            if self.grant_until is not None:
                self.deferred = deferred[i:]
                return
            if not link.closed:
                self._handle_safely(link, m)
        if self.grant_until is None:
            self.wall_heartbeat = time.monotonic() + HEARTBEAT_PERIOD
            self._flush()

    def _track_rtf(self) -> None:
        now = time.monotonic()
        if now - self.rtf_wall >= RTF_LOG_PERIOD:
            self.realtime_factor = (self.vehicle.t - self.rtf_t) / (now - self.rtf_wall)
            log.info("realtime factor %.1f (vehicle time %.1f s)", self.realtime_factor, self.vehicle.t)
            self.rtf_wall, self.rtf_t = now, self.vehicle.t

    def _after_step(self, due_by: float) -> float:
        """Send what the step queued (the vehicle's texts) and what falls due by vehicle time ``due_by``; return
        when something next falls due (``_next_due``)."""
        c = self.vehicle
        t = c.t
        if c.texts:
            for severity, text in c.texts:
                self.broadcast(mavlink.MAVLink_statustext_message(severity, text.encode()[:50]))
            c.texts.clear()
        if due_by >= self.next_heartbeat:
            self.next_heartbeat = t + HEARTBEAT_PERIOD
            for link in self.links:
                if "HEARTBEAT" not in link.intervals:  # a HEARTBEAT stream replaces the 1 Hz one, as in ArduPilot
                    self._send_heartbeat(link)
        if c.position_ok and not c.home_sent:
            c.home_sent = True
            # unrequested, as ArduPilot sends both when the EKF origin is set
            self.broadcast(self._gps_global_origin())
            self.broadcast(self._home_position())
        for link in self.links:
            if due_by >= link.next_any:
                self._emit_streams(link, t, due_by)
        return self._next_due()

    def _next_due(self) -> float:
        """The vehicle time from which ``_after_step`` has something to send but the texts a step may queue: the
        next HEARTBEAT or stream message, or at once while home is not sent (it is once the position is)."""
        if not self.vehicle.home_sent:
            return -math.inf
        due = self.next_heartbeat
        for link in self.links:
            if link.next_any < due:
                due = link.next_any
        return due

    def _emit_streams(self, link: Link, t: float, due_by: float) -> None:
        due = link.next_due
        for name, interval in link.intervals.items():
            if due_by >= due[name]:
                link.send(self.build(name))
                nxt = due[name] + interval
                due[name] = nxt if nxt > due_by else t + interval
        link.next_any = min(due.values(), default=math.inf)

    def reboot(self) -> None:
        self.vehicle.reboot()
        self.noise_seed = int(self.params["SIM_SEED"])
        self._cache_t = -1.0  # a reboot at 0 s must not reuse what the previous boot built at 0 s
        self.paused_heartbeat = self.vehicle.heartbeat()
        self.next_heartbeat = 0.0
        self.grant_until = self.grant_mark = None
        for link in self.links:
            for name in link.next_due:
                link.next_due[name] = 0.0
            link.next_any = 0.0
        self.anchor_wall, self.anchor_t = time.monotonic(), 0.0

    # -- messages out ----------------------------------------------------------------------------------
    def _instant_cache(self) -> dict:
        """What was built at this vehicle instant, for every link (messages by name, the rangefinder reading)."""
        if self._cache_t != self.vehicle.t:
            self._cache_t = self.vehicle.t
            self._cache.clear()
        return self._cache

    def build(self, name: str):
        cache = self._instant_cache()
        msg = cache.get(name)
        if msg is None:
            msg = cache[name] = self._builders[name]()
        return msg

    def _noise(self, name: str):
        """``gauss`` of the sensor noise of message ``name`` at this physics step: a generator of its own,
        seeded from SIM_SEED, the message and the step. Drawn from the vehicle's RNG, which drives turbulence
        and gusts, the noise made the flight depend on which messages the clients asked for and how often; drawn
        in sequence from one generator per message, a message's noise would depend on how often it was built."""
        self._noise_rng.seed(struct.pack("<qHQ", self.noise_seed, MSG_IDS[name], self.vehicle.steps))
        return self._noise_rng.gauss

    def _rangefinder_reading(self) -> float | None:
        """The vehicle's rangefinder reading (m, None without one) at this instant, taken once for RANGEFINDER
        and DISTANCE_SENSOR."""
        cache = self._instant_cache()
        if RANGEFINDER_READING not in cache:
            cache[RANGEFINDER_READING] = self.vehicle.rangefinder()
        return cache[RANGEFINDER_READING]

    def _boot_ms(self) -> int:
        return int(round(self.vehicle.t * 1000.0))

    def _send_heartbeat(self, link: Link) -> None:
        link.send(self._heartbeat())

    def _heartbeat(self):
        return self._heartbeat_of(self.vehicle.heartbeat())

    def _heartbeat_of(self, fields: tuple[int, int, int]):
        """HEARTBEAT of the vehicle's base_mode, custom_mode and system_status (``vehicle.heartbeat()``)."""
        base, custom_mode, state = fields
        return mavlink.MAVLink_heartbeat_message(self.vehicle.MAV_TYPE, S.MAV_AUTOPILOT_ARDUPILOTMEGA, base,
                                                 custom_mode, state, 3)

    def _autopilot_version(self):
        major, minor, patch = self.vehicle.VERSION
        sw = (major << 24) | (minor << 16) | (patch << 8) | S.FIRMWARE_VERSION_TYPE_OFFICIAL
        return mavlink.MAVLink_autopilot_version_message(CAPABILITIES, sw, 0, 0, 0, b"\0" * 8, b"\0" * 8,
                                                         b"\0" * 8, 0, 0, 0, b"\0" * 18)

    def _system_time(self):
        unix_us = int((1_700_000_000.0 + self.vehicle.t) * 1e6)
        return mavlink.MAVLink_system_time_message(unix_us, self._boot_ms())

    def _sys_status(self):
        c = self.vehicle
        b = c.battery
        present = c.SENSORS
        healthy = present if c.position_ok else present & ~S.MAV_SYS_STATUS_SENSOR_GPS
        if not c.battery_monitored:  # BATT_MONITOR 0: no battery sensor, as ArduPilot reports it
            present &= ~S.MAV_SYS_STATUS_SENSOR_BATTERY
            return mavlink.MAVLink_sys_status_message(present, present, healthy & present, 200, 0, -1, -1,
                                                      0, 0, 0, 0, 0, 0)
        return mavlink.MAVLink_sys_status_message(present, present, healthy, 200, int(b.voltage * 1000),
                                                  int(b.current * 100), self._battery_level(), 0, 0, 0, 0, 0, 0)

    def _battery_level(self) -> int:
        c = self.vehicle
        cap = c.params["BATT_CAPACITY"]
        return int(max(0.0, min(100.0, 100.0 * (1.0 - c.battery.consumed_ah * 1000.0 / cap)))) if cap > 0 else -1

    def _battery_status(self):
        if not self.vehicle.battery_monitored:
            return None
        b = self.vehicle.battery
        cells = [65535] * 10
        for i in range(3):
            cells[i] = int(b.voltage / 3 * 1000)
        return mavlink.MAVLink_battery_status_message(0, S.MAV_BATTERY_FUNCTION_UNKNOWN, S.MAV_BATTERY_TYPE_LIPO,
                                                      32767, cells, int(b.current * 100),
                                                      int(b.consumed_ah * 1000), -1, self._battery_level())

    def _gps_raw_int(self):
        c = self.vehicle
        n, e, alt = c.est_pos()
        sigma = c.params["SIM_GPS_NOISE"]
        g = self._noise("GPS_RAW_INT")
        lat, lon = c.lat_lon(n + g(0.0, sigma), e + g(0.0, sigma))
        vn, ve = c.air.vn, c.air.ve
        fix = S.GPS_FIX_TYPE_3D_FIX if c.gps_fix else S.GPS_FIX_TYPE_NO_FIX
        cog = (math.degrees(math.atan2(ve, vn)) % 360.0) * 100 if math.hypot(vn, ve) > 0.2 else 0
        return mavlink.MAVLink_gps_raw_int_message(int(c.t * 1e6), fix, int(lat * 1e7), int(lon * 1e7),
                                                   int((c.home.alt + alt) * 1000), 121, 65535,
                                                   int(math.hypot(vn, ve) * 100), int(cog),
                                                   10 if c.gps_fix else 0)

    def _global_position_int(self):
        c = self.vehicle
        n, e, alt = c.est_pos()
        lat, lon = c.lat_lon(n, e)
        yaw = math.degrees(c.air.euler()[2]) % 360.0
        return mavlink.MAVLink_global_position_int_message(
            self._boot_ms(), int(lat * 1e7), int(lon * 1e7), int((c.home.alt + alt) * 1000), int(alt * 1000),
            int(c.air.vn * 100), int(c.air.ve * 100), int(c.air.vd * 100), int(yaw * 100))

    def _local_position_ned(self):
        c = self.vehicle
        n, e, alt = c.est_pos()
        return mavlink.MAVLink_local_position_ned_message(self._boot_ms(), n, e, -alt, c.air.vn, c.air.ve,
                                                          c.air.vd)

    def _attitude(self):
        a = self.vehicle.air
        roll, pitch, yaw = a.euler()
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        # ATTITUDE rates are Euler-angle rates, as ArduPilot's AHRS reports them
        tp = sp / cp if abs(cp) > 1e-6 else 0.0
        roll_rate = a.p + (a.q * sr + a.r * cr) * tp
        pitch_rate = a.q * cr - a.r * sr
        yaw_rate = (a.q * sr + a.r * cr) / cp if abs(cp) > 1e-6 else 0.0
        return mavlink.MAVLink_attitude_message(self._boot_ms(), roll, pitch, yaw, roll_rate, pitch_rate,
                                                yaw_rate)

    def _vfr_hud(self):
        c = self.vehicle
        a = c.air
        _, _, alt = c.est_pos()
        heading = int(round(math.degrees(a.euler()[2]))) % 360
        throttle = int(round(max(0.0, min(1.0, c.throttle_out if c.armed else 0.0)) * 100))
        return mavlink.MAVLink_vfr_hud_message(c.airspeed(), math.hypot(a.vn, a.ve), heading,
                                               throttle, c.home.alt + alt, -a.vd)

    def _rangefinder(self):
        c = self.vehicle
        d = self._rangefinder_reading()
        if d is None:
            return None
        return mavlink.MAVLink_rangefinder_message(d, d / c.params["RNGFND1_SCALING"])

    def _distance_sensor(self):
        c = self.vehicle
        d = self._rangefinder_reading()
        if d is None:
            return None
        p = c.params
        return mavlink.MAVLink_distance_sensor_message(
            self._boot_ms(), int(p["RNGFND1_MIN_CM"]), int(p["RNGFND1_MAX_CM"]), int(round(d * 100)),
            S.MAV_DISTANCE_SENSOR_LASER, 1, int(p["RNGFND1_ORIENT"]), 0)

    def _ekf_status_report(self):
        c = self.vehicle
        flags = (S.EKF_ATTITUDE | S.EKF_VELOCITY_HORIZ | S.EKF_VELOCITY_VERT | S.EKF_POS_VERT_ABS)
        if c.position_ok:
            flags |= (S.EKF_POS_HORIZ_REL | S.EKF_POS_HORIZ_ABS | S.EKF_PRED_POS_HORIZ_REL
                      | S.EKF_PRED_POS_HORIZ_ABS)
        else:
            flags |= S.EKF_CONST_POS_MODE
        glitch = min(1.0, abs(c.glitch_n) / 10.0)
        return mavlink.MAVLink_ekf_status_report_message(flags, 0.02, 0.05 + glitch, 0.02, 0.01, 0.0, 0.0)

    def _gps_global_origin(self):
        h = self.vehicle.home0
        return mavlink.MAVLink_gps_global_origin_message(int(h.lat * 1e7), int(h.lon * 1e7), int(h.alt * 1000),
                                                         int(self.vehicle.t * 1e6))

    def _home_position(self):
        c = self.vehicle
        h = c.home
        n, e, alt = c.est_pos()
        return mavlink.MAVLink_home_position_message(int(h.lat * 1e7), int(h.lon * 1e7), int(h.alt * 1000),
                                                     -n, -e, alt, [1.0, 0.0, 0.0, 0.0], 0, 0, 0)

    def _rc_channels(self):
        c = self.vehicle
        ch = [int(c.rc_in(i)) for i in range(1, 9)] + [0] * 10
        return mavlink.MAVLink_rc_channels_message(self._boot_ms(), 8, *ch, 255)

    def _servo_output_raw(self):
        c = self.vehicle
        return mavlink.MAVLink_servo_output_raw_message(int(c.t * 1e6) & 0xFFFFFFFF, 0, *c.servo_pwm())

    def _scaled_imu(self):
        c = self.vehicle
        a = c.air
        g = self._noise("SCALED_IMU")
        acc = [int((v / GRAVITY) * 1000 + g(0.0, 5.0)) for v in (a.fx, a.fy, a.fz)]
        gyr = [int(v * 1000 + g(0.0, 2.0)) for v in (a.p, a.q, a.r)]
        mag = [int(1000 * (a.r00 * EARTH_MAG[0] + a.r10 * EARTH_MAG[1] + a.r20 * EARTH_MAG[2])),
               int(1000 * (a.r01 * EARTH_MAG[0] + a.r11 * EARTH_MAG[1] + a.r21 * EARTH_MAG[2])),
               int(1000 * (a.r02 * EARTH_MAG[0] + a.r12 * EARTH_MAG[1] + a.r22 * EARTH_MAG[2]))]
        return mavlink.MAVLink_scaled_imu_message(self._boot_ms(), *acc, *gyr, *mag)

    def _scaled_pressure(self):
        c = self.vehicle
        alt_msl = c.home.alt - c.air.pd
        # ISA troposphere
        temp_k = 288.15 - 0.0065 * alt_msl
        press = 1013.25 * (temp_k / 288.15) ** 5.2559 + self._noise("SCALED_PRESSURE")(0.0, 0.01)
        return mavlink.MAVLink_scaled_pressure_message(self._boot_ms(), press, 0.0, int((temp_k - 273.15) * 100))

    # -- messages in -----------------------------------------------------------------------------------
    def _for_us(self, msg) -> bool:
        target = getattr(msg, "target_system", 0)
        return target in (0, int(self.params["SYSID_THISMAV"]))

    def handle(self, link: Link, msg) -> None:
        kind = msg.get_type()
        handler = getattr(self, "_on_" + kind.lower(), None)
        if handler is None or not self._for_us(msg):
            return
        handler(link, msg)

    def _ack(self, link: Link, msg, command: int, result: int) -> None:
        link.send(mavlink.MAVLink_command_ack_message(command, result, 0, 0, msg.get_srcSystem(),
                                                      msg.get_srcComponent()))

    def _on_heartbeat(self, link, msg) -> None:
        if msg.get_srcSystem() == GCS_SYSID:
            self.vehicle.gcs_heartbeat()

    def _on_param_request_list(self, link, msg) -> None:
        for i in range(len(self.params)):
            link.send(self._param_value(i))
        link.flush()

    def _param_value(self, i: int):
        d = self.params.defs[i]
        return mavlink.MAVLink_param_value_message(d.name.encode(), self.params[d.name], d.type,
                                                   len(self.params), i)

    def _on_param_request_read(self, link, msg) -> None:
        if msg.param_index >= 0:
            if msg.param_index < len(self.params):
                link.send(self._param_value(msg.param_index))
            return
        name = msg.param_id.rstrip("\0") if isinstance(msg.param_id, str) else msg.param_id.decode()
        if name in self.params.index:
            link.send(self._param_value(self.params.index[name]))

    def _on_param_set(self, link, msg) -> None:
        name = msg.param_id.rstrip("\0") if isinstance(msg.param_id, str) else msg.param_id.decode()
        was_lockstep = self.lockstep
        try:
            self.params.set(name, msg.param_value)
        except UnknownParameter:
            self.vehicle.say(SEVERITY_WARNING, f"Param write denied ({name})")
            return
        self.vehicle.on_params_changed()
        if name == "SIM_SPEEDUP":
            self.anchor_wall, self.anchor_t = time.monotonic(), self.vehicle.t
        if was_lockstep and not self.lockstep:
            self.grant_until = self.grant_mark = None
        self.broadcast(self._param_value(self.params.index[name]))

    def _on_request_data_stream(self, link, msg) -> None:
        groups = list(STREAM_GROUPS) if msg.req_stream_id == S.MAV_DATA_STREAM_ALL else [msg.req_stream_id]
        rate = msg.req_message_rate if msg.start_stop else 0
        for g in groups:
            for name in STREAM_GROUPS.get(g, ()):
                link.set_interval(name, 1.0 / rate if rate > 0 else 0.0, self.vehicle.t)

    def _on_command_long(self, link, msg) -> None:
        p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        result = self.command(link, msg.command, p, frame=None)
        if result is not None:
            self._ack(link, msg, msg.command, result)

    def _on_command_int(self, link, msg) -> None:
        p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z)
        result = self.command(link, msg.command, p, frame=msg.frame)
        if result is not None:
            self._ack(link, msg, msg.command, result)

    def command(self, link: Link, cmd: int, p: tuple, frame: int | None) -> int | None:
        """Execute a COMMAND_LONG/COMMAND_INT; the MAV_RESULT to ACK, or None when already acknowledged (or, for
        an accepted lockstep grant that asked for :data:`GRANT_ACKS_REFUSALS_ONLY`, not to be)."""
        c = self.vehicle
        if cmd == S.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] == 1:
                return ACCEPTED if c.arm(force=p[1] == FORCE_ARM_MAGIC) else FAILED
            if p[0] == 0:
                return ACCEPTED if c.disarm(force=p[1] == FORCE_DISARM_MAGIC) else FAILED
            return UNSUPPORTED
        if cmd == S.MAV_CMD_DO_SET_MODE:
            if not int(p[0]) & S.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                return UNSUPPORTED
            return ACCEPTED if c.set_mode(int(p[1])) else FAILED
        if cmd == S.MAV_CMD_DO_SET_HOME:
            if p[0] == 1:
                n, e, alt = c.est_pos()
                lat, lon = c.lat_lon(n, e)
                c.set_home(lat, lon, c.home.alt + alt)
            else:
                scale = 1e-7 if frame is not None else 1.0
                c.set_home(p[4] * scale, p[5] * scale, p[6])
            return ACCEPTED
        if cmd == S.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            return self._ack_then_send(link, cmd, self._autopilot_version())
        if cmd == S.MAV_CMD_REQUEST_MESSAGE:
            name = MSG_NAMES.get(int(p[0]))
            if name is None:
                return UNSUPPORTED
            return self._ack_then_send(link, cmd, self.build(name))
        if cmd == S.MAV_CMD_GET_HOME_POSITION:
            return self._ack_then_send(link, cmd, self._home_position())
        if cmd == S.MAV_CMD_SET_MESSAGE_INTERVAL:
            name = MSG_NAMES.get(int(p[0]))
            if name is None:
                return UNSUPPORTED
            link.set_interval(name, p[1] / 1e6 if p[1] > 0 else 0.0, c.t)
            return ACCEPTED
        if cmd == S.MAV_CMD_GET_MESSAGE_INTERVAL:
            name = MSG_NAMES.get(int(p[0]))
            if name is None:
                return UNSUPPORTED
            interval = link.intervals.get(name)
            link.send(mavlink.MAVLink_message_interval_message(int(p[0]), int(interval * 1e6) if interval else -1))
            return ACCEPTED
        if cmd == S.MAV_CMD_PREFLIGHT_CALIBRATION:
            return TEMP_REJECTED if c.armed else ACCEPTED
        if cmd == S.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN:
            if p[0] != 1:
                return UNSUPPORTED
            # ACK before the reboot, as ArduPilot does, so the client knows it was taken
            link.send(mavlink.MAVLink_command_ack_message(cmd, ACCEPTED, 0, 0, 0, 0))
            link.flush()
            self.reboot()
            return None
        if cmd == S.MAV_CMD_DO_SEND_BANNER:
            c.say(SEVERITY_INFO, "%s V%d.%d.%d (uav-sim)" % (c.FIRMWARE, *c.VERSION))
            c.say(SEVERITY_INFO, f"Frame: {c.FRAME}")
            return ACCEPTED
        if cmd == MAV_CMD_USER_1:
            if not self.lockstep or p[0] <= 0:
                return DENIED
            self.grant_until = c.t + round(p[0] / DT) * DT
            self.grant_mark_every = round(p[GRANT_MARKS_PARAM] / DT) * DT if p[GRANT_MARKS_PARAM] > 0 else 0.0
            self._set_grant_mark(c.t + self.grant_mark_every if self.grant_mark_every > 0 else math.inf)
            self.anchor_wall, self.anchor_t = time.monotonic(), c.t
            return None if p[1] == GRANT_ACKS_REFUSALS_ONLY else ACCEPTED
        result = c.command(cmd, p, frame)
        return UNSUPPORTED if result is None else result

    def _ack_then_send(self, link: Link, cmd: int, reply) -> None:
        """ArduPilot ACKs a message request at once and sends the message after it, from its stream queue."""
        link.send(mavlink.MAVLink_command_ack_message(cmd, ACCEPTED, 0, 0, 0, 0))
        link.send(reply)

    def _on_set_mode(self, link, msg) -> None:
        ok = msg.base_mode & S.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and self.vehicle.set_mode(msg.custom_mode)
        link.send(mavlink.MAVLink_command_ack_message(S.MAV_CMD_DO_SET_MODE, ACCEPTED if ok else FAILED, 0, 0,
                                                      msg.get_srcSystem(), msg.get_srcComponent()))

    def _on_rc_channels_override(self, link, msg) -> None:
        c = self.vehicle
        for i in range(8):
            v = getattr(msg, f"chan{i + 1}_raw")
            if v == 65535:
                continue
            c.rc_override[i] = v
            c.rc_override_t[i] = c.t

    def _on_set_position_target_local_ned(self, link, msg) -> None:
        c = self.vehicle
        mask = msg.type_mask
        yaw = None if mask & 1024 else msg.yaw
        yaw_rate = None if mask & 2048 else msg.yaw_rate
        n, e, alt = c.est_pos()
        body = msg.coordinate_frame in (S.MAV_FRAME_BODY_NED, S.MAV_FRAME_BODY_OFFSET_NED)
        heading = c.air.euler()[2]
        ch, sh = math.cos(heading), math.sin(heading)
        if mask & 7 != 7:
            x, y, z = msg.x, msg.y, msg.z
            if body:
                x, y = x * ch - y * sh, x * sh + y * ch
            if msg.coordinate_frame in (S.MAV_FRAME_LOCAL_OFFSET_NED, S.MAV_FRAME_BODY_NED,
                                        S.MAV_FRAME_BODY_OFFSET_NED):
                c.guided_position(n + x, e + y, alt - z, yaw)
            else:
                c.guided_position(x, y, -z, yaw)
        elif mask & 56 != 56:
            vx, vy = msg.vx, msg.vy
            if body:
                vx, vy = vx * ch - vy * sh, vx * sh + vy * ch
            c.guided_velocity(vx, vy, msg.vz, yaw, yaw_rate)

    def _on_set_position_target_global_int(self, link, msg) -> None:
        c = self.vehicle
        mask = msg.type_mask
        yaw = None if mask & 1024 else msg.yaw
        yaw_rate = None if mask & 2048 else msg.yaw_rate
        if mask & 7 != 7:
            n, e = c.ne_of(msg.lat_int * 1e-7, msg.lon_int * 1e-7)
            alt = msg.alt - c.home.alt if msg.coordinate_frame == S.MAV_FRAME_GLOBAL_INT else msg.alt
            c.guided_position(n, e, alt, yaw)
        elif mask & 56 != 56:
            c.guided_velocity(msg.vx, msg.vy, msg.vz, yaw, yaw_rate)

    def _on_set_attitude_target(self, link, msg) -> None:
        c = self.vehicle
        w, x, y, z = msg.q
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        if msg.type_mask & 128:
            roll, pitch, _ = c.air.euler()
            yaw = c.yaw_target + (0.0 if msg.type_mask & 4 else msg.body_yaw_rate * DT)
        thrust = 0.5 if msg.type_mask & 64 else msg.thrust
        c.guided_attitude(roll, pitch, yaw, thrust)

    def _on_mission_request_list(self, link, msg) -> None:
        if getattr(msg, "mission_type", 0) != S.MAV_MISSION_TYPE_MISSION:
            link.send(mavlink.MAVLink_mission_count_message(msg.get_srcSystem(), msg.get_srcComponent(), 0,
                                                            msg.mission_type))
            return
        link.send(mavlink.MAVLink_mission_count_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                                        1 + len(self.vehicle.mission), 0))

    def _mission_item(self, seq: int):
        h = self.vehicle.home
        if seq == 0:
            return (S.MAV_FRAME_GLOBAL, S.MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, 0.0, 0.0, h.lat, h.lon, h.alt)
        return self.vehicle.mission[seq - 1]

    def _on_mission_request_int(self, link, msg) -> None:
        if msg.seq > len(self.vehicle.mission):
            return
        frame, cmd, p1, p2, p3, p4, x, y, z = self._mission_item(msg.seq)
        link.send(mavlink.MAVLink_mission_item_int_message(
            msg.get_srcSystem(), msg.get_srcComponent(), msg.seq, frame, cmd, 0, 1, p1, p2, p3, p4,
            int(round(x * 1e7)), int(round(y * 1e7)), z, 0))

    def _on_mission_request(self, link, msg) -> None:
        if msg.seq > len(self.vehicle.mission):
            return
        frame, cmd, p1, p2, p3, p4, x, y, z = self._mission_item(msg.seq)
        link.send(mavlink.MAVLink_mission_item_message(msg.get_srcSystem(), msg.get_srcComponent(), msg.seq,
                                                       frame, cmd, 0, 1, p1, p2, p3, p4, x, y, z, 0))

    def _on_mission_count(self, link, msg) -> None:
        # ArduPilot asks for each item with MISSION_REQUEST (MissionItemProtocol::queued_request_send) and takes
        # MISSION_ITEM or MISSION_ITEM_INT in answer; DroneKit answers MISSION_REQUEST only
        if msg.count <= 1:
            self.vehicle.mission = []
            self._mission_ack(link, msg, S.MAV_MISSION_ACCEPTED)
            return
        self.upload = (link, msg.count, [])
        link.send(mavlink.MAVLink_mission_request_message(msg.get_srcSystem(), msg.get_srcComponent(), 0, 0))

    def _mission_ack(self, link, msg, result: int) -> None:
        link.send(mavlink.MAVLink_mission_ack_message(msg.get_srcSystem(), msg.get_srcComponent(), result, 0))

    def _on_mission_item_int(self, link, msg) -> None:
        self._mission_item_in(link, msg, msg.x * 1e-7, msg.y * 1e-7)

    def _on_mission_item(self, link, msg) -> None:
        self._mission_item_in(link, msg, msg.x, msg.y)

    def _mission_item_in(self, link, msg, lat: float, lon: float) -> None:
        c = self.vehicle
        if msg.current == 2:  # a GUIDED "go to" (DroneKit simple_goto)
            n, e = c.ne_of(lat, lon)
            alt = msg.z - c.home.alt if msg.frame in (S.MAV_FRAME_GLOBAL, S.MAV_FRAME_GLOBAL_INT) else msg.z
            ok = c.guided_position(n, e, alt)
            self._mission_ack(link, msg, S.MAV_MISSION_ACCEPTED if ok else S.MAV_MISSION_ERROR)
            return
        if self.upload is None or self.upload[0] is not link:
            return
        _, count, items = self.upload
        if msg.seq != len(items) + 1 and not (msg.seq == 0 and not items):
            return
        if msg.seq > 0:
            items.append((msg.frame, msg.command, msg.param1, msg.param2, msg.param3, msg.param4, lat, lon, msg.z))
        nxt = msg.seq + 1
        if nxt >= count:
            self.vehicle.mission = items
            self.upload = None
            self._mission_ack(link, msg, S.MAV_MISSION_ACCEPTED)
        else:
            link.send(mavlink.MAVLink_mission_request_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                                              nxt, 0))

    def _on_mission_clear_all(self, link, msg) -> None:
        self.vehicle.mission = []
        self._mission_ack(link, msg, S.MAV_MISSION_ACCEPTED)
