"""What every command set shares: the outcome types, autotest-style waits on vehicle time, the MAVLink helpers
the verbs are built of, and :meth:`CommandSet.execute`, the generic entry the environment calls."""

from __future__ import annotations

import enum
import logging
import math
from dataclasses import dataclass, field
from typing import Any, Callable, TypeVar

from pymavlink import mavutil
from pymavlink.quaternion import QuaternionBase

from uav_commands.errors import (ActionError, WaitAltitudeTimeout, WaitArmableTimeout, WaitArmedTimeout,
                                 WaitClimbRateTimeout, WaitDisarmedTimeout, WaitGroundspeedTimeout,
                                 WaitHeadingTimeout, WaitModeTimeout, WaitTimeout)
from uav_commands.link import CHECK_MESSAGES, UastVehicle, result_name
from uav_commands.observer import StateObserver, wrap_180

log = logging.getLogger(__name__)
mavlink = mavutil.mavlink

WAIT_STEP = 0.1
"""Vehicle seconds between two checks of a wait or a completion criterion."""
RC_CENTRE = 1500
"""PWM (us) of a centred stick; throttle centred holds altitude in ALT_HOLD, LOITER, POSHOLD, CIRCLE."""
RC_IGNORE = 65535
SPEED_STEP = 2.0
"""m/s added or removed by the speed events (MAV_CMD_DO_CHANGE_SPEED)."""
EARTH_RADIUS = 6_378_137.0
"""m, WGS-84 equatorial radius, for short flat-earth offsets."""
T = TypeVar("T")


class Outcome(enum.Enum):
    DONE = "done"
    TIMED_OUT = "timed out"
    REFUSED = "refused"


@dataclass
class ActionResult:
    """What one flight event did during its action window (docs/INTERFACES.md "Flight events")."""
    event: str
    outcome: Outcome
    message: str
    samples: list[dict[str, float]]
    sample_times: list[float]
    """Vehicle seconds of each sample: ``t_accepted + k * period``, k = 1, 2, ..., strictly increasing."""
    t_start: float
    """Vehicle seconds when the event was sent."""
    t_accepted: float
    """Vehicle seconds when the verb returned, its commands acknowledged (or refused): the event acts from
    here, and the window and its samples start here."""
    t_end: float
    mode: str
    armed: bool
    crashed: bool
    failsafe: bool
    statustexts: list[tuple[float, str, str]] = field(default_factory=list)
    """(vehicle seconds, MAV_SEVERITY name, text) of every STATUSTEXT the autopilot sent during the event."""


@dataclass
class Completion:
    """How a verb that was accepted finishes: ``done()`` becomes true within ``timeout`` vehicle seconds.
    ``refresh`` re-sends a setpoint the vehicle would otherwise drop (GUIDED targets and RC overrides expire
    after 3 s). ``reads``: the telemetry messages of :data:`uav_commands.link.CHECK_MESSAGES` that ``done`` reads
    (``armed`` and the mode are HEARTBEAT's); in lockstep the others are streamed at the sample instants only
    while it is checked, so it must name every one it reads, or it checks stale values."""
    description: str
    done: Callable[[], bool]
    timeout: float
    refresh: Callable[[], None] | None = None
    sent: list[str] = field(default_factory=list)
    reads: tuple[str, ...] = CHECK_MESSAGES


def flight_event(name: str) -> Callable[[T], T]:
    """Mark a method as the verb of the flight-event stereotype ``name``."""
    def mark(method: T) -> T:
        method.flight_event = name  # type: ignore[attr-defined]
        return method
    return mark


