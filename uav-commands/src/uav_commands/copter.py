"""ArduCopter: one verb per flight event of the UAV behavioural profile (Contract 3)."""

from __future__ import annotations

import math

from uav_commands.commands import RC_CENTRE, CommandSet, Completion, flight_event
from uav_commands.observer import wrap_180
from pymavlink import mavutil

mavlink = mavutil.mavlink

TAKEOFF_ALTITUDE = 10.0
"""m above home that Takeoff climbs to."""
TAKEOFF_TOLERANCE = 0.5
"""m: Takeoff is done within this of its altitude."""
CLIMB_RATE = 1.0
"""m/s of IncreaseAltitude / DecreaseAltitude."""
MOVE_SPEED = 3.0
"""m/s along the nose of MoveForward / MoveBackward, and of the forward motion while turning."""
TURN_RATE = 30.0
"""deg/s of TurnLeft / TurnRight."""
THROTTLE_STEP = 200
"""PWM us above or below the centred throttle stick for IncreaseThrust / DecreaseThrust."""
THRUST_CHANGE = 0.05
"""VFR_HUD throttle fraction a thrust event must move from where it started."""
MIN_SPEED = 1.0
"""m/s under which the speed events do not set the target."""
ATTITUDE_STEP = 10.0
"""deg of roll / pitch of ChangeRoll / ChangePitch."""
YAW_STEP = 45.0
"""deg of heading change of ChangeYaw."""
ATTITUDE_TOLERANCE = 3.0
VELOCITY_STEP = 2.0
"""m/s added along the nose by ChangeVelocity."""
GOTO_DISTANCE = 20.0
"""m ahead along the heading that GotoLocation flies to."""
GOTO_ACCURACY = 2.0
LAND_SPEED = 0.5
"""m/s, ArduCopter's LAND_SPEED default: the land and RTL timeouts allow for it."""
STILL_SPEED = 0.5
"""m/s of groundspeed under which a holding mode counts as holding."""
FLIP_ROLL = 90.0
"""deg of roll a flip must pass."""


