"""The watchdog-guarded DroneKit connection: :func:`connect` and :class:`UastVehicle`.

DroneKit's own ``connect`` waits for ever when the vehicle sends HEARTBEATs but never its parameters, so
:class:`UastVehicle` replaces ``Vehicle.initialize`` with a version whose every stage has a wall-time budget, and
adds what the command layer needs on top of DroneKit: vehicle time, COMMAND_ACKs, STATUSTEXTs, the newest
message of each type, and a link watchdog (the link closed by the vehicle, at once, or no HEARTBEAT for
:data:`LINK_TIMEOUT` wall seconds -> :class:`VehicleLost`).

Wall time appears here only as a link watchdog; everything that flies waits on vehicle time (:meth:`advance_to`).
"""

from __future__ import annotations

import collections
import contextlib
import logging
import math
import socket
import threading
import time
import weakref
from typing import Any, Callable, Iterator, Sequence

import dronekit
from pymavlink import mavutil

from uav_commands.errors import ConnectTimeout, VehicleLost

log = logging.getLogger(__name__)
mavlink = mavutil.mavlink
_connected: "weakref.WeakValueDictionary[str, UastVehicle]" = weakref.WeakValueDictionary()
"""The live connection of each connection string, so that a simulator's reset can use it."""
_free_running_links: "weakref.WeakSet[Any]" = weakref.WeakSet()
"""The TCP links of free-running vehicles (:func:`keep_up_with_free_running`), which :func:`_read_tcp_in_chunks`
reads :data:`FREE_RUN_RECV_CHUNK` at a time."""

LINK_TIMEOUT = 3.0
"""Wall seconds without a HEARTBEAT after which the link is declared lost (docs/INTERFACES.md)."""
ACK_TIMEOUT = 5.0
"""Wall seconds to wait for the COMMAND_ACK of one command before reporting ``NO_ACK``."""
ACKS_KEPT = 256
"""COMMAND_ACKs remembered for the commands in flight; with ``UastVehicle.ack_every_grant`` every lockstep grant is
acknowledged too (hundreds an episode), and only those that came after a command was sent are ever read."""
TIME_STALL_TIMEOUT = 15.0
"""Wall seconds vehicle time may stand still, while we wait on it, before the vehicle counts as lost."""
REBOOT_TIME_DROP = 1.0
"""A SYSTEM_TIME this many vehicle seconds behind the newest one means the vehicle rebooted by itself."""
REBOOT_RUN = 0.5
"""Vehicle seconds a lockstep simulator runs after a reboot in place, so that every stream has sent once."""
STREAM_INTERVAL_US = 100_000
"""Telemetry messages are requested every 0.1 vehicle seconds (the observer's period is a multiple of it)."""
TELEMETRY_MESSAGES = (
    "HEARTBEAT", "SYSTEM_TIME", "SYS_STATUS", "VFR_HUD", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED", "ATTITUDE",
    "SCALED_IMU", "SCALED_PRESSURE", "BATTERY_STATUS", "RANGEFINDER", "DISTANCE_SENSOR", "EKF_STATUS_REPORT", "GPS_RAW_INT",
)
SAMPLE_ONLY_MESSAGES = (
    "SYS_STATUS", "LOCAL_POSITION_NED", "SCALED_IMU", "SCALED_PRESSURE", "BATTERY_STATUS", "RANGEFINDER",
    "DISTANCE_SENSOR",
)
"""Telemetry read by a sample (:meth:`uav_commands.observer.StateObserver.sample`) and by nothing else: no verb's
completion check, no wait, not DroneKit's readiness. In lockstep it is streamed at the sample instants only
(:meth:`UastVehicle.stream_for_samples`); the rest of :data:`TELEMETRY_MESSAGES` every 0.1 s, for the checks."""
ARMABLE_MESSAGES = ("GPS_RAW_INT", "EKF_STATUS_REPORT")
"""Telemetry read only to know whether the vehicle may arm (DroneKit's ``gps_0`` and ``is_armable``: the GPS fix,
the EKF's position estimate): in lockstep streamed only inside :meth:`UastVehicle.armable_telemetry`."""
CHECK_MESSAGES = ("HEARTBEAT", "GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD")
"""The rest of :data:`TELEMETRY_MESSAGES` (but SYSTEM_TIME): read by the verbs, their waits and completion checks
every 0.1 s, and by the samples. In lockstep, during a window, those its pending completion check does not read
(``Completion.reads``), and all of them once it has nothing left to check, are streamed at the sample instants
only (:meth:`UastVehicle.stream_checks`)."""
SWITCH_MESSAGES = 4
"""Messages that streaming one of :data:`CHECK_MESSAGES` at the sample instants and back costs: a
SET_MESSAGE_INTERVAL each way, and its ACK."""
WAKING_MESSAGES = frozenset({"SYSTEM_TIME", "COMMAND_ACK", "HEARTBEAT", "PARAM_VALUE", "STATUSTEXT"})
"""Messages that wake a caller waiting on the link, besides any that moves vehicle time on: what the waits'
predicates read. Waking it on every message would hand the GIL back and forth ~15 times per lockstep grant;
the waits poll every 0.1 wall s as well, for whatever else they read."""
TCP_RECV_CHUNK = 65536
"""Bytes read from a TCP link at once (see :func:`_read_tcp_in_chunks`)."""
FREE_RUN_RECV_CHUNK = 512
"""Bytes read at once from the TCP link of a free-running vehicle (:func:`keep_up_with_free_running`): less than
uav-sim's ``CLIENT_BEHIND`` (4 KB), the client's backlog at which a vehicle running as fast as it can waits for its
client. Reading the socket whole, the client left a core idle a quarter of the time, both waiting (the simulator
looks again every 0.5 ms); in parts that free the socket's buffer while the client still has messages to decode,
the simulator runs on meanwhile: bench/sim_speed.py flying 238 -> 270x on one core, 238 -> 305x on two
(alternately, loaded), the same CPU (docs/PERFORMANCE.md, "Fifth session, CLIENT")."""
FREE_RUN_RECEIVE_BUFFER = 8192
"""Bytes asked for as a TCP link's receive buffer (SO_RCVBUF, the kernel doubles it) when the vehicle runs free
(:func:`keep_up_with_free_running`): the flow control that keeps a vehicle running as fast as it can from running
ahead of its client (uav-sim's ``CLIENT_BEHIND``, ArduPilot SITL's own) sees only what the client's kernel has not
yet taken, and the kernel's receive autotuning lets that grow to tens of MB, hundreds of vehicle seconds behind a
client that decodes more slowly than the vehicle flies. 16 KB is about 7 vehicle s of DroneKit's 4 Hz streams."""
LOCKSTEP_GRANT_COMMAND = 31010  # MAV_CMD_USER_1, docs/INTERFACES.md "Lockstep"
GRANT_ACKS_REFUSALS_ONLY = 1
"""``param2`` of a lockstep grant: the simulator acknowledges it only if it refuses it (the grant's closing
SYSTEM_TIME says it ran)."""
GRANT_MARK_MS_GRID = 1
"""ms: how exactly the targets of :meth:`UastVehicle.advance_through` must be evenly spaced to be granted as one
grant whose ``param3`` (the spacing) makes the simulator end each of them with a SYSTEM_TIME, as if granted one
by one (docs/INTERFACES.md "Lockstep")."""
LOCKSTEP_UNSTREAMED = ("SYSTEM_TIME",)
"""Not streamed in lockstep: the simulator's own SYSTEM_TIME then marks the end of a grant, after everything
the grant sent (a streamed one stamped with the same time could come before the other messages of that step)."""
UNREAD_STREAMED = ("RC_CHANNELS", "SERVO_OUTPUT_RAW")
"""Started by DroneKit's REQUEST_DATA_STREAM but read by nobody here: switched off in lockstep, where every
message of a grant is encoded, sent and parsed on the path of the next one."""


