# Cython declarations of vehicle.py (setup.py compiles the module with them; the .py runs as it is without).
# Copter is a C type: its state sits in C fields (Python objects, the same values and types as interpreted; the
# airframe, controllers and battery as their C types, so the loop reads and calls them at C level), and the
# loop's private methods are C methods. Attributes not declared here live in the instance dict.
cimport cython

from uav_sim.maths cimport clamp, sqrt_controller, wrap_pi
from uav_sim.vehicles.base cimport Vehicle
from uav_sim.vehicles.copter.control cimport AttitudeController, Gains, PositionController
from uav_sim.vehicles.copter.physics cimport Airframe
from uav_sim.world cimport Battery

cdef double DT, GRAVITY, LAND_ACCEL_ALPHA

cdef class Copter(Vehicle):
    cdef public Gains gains
    cdef public AttitudeController att
    cdef public PositionController pos
    cdef public Airframe air
    cdef public Battery battery
    cdef public object deep, armed, mode, land_complete, land_timer, crash_timer, disarm_timer, crashed
    cdef public object failsafe_battery, failsafe_gcs, batt_low_since, guided, guided_t, target, att_target
    cdef public object auto_yaw, yaw_fixed, yaw_slew, yaw_rate_cmd, takeoff_goal, takeoff_final, rtl_stage
    cdef public object rtl_stage_t, circle_center, circle_angle, circle_rate, flip_prev, flip_angle, flip_t
    cdef public object rf_stuck_reading, glitch_n, throttle_out, acc_up, accel_ef, fault, wp_speed, speed_up
    cdef public object speed_dn
    @cython.locals(roll=double, pitch=double, yaw=double, wind_n=double, wind_e=double, wind_d=double,
                   world_fd=double, fn=double, fe=double, fd=double, k=double)
    cpdef step(self)
    cpdef est_pos(self)
    cdef _update_glitch(self)
    cdef _throttle_stick(self)
    cdef _pilot_speeds(self)
    cdef _pilot_climb(self, up, dn)
    cdef _pilot_yaw_rate(self)
    cdef _manual_throttle(self)
    @cython.locals(n=double, e=double, alt=double, vn=double, ve=double, climb=double, yaw_rate=double,
                   roll_t=double, pitch_t=double, accel=double, accel_z=double, lim=double, speed=double,
                   fwd=double, right=double, cy=double, sy=double, up=double, dn=double, tilt_cos=double)
    cdef _run_mode(self, double roll, double pitch, double yaw)
    cdef _pilot_z(self, double alt, double climb)
    cdef _auto_yaw(self, double yaw, double travel_n, double travel_e)
    @cython.locals(travel_n=double, travel_e=double, tn=double, te=double, talt=double)
    cdef _run_guided(self, double n, double e, double alt, double vn, double ve, double climb, double yaw,
                     double accel, double accel_z)
    cdef _run_rtl(self, double n, double e, double alt, double yaw, double accel, double accel_z)
    cdef _land_descent(self, double alt)
    cdef _run_circle(self, double n, double e, double yaw)
    cdef _run_flip(self, double roll, double pitch, double yaw)
    cdef _land_detector(self)
    cdef _crash_check(self, double roll, double pitch)
    cdef _auto_disarm(self)
    cdef _gcs_failsafe(self)
    cdef _battery_failsafe(self)