class CommandSet:
    """The verbs of one vehicle type. Subclasses mark one method per flight event with :func:`flight_event`;
    each sends its command(s), raises :class:`ActionError` if the vehicle refuses, and returns the
    :class:`Completion` that :meth:`execute` waits for. The verbs every ArduPilot vehicle flies alike (Disarm
    and the four speed events) are here; a subclass supplies :meth:`_next_speed`."""

    vehicle_kind = "vehicle"

    def __init__(self, vehicle: UastVehicle):
        if not isinstance(vehicle, UastVehicle):
            raise TypeError(f"{type(self).__name__} needs a vehicle from uav_commands.connect, "
                            f"got {type(vehicle).__name__}")
        self.vehicle = vehicle
        self._speed_target: float | None = None
        """m/s of the last speed event the vehicle accepted since it last booted."""
        self._held: Callable[[], None] | None = None
        """The setpoint the vehicle was last told to hold in its current mode (the ``refresh`` of the last verb
        that set one): a verb that keeps the mode (the speed events), and a verb the vehicle refuses, keep re-sending
        it, as a pilot keeps the sticks where they were, so that it does not lapse after 3 s mid-window (a copter
        in ALT_HOLD whose throttle override lapses descends at PILOT_SPEED_DN). A mode change drops it."""
        self._boot = vehicle.reboots
        """The vehicle's boot :attr:`_speed_target` and :attr:`_held` belong to: a reboot (a new episode) forgets
        them, as the vehicle does, so that an episode flies the same whatever episodes came before it."""
        self._verbs: dict[str, Callable[[], Completion]] = {}
        for cls in reversed(type(self).__mro__):
            for attr, value in vars(cls).items():
                if hasattr(value, "flight_event"):
                    self._verbs[value.flight_event] = getattr(self, attr)

    @property
    def events(self) -> tuple[str, ...]:
        """The flight-event stereotype names this vehicle implements."""
        return tuple(self._verbs)

    # --- verbs every vehicle type flies alike ----------------------------------------------------------------

    @flight_event("Disarm")
    def disarm(self) -> Completion:
        """Disarm in the current mode. Precondition: on the ground (ArduPilot refuses while flying)."""
        self.arm_motors("Disarm", False)
        return Completion("disarmed", lambda: not self.vehicle.armed, 5.0, reads=("HEARTBEAT",))

    @flight_event("IncreaseAirspeed")
    def increase_airspeed(self) -> Completion:
        """MAV_CMD_DO_CHANGE_SPEED (airspeed) :data:`SPEED_STEP` m/s faster (see :meth:`_next_speed`)."""
        return self._change_speed("IncreaseAirspeed", 0, +SPEED_STEP)

    @flight_event("DecreaseAirspeed")
    def decrease_airspeed(self) -> Completion:
        """MAV_CMD_DO_CHANGE_SPEED (airspeed) :data:`SPEED_STEP` m/s slower (see :meth:`_next_speed`)."""
        return self._change_speed("DecreaseAirspeed", 0, -SPEED_STEP)

    @flight_event("IncreaseGroundspeed")
    def increase_groundspeed(self) -> Completion:
        """MAV_CMD_DO_CHANGE_SPEED (groundspeed) :data:`SPEED_STEP` m/s faster (see :meth:`_next_speed`)."""
        return self._change_speed("IncreaseGroundspeed", 1, +SPEED_STEP)

    @flight_event("DecreaseGroundspeed")
    def decrease_groundspeed(self) -> Completion:
        """MAV_CMD_DO_CHANGE_SPEED (groundspeed) :data:`SPEED_STEP` m/s slower (see :meth:`_next_speed`)."""
        return self._change_speed("DecreaseGroundspeed", 1, -SPEED_STEP)

    def _change_speed(self, verb: str, speed_type: int, step: float) -> Completion:
        speed = self._next_speed(verb, step)
        self.command(verb, {"speed_type": speed_type, "speed": speed}, mavlink.MAV_CMD_DO_CHANGE_SPEED,
                     speed_type, speed, -1)
        self._speed_target = speed
        return Completion(f"speed target {speed:.1f} m/s accepted", lambda: True, 1.0, self._held, reads=())

    def _next_speed(self, verb: str, step: float) -> float:
        """The speed target ``step`` m/s from the current one, within the vehicle's limits; may first put the
        vehicle (as ``verb``) in a mode that takes DO_CHANGE_SPEED."""
        raise NotImplementedError(f"{type(self).__name__} does not say how its speed target changes")

    # --- the generic entry ---------------------------------------------------------------------------------

    def execute(self, event: str, observer: StateObserver, window: float = 3.0) -> ActionResult:
        """Fly ``event``: send its command, then, from the moment the verb returns (its commands accepted or
        refused: :attr:`ActionResult.t_accepted`), advance vehicle time for at least ``window`` seconds and
        until the verb completes or its own timeout passes, sampling every ``observer.period`` vehicle seconds
        from then on (docs/INTERFACES.md "Samples and windows")."""
        if event not in self._verbs:
            raise ValueError(f"{self.vehicle_kind} has no flight event {event!r}; it has {sorted(self._verbs)}")
        if window <= 0:
            raise ValueError(f"window must be > 0 vehicle seconds, got {window}")
        v = self.vehicle
        t_start = v.vehicle_time()
        if v.reboots != self._boot:
            self._boot, self._speed_target, self._held = v.reboots, None, None
        statustexts_seen = v.statustext_count
        samples: list[dict[str, float]] = []
        times: list[float] = []
        completion: Completion | None = None
        message = ""
        try:
            completion = self._verbs[event]()
            self._held = completion.refresh
        except ActionError as e:
            log.info("%s refused: %s", event, e)
            message = f"{e.result}: {e.statustext}" if e.statustext else e.result
        # a refused verb leaves the vehicle holding what it held (unless it changed the mode before the refusal)
        refresh = completion.refresh if completion is not None else self._held
        # A verb may block (Arm waits for the vehicle to become armable): the samples start once it returned,
        # so that none shows the state before the event acted, and none repeats an instant it blocked through.
        t_accepted = v.vehicle_time()
        v.stream_for_samples(t_accepted, observer.period)
        deadline = t_accepted + (completion.timeout if completion else 0.0)
        done = False

        def check() -> None:
            nonlocal done
            if completion is not None and not done and completion.done():
                done = True
                log.debug("%s done at %.2f s: %s", event, v.time_or_zero(), completion.description)

        taken = 0  # sample instants t_accepted + k * period passed so far
        next_sample = t_accepted + observer.period
        try:
            while True:
                now = v.vehicle_time()
                check()
                if now >= next_sample - 1e-6:
                    # the window ends on a sample, so the last sample shows the state the verb ended in
                    samples.append(observer.sample())
                    times.append(now)
                    # instants a free-running vehicle's time jumped over are skipped, never sampled twice
                    taken = max(taken + 1, math.floor((now - t_accepted) / observer.period + 1e-6))
                    next_sample = t_accepted + (taken + 1) * observer.period
                    ended = done or completion is None or now >= deadline or observer.crashed
                    if now >= t_accepted + window - 1e-6 and ended:
                        break
                # to the next sample instant, the completion checked every WAIT_STEP on the way, and the setpoint
                # re-sent as often, for the whole window (it must outlive the completion): one round trip in
                # lockstep (UastVehicle.advance_through); with nothing left to check or re-send, one grant
                checks = [min(now + WAIT_STEP, next_sample)]
                while checks[-1] < next_sample - 1e-6:
                    checks.append(min(checks[-1] + WAIT_STEP, next_sample))
                checked = completion is not None and not done
                # up to the window's last sample only the samples read what the check does not (if anything)
                last = max(taken + 1, math.ceil((window - 1e-6) / observer.period))
                v.stream_checks(until=t_accepted + last * observer.period, read=completion.reads if checked else ())
                idle = refresh is None and not checked
                v.advance_through(checks, before_each=refresh, after_each=None if idle else check)
        finally:
            v.stream_checks()  # every 0.1 s again for what follows: the next verb, a wait, a caller's own reads
        if completion is None:
            outcome = Outcome.REFUSED
        elif done:
            outcome, message = Outcome.DONE, completion.description
        else:
            outcome = Outcome.TIMED_OUT
            message = (f"Failed to attain {completion.description} within {completion.timeout:.1f} s"
                       + (f" ({observer.reason})" if observer.crashed else ""))
        return ActionResult(event=event, outcome=outcome, message=message, samples=samples, sample_times=times,
                            t_start=t_start, t_accepted=t_accepted, t_end=v.vehicle_time(),
                            mode=str(v.mode.name if v.mode else ""), armed=bool(v.armed), crashed=observer.crashed,
                            failsafe=observer.failsafe, statustexts=v.statustext_records_since(statustexts_seen))

    # --- autotest-style waits ------------------------------------------------------------------------------

    def wait_for(self, what: str, want: str, got: Callable[[], Any], ok: Callable[[Any], bool], timeout: float,
                 minimum_duration: float = 0.0, error: type[WaitTimeout] = WaitTimeout,
                 refresh: Callable[[], None] | None = None) -> Any:
        """Advance vehicle time until ``ok(got())`` has held for ``minimum_duration`` vehicle seconds; raise
        ``error`` ("Failed to attain X want Y, reached Z") once vehicle time passes ``tstart + timeout``."""
        if minimum_duration >= timeout:
            raise ValueError(f"minimum_duration ({minimum_duration}) must be less than timeout ({timeout})")
        v = self.vehicle
        tstart = v.vehicle_time()
        achieved_since: float | None = None
        last_progress = tstart
        while True:
            now = v.vehicle_time()
            value = got()
            if value is not None and ok(value):
                achieved_since = now if achieved_since is None else achieved_since
                if now - achieved_since >= minimum_duration:
                    return value
            else:
                achieved_since = None
            if now - last_progress >= 1.0:
                log.debug("Wait %s: want %s got %s (%.1f/%.1f s)", what, want, value, now - tstart, timeout)
                last_progress = now
            if now > tstart + timeout:
                raise error(f"Failed to attain {what} want {want}, reached {value}")
            if refresh is not None:
                refresh()
            v.advance_to(now + WAIT_STEP)

    def delay_sim_time(self, seconds: float, reason: str = "") -> None:
        """Let ``seconds`` of vehicle time pass (never wall time)."""
        log.debug("delaying %.1f vehicle s%s", seconds, f" ({reason})" if reason else "")
        self.vehicle.advance_to(self.vehicle.vehicle_time() + seconds)

    def wait_altitude(self, altitude_min: float, altitude_max: float, relative: bool = True,
                      timeout: float = 30.0, minimum_duration: float = 0.0) -> float:
        """Wait for GLOBAL_POSITION_INT.relative_alt (``relative``) or .alt (m) within [min, max]."""
        frame = "above home" if relative else "AMSL"
        return self.wait_for(f"altitude {frame}", f"{altitude_min:.2f}..{altitude_max:.2f} m",
                             lambda: self.altitude(relative), lambda a: altitude_min <= a <= altitude_max,
                             timeout, minimum_duration, WaitAltitudeTimeout)

    def wait_mode(self, mode: str, timeout: float = 10.0) -> str:
        return self.wait_for("mode", mode, self.mode_name, lambda m: m == mode, timeout, error=WaitModeTimeout)

    def wait_heading(self, heading: float, accuracy: float = 5.0, timeout: float = 30.0) -> float:
        return self.wait_for("heading", f"{heading:.0f}±{accuracy:.0f} deg", self.heading,
                             lambda h: abs(wrap_180(h - heading)) <= accuracy, timeout, error=WaitHeadingTimeout)

    def wait_groundspeed(self, speed_min: float, speed_max: float, timeout: float = 30.0,
                         minimum_duration: float = 0.0) -> float:
        return self.wait_for("groundspeed", f"{speed_min:.2f}..{speed_max:.2f} m/s", self.groundspeed,
                             lambda s: speed_min <= s <= speed_max, timeout, minimum_duration,
                             WaitGroundspeedTimeout)

    def wait_climb_rate(self, rate_min: float, rate_max: float, timeout: float = 10.0,
                        minimum_duration: float = 0.0) -> float:
        return self.wait_for("climb rate", f"{rate_min:.2f}..{rate_max:.2f} m/s", self.climb_rate,
                             lambda c: rate_min <= c <= rate_max, timeout, minimum_duration, WaitClimbRateTimeout)

    def wait_armed(self, timeout: float = 10.0) -> None:
        self.wait_for("armed", "True", lambda: self.vehicle.armed, bool, timeout, error=WaitArmedTimeout)

    def wait_disarmed(self, timeout: float = 60.0) -> None:
        self.wait_for("disarmed", "True", lambda: not self.vehicle.armed, bool, timeout, error=WaitDisarmedTimeout)

    def wait_armable(self, timeout: float = 60.0) -> None:
        """Wait until the vehicle's health allows arming: DroneKit ``is_armable`` (boot done, GPS fix, EKF
        position estimate) where the vehicle reports its EKF, else a 3D GPS fix."""
        with self.vehicle.armable_telemetry():
            self.wait_for("armable", "True", self.armable, bool, timeout, error=WaitArmableTimeout)

    # --- telemetry, named MESSAGE.field with unit and frame ----------------------------------------------

    def altitude(self, relative: bool = True) -> float | None:
        """m: GLOBAL_POSITION_INT.relative_alt (above home) or .alt (AMSL)."""
        gpi = self.vehicle.latest("GLOBAL_POSITION_INT")
        return None if gpi is None else (gpi.relative_alt if relative else gpi.alt) / 1000.0

    def heading(self) -> float | None:
        """deg 0..360: VFR_HUD.heading."""
        hud = self.vehicle.latest("VFR_HUD")
        return None if hud is None else float(hud.heading)

    def groundspeed(self) -> float | None:
        """m/s: VFR_HUD.groundspeed."""
        hud = self.vehicle.latest("VFR_HUD")
        return None if hud is None else float(hud.groundspeed)

    def climb_rate(self) -> float | None:
        """m/s, up positive: VFR_HUD.climb."""
        hud = self.vehicle.latest("VFR_HUD")
        return None if hud is None else float(hud.climb)

    def thrust(self) -> float | None:
        """0..1: VFR_HUD.throttle / 100."""
        hud = self.vehicle.latest("VFR_HUD")
        return None if hud is None else hud.throttle / 100.0

    def attitude_deg(self) -> tuple[float, float, float] | None:
        """(roll, pitch, yaw) deg: ATTITUDE."""
        att = self.vehicle.latest("ATTITUDE")
        return None if att is None else (math.degrees(att.roll), math.degrees(att.pitch), math.degrees(att.yaw))

    def yaw_rate(self) -> float | None:
        """deg/s, clockwise positive: ATTITUDE.yawspeed."""
        att = self.vehicle.latest("ATTITUDE")
        return None if att is None else math.degrees(att.yawspeed)

    def velocity_ned(self) -> tuple[float, float, float] | None:
        """m/s NED: GLOBAL_POSITION_INT.vx, vy, vz."""
        gpi = self.vehicle.latest("GLOBAL_POSITION_INT")
        return None if gpi is None else (gpi.vx / 100.0, gpi.vy / 100.0, gpi.vz / 100.0)

    def ground_velocity(self) -> float | None:
        """m/s, horizontal: GLOBAL_POSITION_INT.vx, vy (the EKF's, not VFR_HUD's blend with airspeed)."""
        vel = self.velocity_ned()
        return None if vel is None else math.hypot(vel[0], vel[1])

    def forward_speed(self) -> float | None:
        """m/s along the nose (body x), from GLOBAL_POSITION_INT velocity and ATTITUDE.yaw."""
        vel, att = self.velocity_ned(), self.vehicle.latest("ATTITUDE")
        if vel is None or att is None:
            return None
        return vel[0] * math.cos(att.yaw) + vel[1] * math.sin(att.yaw)

    def position(self) -> tuple[float, float] | None:
        """(lat, lon) deg: GLOBAL_POSITION_INT."""
        gpi = self.vehicle.latest("GLOBAL_POSITION_INT")
        return None if gpi is None else (gpi.lat / 1e7, gpi.lon / 1e7)

    def mode_name(self) -> str:
        return self.vehicle.mode.name if self.vehicle.mode else ""

    def armable(self) -> bool:
        v = self.vehicle
        if v.latest("EKF_STATUS_REPORT") is not None:
            return bool(v.is_armable)
        gps = v.latest("GPS_RAW_INT")
        return v.mode is not None and v.mode.name != "INITIALISING" and gps is not None and gps.fix_type >= 3

    # --- MAVLink helpers the verbs are built of ------------------------------------------------------------

    def command(self, verb: str, args: dict[str, Any], command: int, *params: float) -> None:
        """COMMAND_LONG; raise :class:`ActionError` (result name, verb, args, STATUSTEXT) unless ACCEPTED."""
        self._check(verb, args, lambda: self.vehicle.command_long(command, *params))

    def command_at(self, verb: str, args: dict[str, Any], command: int, params: tuple[float, float, float, float],
                   lat: float, lon: float, altitude_rel: float) -> None:
        """COMMAND_INT at (lat, lon, m above home); raise :class:`ActionError` unless ACCEPTED."""
        self._check(verb, args, lambda: self.vehicle.command_int(command, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                                                 params, lat, lon, altitude_rel))

    def _check(self, verb: str, args: dict[str, Any], send: Callable[[], int]) -> None:
        seen = self.vehicle.statustext_count
        result = send()
        if result != mavlink.MAV_RESULT_ACCEPTED:
            name = "NO_ACK" if result < 0 else result_name(result)
            # the reason (e.g. "PreArm: ...") often follows the ACK: give it one vehicle tick to arrive
            self.vehicle.advance_to(self.vehicle.vehicle_time() + WAIT_STEP)
            raise ActionError(name, verb, args, "; ".join(self.vehicle.statustexts_since(seen)))

    def set_mode(self, verb: str, mode: str) -> None:
        """MAV_CMD_DO_SET_MODE to the custom mode ``mode``; refused -> :class:`ActionError`."""
        if self.mode_name() == mode:
            return
        self.command(verb, {"mode": mode}, mavlink.MAV_CMD_DO_SET_MODE,
                     mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, self.vehicle.mode_number(mode))
        self._held = None  # what the old mode held means nothing in the new one

    def arm_motors(self, verb: str, arm: bool, force: bool = False) -> None:
        self.command(verb, {"arm": arm, "force": force}, mavlink.MAV_CMD_COMPONENT_ARM_DISARM,
                     1 if arm else 0, 21196 if force else 0)

    def send_velocity(self, north: float, east: float, down: float, yaw_rate_deg: float = 0.0,
                      body_frame: bool = False) -> None:
        """SET_POSITION_TARGET_LOCAL_NED, velocity (m/s) and yaw rate (deg/s, clockwise positive) only; in
        the body frame x is along the nose. The yaw rate is always given so that GUIDED does not turn the
        nose into the direction of travel (which would flip a body-frame velocity)."""
        m = mavlink
        mask = (m.POSITION_TARGET_TYPEMASK_X_IGNORE | m.POSITION_TARGET_TYPEMASK_Y_IGNORE
                | m.POSITION_TARGET_TYPEMASK_Z_IGNORE | m.POSITION_TARGET_TYPEMASK_AX_IGNORE
                | m.POSITION_TARGET_TYPEMASK_AY_IGNORE | m.POSITION_TARGET_TYPEMASK_AZ_IGNORE
                | m.POSITION_TARGET_TYPEMASK_YAW_IGNORE)
        frame = m.MAV_FRAME_BODY_OFFSET_NED if body_frame else m.MAV_FRAME_LOCAL_NED
        self.vehicle.send_mavlink(self.vehicle.message_factory.set_position_target_local_ned_encode(
            0, 0, 0, frame, mask, 0, 0, 0, north, east, down, 0, 0, 0, 0, math.radians(yaw_rate_deg)))

    def send_position(self, lat: float, lon: float, altitude_rel: float) -> None:
        """SET_POSITION_TARGET_GLOBAL_INT, position only, altitude above home (m)."""
        m = mavlink
        mask = (m.POSITION_TARGET_TYPEMASK_VX_IGNORE | m.POSITION_TARGET_TYPEMASK_VY_IGNORE
                | m.POSITION_TARGET_TYPEMASK_VZ_IGNORE | m.POSITION_TARGET_TYPEMASK_AX_IGNORE
                | m.POSITION_TARGET_TYPEMASK_AY_IGNORE | m.POSITION_TARGET_TYPEMASK_AZ_IGNORE
                | m.POSITION_TARGET_TYPEMASK_YAW_IGNORE | m.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)
        self.vehicle.send_mavlink(self.vehicle.message_factory.set_position_target_global_int_encode(
            0, 0, 0, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mask, int(lat * 1e7), int(lon * 1e7), altitude_rel,
            0, 0, 0, 0, 0, 0, 0, 0))

    def send_attitude(self, roll_deg: float, pitch_deg: float, yaw_deg: float, thrust: float = 0.5) -> None:
        """SET_ATTITUDE_TARGET, attitude quaternion and thrust (ArduCopter GUIDED: 0.5 = hold the climb rate
        at zero), body rates ignored."""
        q = QuaternionBase([math.radians(roll_deg), math.radians(pitch_deg), math.radians(yaw_deg)]).q
        mask = (mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
                | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE)
        self.vehicle.send_mavlink(self.vehicle.message_factory.set_attitude_target_encode(
            0, 0, 0, mask, [float(x) for x in q], 0, 0, 0, thrust))

    def send_sticks(self, roll: int = RC_CENTRE, pitch: int = RC_CENTRE, throttle: int = RC_CENTRE,
                    yaw: int = RC_CENTRE) -> None:
        """RC_CHANNELS_OVERRIDE of channels 1-4 (PWM us); the others are left to the radio."""
        self.vehicle.send_mavlink(self.vehicle.message_factory.rc_channels_override_encode(
            0, 0, roll, pitch, throttle, yaw, *([RC_IGNORE] * 4), *([RC_IGNORE] * 10)))

    def offset_position(self, distance: float, bearing_deg: float) -> tuple[float, float]:
        """(lat, lon) ``distance`` m from here along ``bearing_deg`` (flat earth, fine for < 1 km)."""
        here = self.position()
        if here is None:
            raise RuntimeError("no GLOBAL_POSITION_INT received yet")
        return self.offset_from(here[0], here[1], distance, bearing_deg)

    @staticmethod
    def offset_from(lat: float, lon: float, distance: float, bearing_deg: float) -> tuple[float, float]:
        """(lat, lon) ``distance`` m from (lat, lon) along ``bearing_deg`` (flat earth, fine for < 1 km)."""
        d_north = distance * math.cos(math.radians(bearing_deg))
        d_east = distance * math.sin(math.radians(bearing_deg))
        return (lat + math.degrees(d_north / EARTH_RADIUS),
                lon + math.degrees(d_east / (EARTH_RADIUS * math.cos(math.radians(lat)))))

    def distance_to(self, lat: float, lon: float) -> float | None:
        """m, horizontal, from here to (lat, lon)."""
        here = self.position()
        if here is None:
            return None
        d_north = math.radians(lat - here[0]) * EARTH_RADIUS
        d_east = math.radians(lon - here[1]) * EARTH_RADIUS * math.cos(math.radians(here[0]))
        return math.hypot(d_north, d_east)

    def parameter(self, name: str, default: float) -> float:
        value = self.vehicle.parameters.get(name)
        return default if value is None else float(value)