def result_name(result: int) -> str:
    """``MAV_RESULT_DENIED`` -> ``"DENIED"``."""
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name.removeprefix("MAV_RESULT_") if entry else f"RESULT_{result}"


def severity_name(severity: int) -> str:
    """``MAV_SEVERITY_CRITICAL`` -> ``"CRITICAL"``."""
    entry = mavlink.enums["MAV_SEVERITY"].get(severity)
    return entry.name.removeprefix("MAV_SEVERITY_") if entry else f"SEVERITY_{severity}"


def _end_on_close(master: Any, closed: Callable[[str], None]) -> None:
    """Make a pymavlink TCP (or Unix-socket) link end the moment its peer closes it, instead of printing
    "EOF on TCP socket" and returning no data on every read for ever: without ``autoreconnect``, mavtcp calls
    ``handle_eof`` on a read of 0 bytes and ``handle_disconnect`` on ECONNRESET/EPIPE, prints, and carries on,
    so DroneKit's reader spins on the dead socket (400,000 lines in 3 s) until the HEARTBEAT watchdog fires.
    These two public methods are the hooks mavtcp offers for exactly these events (mavuds overrides them), and
    the connection is made inside ``dronekit.connect``, so they are replaced on the instance: each reports the
    closure through ``closed`` and raises :class:`VehicleLost`, an ``OSError``, which ends DroneKit's reader
    (or writer) thread the way DroneKit ends it on any socket error (``_alive`` False, no log line).
    A serial link that drops needs nothing: pyserial raises ``SerialException`` (an ``OSError``) on the read."""
    if not isinstance(master, mavutil.mavtcp):
        return

    def hook(what: str) -> Callable[[], None]:
        def end() -> None:
            closed(what)
            raise VehicleLost(what)
        return end
    master.handle_eof = hook("EOF: the vehicle closed the connection")
    master.handle_disconnect = hook("the connection was reset")


def _read_tcp_in_chunks(master: Any) -> None:
    """Make a pymavlink TCP link read whatever the socket holds instead of the next message's bytes_needed(),
    which costs two or more recv calls per message. The parser keeps the surplus and hands out the buffered
    messages on the next calls, as parse_buffer does; DroneKit's reader drains them all before it waits on the
    socket again. While the parser's buffer holds at least the length of the message it expects next (after a
    message: its header), the socket is not asked again (a recv that finds nothing raises and catches
    BlockingIOError, once per message otherwise); if that message is not complete after all, recv_msg returns
    nothing and DroneKit's reader waits on the socket for the rest. A free-running vehicle's link is read
    :data:`FREE_RUN_RECV_CHUNK` at a time (see there), any other's :data:`TCP_RECV_CHUNK`."""
    if isinstance(master, mavutil.mavtcp):
        recv = master.recv

        def recv_chunk(n: int | None = None) -> bytes:
            parser = master.mav  # replaced when the link switches to MAVLink 2
            if parser.buf_len() >= parser.expected_length:
                return b""
            return recv(FREE_RUN_RECV_CHUNK if master in _free_running_links else TCP_RECV_CHUNK)
        master.recv = recv_chunk