class CopterCommands(CommandSet):
    """Flight events of ArduCopter, each entering the mode of its docstring."""

    vehicle_kind = "ArduCopter"

    def __init__(self, vehicle):
        super().__init__(vehicle)
        self.takeoff_altitude = TAKEOFF_ALTITUDE

    # --- arming and the ground ---------------------------------------------------------------------------

    @flight_event("Arm")
    def arm(self, timeout: float = 60.0) -> Completion:
        """GUIDED, then arm. Precondition: on the ground, disarmed; waits (vehicle time) for the vehicle to be
        healthy enough to arm before asking."""
        self.wait_armable(timeout)
        self.set_mode("Arm", "GUIDED")
        self.arm_motors("Arm", True)
        return Completion("armed", lambda: bool(self.vehicle.armed), 5.0, reads=("HEARTBEAT",))

    @flight_event("Takeoff")
    def takeoff(self, altitude: float | None = None) -> Completion:
        """MAV_CMD_NAV_TAKEOFF in GUIDED to ``altitude`` m above home (default :data:`TAKEOFF_ALTITUDE`).
        Precondition: armed in GUIDED on the ground."""
        altitude = self.takeoff_altitude if altitude is None else altitude
        if altitude <= 0:
            raise ValueError(f"take-off altitude must be > 0 m, got {altitude}")
        self.set_mode("Takeoff", "GUIDED")
        self.command("Takeoff", {"altitude": altitude}, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, altitude)
        return Completion(f"altitude {altitude:.1f}±{TAKEOFF_TOLERANCE} m above home",
                          lambda: abs((self.altitude() or 0.0) - altitude) <= TAKEOFF_TOLERANCE,
                          timeout=20.0 + altitude / CLIMB_RATE, reads=("GLOBAL_POSITION_INT",))

    @flight_event("Land")
    def land(self) -> Completion:
        """LAND: descend where it is, touch down, and disarm. Precondition: armed."""
        self.set_mode("Land", "LAND")
        return Completion("landed and disarmed", lambda: not self.vehicle.armed,
                          timeout=30.0 + (self.altitude() or 0.0) / LAND_SPEED, reads=("HEARTBEAT",))

    @flight_event("ReturnToLaunch")
    def return_to_launch(self) -> Completion:
        """RTL: climb to RTL_ALT, fly home, land and disarm. Precondition: armed, flying, home set."""
        self.set_mode("ReturnToLaunch", "RTL")
        home = self.vehicle.latest("HOME_POSITION")
        distance = self.distance_to(home.latitude / 1e7, home.longitude / 1e7) if home else None
        speed = self.parameter("RTL_SPEED", 0.0) / 100.0 or self.parameter("WPNAV_SPEED", 1000.0) / 100.0
        rtl_alt = self.parameter("RTL_ALT", 1500.0) / 100.0
        timeout = 60.0 + (distance or 100.0) / speed + max(rtl_alt, self.altitude() or 0.0) / LAND_SPEED
        return Completion("home, landed and disarmed", lambda: not self.vehicle.armed, timeout, reads=("HEARTBEAT",))

    # --- vertical --------------------------------------------------------------------------------------

    @flight_event("IncreaseAltitude")
    def increase_altitude(self, rate: float = CLIMB_RATE) -> Completion:
        """GUIDED, vertical velocity ``rate`` m/s up, no horizontal motion. Precondition: flying."""
        return self._vertical("IncreaseAltitude", rate)

    @flight_event("DecreaseAltitude")
    def decrease_altitude(self, rate: float = CLIMB_RATE) -> Completion:
        """GUIDED, vertical velocity ``rate`` m/s down, no horizontal motion. Precondition: flying."""
        return self._vertical("DecreaseAltitude", -rate)

    def _vertical(self, verb: str, climb: float) -> Completion:
        if climb == 0:
            raise ValueError(f"{verb}: rate must be non-zero")
        self.set_mode(verb, "GUIDED")
        refresh = lambda: self.send_velocity(0.0, 0.0, -climb)  # noqa: E731 - GUIDED drops it after 3 s
        refresh()
        return Completion(f"climb rate {climb:+.1f}±{0.2 * abs(climb):.1f} m/s",
                          lambda: abs((self.climb_rate() or 0.0) - climb) <= 0.2 * abs(climb), 10.0, refresh,
                          reads=("VFR_HUD",))

    @flight_event("HoldAltitude")
    def hold_altitude(self) -> Completion:
        """ALT_HOLD with the throttle stick centred (RC override): hold the current altitude. Precondition:
        armed; flying to hold anything."""
        self.send_sticks()
        self.set_mode("HoldAltitude", "ALT_HOLD")
        return Completion("climb rate 0±0.3 m/s in ALT_HOLD",
                          lambda: self.mode_name() == "ALT_HOLD" and abs(self.climb_rate() or 0.0) <= 0.3,
                          10.0, self.send_sticks, reads=("HEARTBEAT", "VFR_HUD"))

    @flight_event("IncreaseThrust")
    def increase_thrust(self) -> Completion:
        """STABILIZE with the throttle stick :data:`THROTTLE_STEP` above centre (manual throttle: more thrust
        than hover). Precondition: flying."""
        return self._thrust("IncreaseThrust", +1)

    @flight_event("DecreaseThrust")
    def decrease_thrust(self) -> Completion:
        """STABILIZE with the throttle stick :data:`THROTTLE_STEP` below centre (less thrust than hover).
        Precondition: flying."""
        return self._thrust("DecreaseThrust", -1)

    def _thrust(self, verb: str, sign: int) -> Completion:
        start = self.thrust() or 0.0
        sticks = lambda: self.send_sticks(throttle=RC_CENTRE + sign * THROTTLE_STEP)  # noqa: E731
        sticks()
        self.set_mode(verb, "STABILIZE")
        want = start + sign * THRUST_CHANGE
        return Completion(f"thrust {'above' if sign > 0 else 'below'} {want:.2f}",
                          lambda: sign * ((self.thrust() or 0.0) - want) >= 0, 5.0, sticks, reads=("VFR_HUD",))

    # --- holding -----------------------------------------------------------------------------------------

    @flight_event("HoldPosition")
    def hold_position(self) -> Completion:
        """POSHOLD with sticks centred: brake and hold position and altitude. Precondition: flying."""
        return self._hold("HoldPosition", "POSHOLD")

    @flight_event("Loiter")
    def loiter(self) -> Completion:
        """LOITER with sticks centred: hold position and altitude. Precondition: flying."""
        return self._hold("Loiter", "LOITER")

    def _hold(self, verb: str, mode: str) -> Completion:
        self.send_sticks()
        self.set_mode(verb, mode)
        return Completion(f"groundspeed below {STILL_SPEED} m/s in {mode}",
                          lambda: self.mode_name() == mode and (self.groundspeed() or 0.0) < STILL_SPEED,
                          15.0, self.send_sticks, reads=("HEARTBEAT", "VFR_HUD"))

    @flight_event("FlyCircle")
    def fly_circle(self) -> Completion:
        """CIRCLE with sticks centred: circle a centre CIRCLE_RADIUS ahead at CIRCLE_RATE. Precondition:
        flying."""
        radius = self.parameter("CIRCLE_RADIUS", 1000.0) / 100.0
        rate = self.parameter("CIRCLE_RATE", 20.0)
        speed = radius * math.radians(abs(rate))
        self.send_sticks()
        self.set_mode("FlyCircle", "CIRCLE")
        return Completion(f"circling at {0.8 * speed:.1f} m/s or more (radius {radius:.0f} m, {rate:.0f} deg/s)",
                          lambda: self.mode_name() == "CIRCLE" and (self.groundspeed() or 0.0) >= 0.8 * speed,
                          20.0 + 2 * radius, self.send_sticks, reads=("HEARTBEAT", "VFR_HUD"))

    # --- horizontal ----------------------------------------------------------------------------------------

    @flight_event("MoveForward")
    def move_forward(self, speed: float = MOVE_SPEED) -> Completion:
        """GUIDED, body-frame velocity ``speed`` m/s along the nose, heading held. Precondition: flying."""
        return self._move("MoveForward", speed)

    @flight_event("MoveBackward")
    def move_backward(self, speed: float = MOVE_SPEED) -> Completion:
        """GUIDED, body-frame velocity ``speed`` m/s tail first, heading held. Precondition: flying."""
        return self._move("MoveBackward", -speed)

    def _move(self, verb: str, forward: float) -> Completion:
        self.set_mode(verb, "GUIDED")
        refresh = lambda: self.send_velocity(forward, 0.0, 0.0, 0.0, body_frame=True)  # noqa: E731
        refresh()
        return Completion(f"speed along the nose {forward:+.1f}±{0.2 * abs(forward):.1f} m/s",
                          lambda: abs((self.forward_speed() or 0.0) - forward) <= 0.2 * abs(forward),
                          15.0, refresh, reads=("GLOBAL_POSITION_INT", "ATTITUDE"))

    @flight_event("TurnLeft")
    def turn_left(self, rate: float = TURN_RATE) -> Completion:
        """GUIDED, yaw ``rate`` deg/s anticlockwise while moving forward. Precondition: flying."""
        return self._turn("TurnLeft", -rate)

    @flight_event("TurnRight")
    def turn_right(self, rate: float = TURN_RATE) -> Completion:
        """GUIDED, yaw ``rate`` deg/s clockwise while moving forward. Precondition: flying."""
        return self._turn("TurnRight", rate)

    def _turn(self, verb: str, yaw_rate: float) -> Completion:
        self.set_mode(verb, "GUIDED")
        refresh = lambda: self.send_velocity(MOVE_SPEED, 0.0, 0.0, yaw_rate, body_frame=True)  # noqa: E731
        refresh()
        return Completion(f"yaw rate {yaw_rate:+.0f}±{0.3 * abs(yaw_rate):.0f} deg/s",
                          lambda: abs((self.yaw_rate() or 0.0) - yaw_rate) <= 0.3 * abs(yaw_rate), 10.0, refresh,
                          reads=("ATTITUDE",))

    @flight_event("GotoLocation")
    def goto_location(self, distance: float = GOTO_DISTANCE) -> Completion:
        """GUIDED, fly to the point ``distance`` m ahead along the heading, at the current altitude.
        Precondition: flying."""
        self.set_mode("GotoLocation", "GUIDED")
        lat, lon = self.offset_position(distance, self.heading() or 0.0)
        altitude = self.altitude() or self.takeoff_altitude
        self.send_position(lat, lon, altitude)
        speed = self._speed_target or self.parameter("WPNAV_SPEED", 1000.0) / 100.0
        return Completion(f"within {GOTO_ACCURACY} m of {lat:.7f}, {lon:.7f}",
                          lambda: (self.distance_to(lat, lon) or math.inf) <= GOTO_ACCURACY,
                          20.0 + distance / speed, reads=("GLOBAL_POSITION_INT",))

    # --- speed and attitude --------------------------------------------------------------------------------

    def _next_speed(self, verb: str, step: float) -> float:
        """From the last target, or WPNAV_SPEED before any, never under :data:`MIN_SPEED`; the mode is kept."""
        current = self._speed_target or self.parameter("WPNAV_SPEED", 1000.0) / 100.0
        return max(MIN_SPEED, current + step)

    @flight_event("ChangeRoll")
    def change_roll(self, roll: float = ATTITUDE_STEP) -> Completion:
        """GUIDED attitude target (SET_ATTITUDE_TARGET): roll ``roll`` deg, level pitch, heading kept, climb
        rate zero. Precondition: flying."""
        return self._attitude("ChangeRoll", roll=roll)

    @flight_event("ChangePitch")
    def change_pitch(self, pitch: float = -ATTITUDE_STEP) -> Completion:
        """GUIDED attitude target: pitch ``pitch`` deg (negative: nose down), level roll, heading kept.
        Precondition: flying."""
        return self._attitude("ChangePitch", pitch=pitch)

    @flight_event("ChangeYaw")
    def change_yaw(self, change: float = YAW_STEP) -> Completion:
        """GUIDED attitude target: level, heading ``change`` deg clockwise of the current one. Precondition:
        flying."""
        return self._attitude("ChangeYaw", yaw_change=change)

    def _attitude(self, verb: str, roll: float = 0.0, pitch: float = 0.0, yaw_change: float = 0.0) -> Completion:
        self.set_mode(verb, "GUIDED")
        now = self.attitude_deg() or (0.0, 0.0, 0.0)
        yaw = wrap_180(now[2] + yaw_change)
        refresh = lambda: self.send_attitude(roll, pitch, yaw)  # noqa: E731 - GUIDED drops it after 3 s
        refresh()

        def reached() -> bool:
            att = self.attitude_deg()
            return att is not None and all(abs(wrap_180(a - b)) <= ATTITUDE_TOLERANCE
                                           for a, b in zip(att, (roll, pitch, yaw)))
        return Completion(f"attitude roll {roll:.0f} pitch {pitch:.0f} yaw {yaw:.0f} ±{ATTITUDE_TOLERANCE:.0f} deg",
                          reached, 10.0, refresh, reads=("ATTITUDE",))

    @flight_event("ChangeVelocity")
    def change_velocity(self, change: float = VELOCITY_STEP) -> Completion:
        """GUIDED velocity target: the current velocity plus ``change`` m/s along the nose, heading held.
        Precondition: flying."""
        self.set_mode("ChangeVelocity", "GUIDED")
        vel = self.velocity_ned() or (0.0, 0.0, 0.0)
        yaw = math.radians((self.attitude_deg() or (0.0, 0.0, 0.0))[2])
        target = (vel[0] + change * math.cos(yaw), vel[1] + change * math.sin(yaw))
        refresh = lambda: self.send_velocity(target[0], target[1], 0.0, 0.0)  # noqa: E731
        refresh()

        def reached() -> bool:
            v = self.velocity_ned()
            return v is not None and math.hypot(v[0] - target[0], v[1] - target[1]) <= 0.5
        return Completion(f"velocity north {target[0]:.1f} east {target[1]:.1f} ±0.5 m/s", reached, 15.0, refresh,
                          reads=("GLOBAL_POSITION_INT",))

    @flight_event("Flip")
    def flip(self) -> Completion:
        """FLIP from ALT_HOLD (ArduCopter flips only from ACRO, STABILIZE or ALT_HOLD), throttle centred; the
        vehicle rolls 360 deg and returns to ALT_HOLD. Precondition: flying, level, high enough to recover."""
        self.send_sticks()
        self.set_mode("Flip", "ALT_HOLD")
        self.vehicle.max_abs_roll = 0.0
        self.set_mode("Flip", "FLIP")
        return Completion(f"rolled past {FLIP_ROLL:.0f} deg and back in ALT_HOLD",
                          lambda: self.vehicle.max_abs_roll >= FLIP_ROLL and self.mode_name() == "ALT_HOLD",
                          10.0, self.send_sticks, reads=("ATTITUDE", "HEARTBEAT"))