def keep_up_with_free_running(master: Any) -> None:
    """Give a pymavlink TCP link the fixed :data:`FREE_RUN_RECEIVE_BUFFER`, so that a free-running vehicle that
    waits for its client (see there) stays within that many bytes of what the client has read, and, where
    :func:`_read_tcp_in_chunks` reads it, :data:`FREE_RUN_RECV_CHUNK` at a time. Not in lockstep, where the
    client reads a grant's telemetry only once all of it arrived, and a grant may send more."""
    if isinstance(master, mavutil.mavtcp):
        master.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, FREE_RUN_RECEIVE_BUFFER)
        _free_running_links.add(master)


class UastVehicle(dronekit.Vehicle):
    """A DroneKit ``Vehicle`` with vehicle time, command ACKs, STATUSTEXT history and a link watchdog."""

    def __init__(self, handler: Any) -> None:
        super().__init__(handler)
        self._cond = threading.Condition()
        self._closed_reason: str | None = None
        """Why the peer closed the link (EOF, reset), set by the reader thread the moment it happens."""
        _end_on_close(handler.master, self._link_closed)
        _read_tcp_in_chunks(handler.master)
        self._latest: dict[str, Any] = {}
        self._arrived_ms: dict[str, int] = {}
        """Vehicle time (ms) at which the newest message of each type arrived."""
        self._time_ms: int | None = None
        self._system_times = 0
        """SYSTEM_TIMEs received; in lockstep each one ends a grant."""
        self._time_wall = time.monotonic()
        self._reboots = 0
        self._expect_reboot = False
        self._acks: collections.deque[tuple[int, int]] = collections.deque(maxlen=ACKS_KEPT)
        """(command, result) of the newest COMMAND_ACKs, in arrival order."""
        self._ack_count = 0
        self.statustexts: collections.deque[tuple[float, int, str]] = collections.deque(maxlen=200)
        """(vehicle seconds, severity, text) of the newest STATUSTEXTs."""
        self._statustext_count = 0
        self._last_heartbeat_wall: float | None = None
        self.max_abs_roll = 0.0
        """deg, the largest |ATTITUDE.roll| since it was last set to 0 (a flip is quicker than a sample)."""
        self.lockstep = False
        """True when the vehicle announced lockstep (``SIM_LOCKSTEP`` = 1); set by :func:`connect`."""
        self.pipelined_grants = True
        """In lockstep, :meth:`advance_through` sends all its grants at once (one round trip); False sends
        each after the previous one ended (one round trip per grant), the way it was done before: the same
        flight, kept to measure the difference (bench/episodes.py --compare-round-trips) and to test that."""
        self.messages = 0
        """MAVLink messages received since connecting."""
        self.grants = 0
        """Lockstep grants sent since connecting."""
        self.round_trips = 0
        """Lockstep waits for the simulator since connecting: each wakes this process once or more."""
        self._at_grant_end: Callable[[], None] | None = None
        """Called in DroneKit's reader thread at each SYSTEM_TIME (a grant's end) while advance_through waits."""
        self._at_grant_end_error: Exception | None = None
        self._pipelined_wait: tuple[int, int] | None = None
        """(SYSTEM_TIMEs, refused grants) at which advance_through's wait ends: until then the messages that
        wake a waiter do not wake it (five grants send five ACKs, five SYSTEM_TIMEs and five HEARTBEATs)."""
        self._refused_grants: list[int] = []
        """MAV_RESULT of every lockstep grant the vehicle refused."""
        self.marked_grants = True
        """In lockstep, :meth:`advance_through` with nothing to send between its targets grants them as one grant
        that the simulator ends each of them within with a SYSTEM_TIME (its ``param3``); False sends one grant per
        target, as before: the same flight and checks, kept to measure the difference (bench/episodes.py
        --compare-marks) and to test that."""
        self.ack_every_grant = False
        """In lockstep, every grant is acknowledged by the simulator, as before :data:`GRANT_ACKS_REFUSALS_ONLY`;
        False asks for an ACK only of a refused grant. Nothing reads an accepted grant's ACK, so both fly the
        same; kept to measure the difference (bench/episodes.py --compare-acks) and to test that."""
        self.streams_as_read = True
        """In lockstep, a message is streamed only when it is read: :data:`SAMPLE_ONLY_MESSAGES` at the sample
        instants (:meth:`stream_for_samples`), :data:`ARMABLE_MESSAGES` while waiting until armable
        (:meth:`armable_telemetry`). False streams both every 0.1 s from the next window or wait on, as before:
        the same flights and samples, kept to measure the difference and to test that."""
        self._armable_streamed = True
        """Whether :data:`ARMABLE_MESSAGES` are streamed (every 0.1 s) now."""
        self._sample_phase: tuple[int, int] | None = None
        """(interval ms, an instant in ms they fall due at) of the sample-only streams; None while they run at
        :data:`STREAM_INTERVAL_US`."""
        self.checks_at_samples = True
        """In lockstep with :attr:`streams_as_read`, :data:`CHECK_MESSAGES` are streamed at the sample instants
        while a window has nothing left to check (:meth:`stream_checks`). False keeps them every 0.1 s, as
        before: the same flights and samples, kept to measure the difference (bench/episodes.py
        --compare-checks)."""
        self._checks_at_samples: tuple[str, ...] = ()
        """The :data:`CHECK_MESSAGES` streamed at the sample-only streams' instants now (the others every 0.1 s)."""
        self.add_message_listener("*", self._on_message)

    # --- message bookkeeping -------------------------------------------------------------------------------

    def _on_message(self, _vehicle: Any, name: str, msg: Any) -> None:
        with self._cond:
            self.messages += 1
            if name == "HEARTBEAT" and msg.type == mavlink.MAV_TYPE_GCS:
                return  # another ground station on the link; only the vehicle's HEARTBEAT counts
            self._latest[name] = msg
            wake = name in WAKING_MESSAGES
            if name == "SYSTEM_TIME":
                self._system_times += 1
                self._update_time(msg.time_boot_ms, authoritative=True)
            elif hasattr(msg, "time_boot_ms") and msg.get_srcSystem() == self._handler.target_system:
                wake = self._update_time(msg.time_boot_ms, authoritative=False) or wake
            self._arrived_ms[name] = self._time_ms or 0
            if name == "HEARTBEAT":
                self._last_heartbeat_wall = time.monotonic()
            elif name == "ATTITUDE":
                self.max_abs_roll = max(self.max_abs_roll, abs(math.degrees(msg.roll)))
            elif name == "COMMAND_ACK":
                self._acks.append((msg.command, msg.result))
                self._ack_count += 1
                if msg.command == LOCKSTEP_GRANT_COMMAND and msg.result != mavlink.MAV_RESULT_ACCEPTED:
                    self._refused_grants.append(msg.result)
                if (msg.command == mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN and self._expect_reboot
                        and msg.result == mavlink.MAV_RESULT_ACCEPTED):
                    self._rebooted()
            elif name == "STATUSTEXT":
                self.statustexts.append((self.time_or_zero(), msg.severity, msg.text))
                self._statustext_count += 1
                log.debug("STATUSTEXT %s", msg.text)
            if name == "SYSTEM_TIME" and self._at_grant_end is not None and self._at_grant_end_error is None:
                try:
                    self._at_grant_end()
                except Exception as e:  # raised in the waiting thread, not lost in DroneKit's log
                    self._at_grant_end_error = e
            if wake and self._pipelined_wait is not None:
                system_times, refused = self._pipelined_wait
                wake = self._system_times >= system_times or len(self._refused_grants) >= refused
            if wake:
                self._cond.notify_all()

    def _update_time(self, time_boot_ms: int, authoritative: bool) -> bool:
        """Take ``time_boot_ms`` as vehicle time if it is newer; whether it was."""
        if self._time_ms is None or time_boot_ms > self._time_ms:
            self._time_ms = time_boot_ms
            self._time_wall = time.monotonic()
            return True
        if authoritative and self._time_ms - time_boot_ms > REBOOT_TIME_DROP * 1000:
            log.info("vehicle time went back from %.3f to %.3f s: the vehicle rebooted",
                     self._time_ms / 1000, time_boot_ms / 1000)
            self._rebooted()
            self._time_ms = time_boot_ms
        return False

    def _rebooted(self) -> None:
        """Vehicle time starts again from boot and the previous boot's telemetry is forgotten. A reboot in
        place is taken at its ACCEPTED ack: the simulator sends that last before rebooting, so every message
        after it comes from the new boot."""
        self._time_ms = 0
        self._time_wall = time.monotonic()
        self._latest.clear()
        self._arrived_ms.clear()
        if self._sample_phase is not None:  # the simulator restarts every stream at 0 s
            self._sample_phase = (self._sample_phase[0], 0)
        self._reboots += 1
        self._expect_reboot = False

    def latest(self, name: str) -> Any:
        """The newest message of type ``name`` (e.g. ``"VFR_HUD"``), or None if none arrived yet."""
        return self._latest.get(name)

    def age(self, name: str) -> float | None:
        """Vehicle seconds since the newest message of type ``name`` arrived, or None if none did."""
        arrived = self._arrived_ms.get(name)
        return None if arrived is None else ((self._time_ms or 0) - arrived) / 1000.0

    def time_or_zero(self) -> float:
        return (self._time_ms or 0) / 1000.0

    def vehicle_time(self) -> float:
        """Vehicle seconds since boot: SYSTEM_TIME.time_boot_ms, else the newest message's time_boot_ms."""
        self.check_link()
        if self._time_ms is None:
            self.wait_wall(lambda: self._time_ms is not None, TIME_STALL_TIMEOUT, "the first time_boot_ms")
        return self._time_ms / 1000.0

    def reboot_in_place(self, wall_timeout: float = 30.0) -> None:
        """MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN on a vehicle that reboots without dropping the link (the embedded
        simulator); return once the new boot has sent telemetry: in lockstep after exactly
        :data:`REBOOT_RUN` vehicle seconds, paused, so that every episode starts from the same state."""
        with self._cond:
            self._expect_reboot = True
        result = self.command_long(mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)
        if result != mavlink.MAV_RESULT_ACCEPTED:
            with self._cond:
                self._expect_reboot = False
            raise VehicleLost(f"reboot of {self._master.address} refused with {result_name(result)}")
        if self.lockstep:
            self.advance_to(REBOOT_RUN)  # the rebooted simulator is paused at 0 s
        else:
            self.wait_wall(lambda: self._time_ms is not None and self._time_ms > 0, wall_timeout,
                           "telemetry after the reboot")

    @property
    def reboots(self) -> int:
        """How many reboots were seen (vehicle time jumping back) since connecting."""
        return self._reboots

    # --- the link watchdog ---------------------------------------------------------------------------------

    def _link_closed(self, reason: str) -> None:
        """The peer closed the link: wake every waiter, which then raises :class:`VehicleLost` at once."""
        with self._cond:
            self._closed_reason = reason
            self._cond.notify_all()

    def check_link(self) -> None:
        """Raise :class:`VehicleLost` if the link closed (EOF, reset, a serial device gone: at once) or no
        HEARTBEAT came for :data:`LINK_TIMEOUT` s (a vehicle that hangs with its socket open)."""
        if self._closed_reason is not None:
            raise VehicleLost(f"link to {self._master.address} closed: {self._closed_reason}")
        if not self._handler._alive:
            raise VehicleLost(f"link to {self._master.address} closed: {self._handler._death_error}")
        if self._last_heartbeat_wall is not None:
            silent = time.monotonic() - self._last_heartbeat_wall
            if silent > LINK_TIMEOUT:
                raise VehicleLost(f"no HEARTBEAT from {self._master.address} for {silent:.1f} s "
                                  f"(link timeout {LINK_TIMEOUT} s)")

    def wait_wall(self, predicate: Callable[[], bool], wall_timeout: float, what: str) -> None:
        """Wait for ``predicate`` as messages arrive, checking the link; a wall-time bound for link-level
        waits only (connecting, ACKs); flight logic waits with :meth:`advance_to`."""
        deadline = time.monotonic() + wall_timeout
        with self._cond:
            while not predicate():
                self.check_link()
                left = deadline - time.monotonic()
                if left <= 0:
                    raise ConnectTimeout(f"no {what} from {self._master.address} within {wall_timeout} s")
                self._cond.wait(min(left, 0.1))

    def advance_to(self, target: float) -> None:
        """Return once vehicle time reaches ``target`` seconds. In lockstep, grant the simulator the time
        (MAV_CMD_USER_1) and return once the grant ended, paused, with every message it sent received (its
        closing SYSTEM_TIME); the simulator rounds the grant to whole physics steps. Otherwise the vehicle runs
        free and this waits for it."""
        # a lockstep simulator paused since boot may not have stamped any time yet: it is at 0 then
        now = self.time_or_zero() if self.lockstep else self.vehicle_time()
        self.check_link()
        if target <= now:
            return
        if not self.lockstep:
            self._wait_vehicle(lambda: self._time_ms is not None and self._time_ms >= round(target * 1000), target)
            return
        with self._cond:
            ended, refused = self._system_times, len(self._refused_grants)
        self.grants += 1
        self.round_trips += 1
        self._send_grant(target - now)
        self._wait_vehicle(lambda: self._system_times > ended or len(self._refused_grants) > refused, target)
        if len(self._refused_grants) > refused:
            raise VehicleLost(f"lockstep grant of {target - now:.3f} s refused with "
                              f"{result_name(self._refused_grants[refused])}")

    def advance_through(self, targets: Sequence[float], before_each: Callable[[], None] | None = None,
                        after_each: Callable[[], None] | None = None) -> None:
        """Advance vehicle time to each of ``targets`` in turn (increasing, after now), as one
        :meth:`advance_to` per target would: ``before_each()`` runs before each grant (it may send setpoints,
        which the vehicle takes at the instant it is paused at), ``after_each()`` once the vehicle reached a
        target, with the telemetry of that instant (it may only read).

        In lockstep (with :attr:`pipelined_grants`) every grant and what ``before_each`` sends between them go
        out at once. The simulator runs the grants back to back and takes what came after a grant at that
        grant's end, the instant it would have been paused at, so the flight is the same, bit for bit; and
        ``after_each`` runs in DroneKit's reader thread at each grant's closing SYSTEM_TIME, which comes after
        every other message of that instant. All the targets cost one round trip instead of one each, and
        without ``before_each`` and ``after_each`` one grant, to the last target: nothing happens at the others;
        without ``before_each`` (with :attr:`marked_grants`) evenly spaced targets are one grant too, which the
        simulator ends each target within with a SYSTEM_TIME, as it ends a grant."""
        if not targets:
            return
        if not (self.lockstep and self.pipelined_grants):
            for target in targets:
                if target <= self.time_or_zero():
                    continue  # a free-running vehicle's time jumped past it
                if before_each is not None:
                    before_each()
                self.advance_to(target)
                if after_each is not None:
                    after_each()
            return
        if before_each is None and after_each is None:
            targets = targets[-1:]
        now = self.time_or_zero()
        spacing = self._even_spacing(now, targets) if before_each is None and self.marked_grants else None
        self.check_link()
        with self._cond:
            ended, refused = self._system_times, len(self._refused_grants)
            self._at_grant_end, self._at_grant_end_error = after_each, None
            self._pipelined_wait = (ended + len(targets), refused + 1)
        try:
            if spacing is not None:  # one grant that the simulator ends each target within with a SYSTEM_TIME
                self._send_grant(targets[-1] - now, spacing)
                self.grants += 1
            else:
                for target in targets:
                    if target <= now:
                        raise ValueError(f"lockstep targets must increase from {now:.3f} s, got {list(targets)}")
                    if before_each is not None:
                        before_each()
                    self._send_grant(target - now)
                    now = target
                self.grants += len(targets)
            self.round_trips += 1
            self._wait_vehicle(lambda: self._system_times >= ended + len(targets)
                               or len(self._refused_grants) > refused, targets[-1])
        finally:
            with self._cond:
                self._at_grant_end = self._pipelined_wait = None
        if len(self._refused_grants) > refused:
            raise VehicleLost(f"lockstep grant refused with {result_name(self._refused_grants[refused])}")
        if self._at_grant_end_error is not None:
            raise self._at_grant_end_error

    @staticmethod
    def _even_spacing(now: float, targets: Sequence[float]) -> float | None:
        """The spacing of ``targets`` from ``now`` when there are several and they are evenly spaced (to
        :data:`GRANT_MARK_MS_GRID`), else None."""
        if len(targets) < 2:
            return None
        steps_ms = [round((b - a) * 1000) for a, b in zip([now, *targets], targets)]
        if steps_ms[0] <= 0 or any(abs(ms - steps_ms[0]) >= GRANT_MARK_MS_GRID for ms in steps_ms):
            return None
        return steps_ms[0] / 1000.0

    def _send_grant(self, seconds: float, marks_every: float = 0.0) -> None:
        """The lockstep grant of ``seconds`` of vehicle time (a SYSTEM_TIME also at every ``marks_every`` s within
        it); its ACK is not waited for: a refusal is counted as it arrives, the grant's end is its closing
        SYSTEM_TIME."""
        self.send_mavlink(self.message_factory.command_long_encode(
            0, 0, LOCKSTEP_GRANT_COMMAND, 0, seconds, 0 if self.ack_every_grant else GRANT_ACKS_REFUSALS_ONLY,
            marks_every, 0, 0, 0, 0))

    def _wait_vehicle(self, predicate: Callable[[], bool], target: float) -> None:
        """Wait for ``predicate`` while vehicle time moves; :class:`VehicleLost` if it stands still."""
        with self._cond:
            while not predicate():
                self.check_link()
                stalled = time.monotonic() - self._time_wall
                if stalled > TIME_STALL_TIMEOUT:
                    raise VehicleLost(f"vehicle time of {self._master.address} stands still at "
                                      f"{self.time_or_zero():.3f} s for {stalled:.0f} wall s (want {target:.3f} s)")
                self._cond.wait(0.1)

    # --- commands ------------------------------------------------------------------------------------------

    def command_long(self, command: int, *params: float, ack_timeout: float = ACK_TIMEOUT) -> int:
        """Send COMMAND_LONG and return its COMMAND_ACK result (``-1`` for no ACK within ``ack_timeout`` wall s)."""
        args = (list(params) + [0.0] * 7)[:7]
        return self._acknowledged(command, self.message_factory.command_long_encode(0, 0, command, 0, *args),
                                  ack_timeout)

    def command_int(self, command: int, frame: int, params: tuple[float, float, float, float], lat: float,
                    lon: float, altitude: float, ack_timeout: float = ACK_TIMEOUT) -> int:
        """Send COMMAND_INT (position in degrees and m; ArduPlane takes e.g. DO_REPOSITION only so) and return
        its COMMAND_ACK result, ``-1`` for none."""
        msg = self.message_factory.command_int_encode(0, 0, frame, command, 0, 0, *params, int(round(lat * 1e7)),
                                                      int(round(lon * 1e7)), altitude)
        return self._acknowledged(command, msg, ack_timeout)

    def _acknowledged(self, command: int, msg: Any, ack_timeout: float) -> int:
        with self._cond:
            seen = self._ack_count
        self.send_mavlink(msg)
        found: list[int] = []

        def acked() -> bool:
            new = self._ack_count - seen
            for cmd, result in (list(self._acks)[-new:] if new > 0 else []):
                if cmd == command and result != mavlink.MAV_RESULT_IN_PROGRESS:
                    found.append(result)
                    return True
            return False

        try:
            self.wait_wall(acked, ack_timeout, f"COMMAND_ACK for command {command}")
        except ConnectTimeout:
            return -1
        return found[0]

    def statustexts_since(self, count: int) -> list[str]:
        """Texts of the STATUSTEXTs that arrived after the ``count``-th one."""
        return [text for _, _, text in self.statustext_records_since(count)]

    def statustext_records_since(self, count: int) -> list[tuple[float, str, str]]:
        """(vehicle seconds, MAV_SEVERITY name such as ``"CRITICAL"``, text) of the STATUSTEXTs that arrived
        after the ``count``-th one (at most the newest 200)."""
        with self._cond:
            new = self._statustext_count - count
            records = list(self.statustexts)[-new:] if new > 0 else []
        return [(t, severity_name(severity), text) for t, severity, text in records]

    @property
    def statustext_count(self) -> int:
        return self._statustext_count

    def mode_number(self, name: str) -> int:
        mapping = self._master.mode_mapping() or {}
        if name not in mapping:
            raise ValueError(f"mode {name!r} does not exist on this vehicle; it has {sorted(mapping)}")
        return mapping[name]

    def request_telemetry(self, interval_us: int = STREAM_INTERVAL_US) -> None:
        """Ask for every message the observer reads at a fixed vehicle-time interval (SET_MESSAGE_INTERVAL).
        HEARTBEAT is among them so that mode and arming state are known as of every step; in lockstep
        :data:`LOCKSTEP_UNSTREAMED`, :data:`UNREAD_STREAMED` and :data:`ARMABLE_MESSAGES` are switched off
        (interval -1), also in DroneKit's REQUEST_DATA_STREAM."""
        unstreamed = LOCKSTEP_UNSTREAMED + UNREAD_STREAMED + ARMABLE_MESSAGES if self.lockstep else ()
        self._sample_phase = None
        self._checks_at_samples = ()
        self._armable_streamed = not self.lockstep
        for name in TELEMETRY_MESSAGES + (UNREAD_STREAMED if self.lockstep else ()):
            msg_id = getattr(mavlink, f"MAVLINK_MSG_ID_{name}")
            interval = -1 if name in unstreamed else interval_us
            result = self.command_long(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval)
            if result != mavlink.MAV_RESULT_ACCEPTED:
                log.debug("SET_MESSAGE_INTERVAL %s: %s", name, result_name(result))

    def stream_for_samples(self, start: float, period: float) -> None:
        """In lockstep, stream :data:`SAMPLE_ONLY_MESSAGES` at ``start + k * period`` only: the instants at which a
        window starting at the paused time ``start`` samples, instead of every 0.1 s, so that the simulator encodes
        and this process decodes half as many messages. Their interval also divides :data:`REBOOT_RUN`, so that
        the sample after a reboot in place is fresh too (the simulator restarts its streams at a reboot), and
        is never below :data:`STREAM_INTERVAL_US`. A stream falls due from the instant SET_MESSAGE_INTERVAL set
        it, so it is sent only when the phase changes; paused, the simulator takes it at once, before the
        window's first grant, so its ACKs are not waited for."""
        if not self.lockstep:
            return
        every_ms = STREAM_INTERVAL_US // 1000
        interval_ms = every_ms
        if self.streams_as_read:
            interval_ms = max(math.gcd(round(period * 1000), round(REBOOT_RUN * 1000)), every_ms)
        start_ms = round(start * 1000)
        phase = self._sample_phase
        if phase is None and interval_ms == every_ms:
            return
        if phase is not None and phase[0] == interval_ms and (start_ms - phase[1]) % interval_ms == 0:
            return
        self._send_intervals(SAMPLE_ONLY_MESSAGES, interval_ms * 1000)
        self._sample_phase = None if interval_ms == every_ms else (interval_ms, start_ms)

    def stream_checks(self, until: float | None = None, read: Sequence[str] = ()) -> None:
        """:data:`CHECK_MESSAGES` every 0.1 s (``until`` None), as the verbs and completion checks read them; or,
        in lockstep with :attr:`streams_as_read`, those of them the window's pending completion check does not
        ``read`` (all, when it has nothing left to check) at the instants the sample-only streams fall due at,
        up to the window's end at vehicle time ``until``: only if now is such an instant (paused there, so the
        ACKs are not waited for: the simulator takes the messages before the next grant) and, per message, if
        that streams fewer messages up to ``until``, the switch back included (:data:`SWITCH_MESSAGES`). A stream
        that runs falls due one interval after it was set, so the samples see the messages of their instant and
        nothing else reads one in between (docs/INTERFACES.md "Lockstep")."""
        if until is None:
            if self._checks_at_samples:
                self._send_intervals(self._checks_at_samples, STREAM_INTERVAL_US)
                self._checks_at_samples = ()
            return
        if not self.checks_at_samples or self._sample_phase is None:
            return  # _sample_phase is set in lockstep with streams_as_read only
        switched = [name for name in CHECK_MESSAGES if name not in read and name not in self._checks_at_samples]
        interval_ms, phase_ms = self._sample_phase
        now_ms, until_ms = round(self.time_or_zero() * 1000), round(until * 1000)
        every_ms = STREAM_INTERVAL_US // 1000
        saved = (until_ms - now_ms) // every_ms - (until_ms - now_ms) // interval_ms
        if switched and (now_ms - phase_ms) % interval_ms == 0 and saved > SWITCH_MESSAGES:
            self._send_intervals(switched, interval_ms * 1000)
            self._checks_at_samples = tuple(name for name in CHECK_MESSAGES
                                            if name in switched or name in self._checks_at_samples)

    @contextlib.contextmanager
    def armable_telemetry(self) -> Iterator[None]:
        """:data:`ARMABLE_MESSAGES` streamed every 0.1 s. Not streamed before (in lockstep), they are asked for
        as of the paused time on entry (MAV_CMD_REQUEST_MESSAGE, their arrival waited for: one round trip); in
        lockstep with :attr:`streams_as_read` they are no longer streamed after the exit: nothing else reads
        them."""
        try:
            if not self._armable_streamed:
                self._send_intervals(ARMABLE_MESSAGES, STREAM_INTERVAL_US)
                self._armable_streamed = True
                with self._cond:
                    before = {name: self._latest.get(name) for name in ARMABLE_MESSAGES}
                for name in ARMABLE_MESSAGES:
                    self.send_mavlink(self.message_factory.command_long_encode(
                        0, 0, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, getattr(mavlink, f"MAVLINK_MSG_ID_{name}"),
                        0, 0, 0, 0, 0, 0))
                self.wait_wall(lambda: all(self._latest.get(name) is not before[name] for name in ARMABLE_MESSAGES),
                               TIME_STALL_TIMEOUT, f"{' and '.join(ARMABLE_MESSAGES)} on request")
            yield
        finally:
            if self.lockstep and self.streams_as_read:
                self._send_intervals(ARMABLE_MESSAGES, -1)
                self._armable_streamed = False

    def _send_intervals(self, names: Sequence[str], interval_us: int) -> None:
        """SET_MESSAGE_INTERVAL of each of ``names``, its ACK not waited for (paused in lockstep, the simulator
        takes it before the next grant)."""
        for name in names:
            self.send_mavlink(self.message_factory.command_long_encode(
                0, 0, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, getattr(mavlink, f"MAVLINK_MSG_ID_{name}"),
                interval_us, 0, 0, 0, 0, 0))

    # --- DroneKit's initialize with a budget ---------------------------------------------------------------

    def initialize(self, rate: int = 4, heartbeat_timeout: float = 30) -> None:
        """DroneKit's initialize (first HEARTBEAT, boot, stream request, parameter download started), each
        stage bounded by ``heartbeat_timeout`` wall seconds in total instead of waiting for ever."""
        deadline = time.monotonic() + heartbeat_timeout
        left = lambda: max(0.0, deadline - time.monotonic())  # noqa: E731 - the remaining budget, read per stage
        self._handler.start()
        self._heartbeat_error = heartbeat_timeout
        self._heartbeat_started = True
        self._heartbeat_lastreceived = time.monotonic()
        self.wait_wall(lambda: self._last_heartbeat_wall is not None, left(), "HEARTBEAT")
        self._handler.target_system = self._heartbeat_system
        self.wait_wall(lambda: self._flightmode not in (None, "INITIALISING", "MAV"), left(), "flight mode (boot)")
        self._master.mav.request_data_stream_send(0, 0, mavlink.MAV_DATA_STREAM_ALL, rate, 1)
        self.add_message_listener("HEARTBEAT", self.send_capabilities_request)

        def parameters_started() -> bool:
            self._master.param_fetch_all()  # rate-limits itself to one request per 2 s
            return self._params_count > -1

        self.wait_wall(parameters_started, left(), "PARAM_VALUE")


def connect(connection_string: str, timeout: float = 30.0, *, rate: int = 4,
            source_system: int = 255) -> UastVehicle:
    """Connect DroneKit to a vehicle and return it once parameters, GPS, mode and attitude are known.

    :param connection_string: DroneKit connection string, e.g. ``"tcp:127.0.0.1:5760"``.
    :param timeout: wall seconds for the whole connection; every stage (HEARTBEAT, boot, parameters, the
        first telemetry) counts against it, and :class:`ConnectTimeout` names the stage that ran out.
    :raises ConnectTimeout: the vehicle did not answer in time.
    """
    if timeout <= 0:
        raise ValueError(f"timeout must be > 0 wall seconds, got {timeout}")
    deadline = time.monotonic() + timeout
    try:
        vehicle = dronekit.connect(connection_string, wait_ready=False, vehicle_class=UastVehicle, rate=rate,
                                   heartbeat_timeout=timeout, source_system=source_system)
    except dronekit.APIException as e:
        raise ConnectTimeout(f"connecting to {connection_string}: {e}") from e
    try:
        vehicle.wait_wall(lambda: vehicle._params_loaded, max(0.0, deadline - time.monotonic()),
                          "complete parameter set")
        vehicle.lockstep = vehicle.parameters.get("SIM_LOCKSTEP") == 1
        if not vehicle.lockstep:
            keep_up_with_free_running(vehicle._handler.master)
        vehicle.request_telemetry()
        with vehicle.armable_telemetry():  # gps_0
            if vehicle.lockstep:
                # a paused simulator streams nothing: let it run a moment so that the first telemetry arrives
                vehicle.advance_to(vehicle.time_or_zero() + 0.5)
            ready = {"gps_0", "armed", "mode", "attitude"}
            vehicle.wait_wall(lambda: ready <= vehicle._ready_attrs, max(0.0, deadline - time.monotonic()),
                              f"telemetry for {sorted(ready)}")
        vehicle.vehicle_time()
    except BaseException:
        vehicle.close()
        raise
    _connected[connection_string] = vehicle
    log.info("connected to %s (%s, lockstep %s)", connection_string, vehicle._vehicle_type, vehicle.lockstep)
    return vehicle


def live_connection(connection_string: str) -> UastVehicle | None:
    """The open :class:`UastVehicle` connected to ``connection_string``, if any."""
    vehicle = _connected.get(connection_string)
    return vehicle if vehicle is not None and vehicle._handler._alive else None
