# Cython declarations of control.py (setup.py compiles the module with them; the .py runs as it is without).
cimport cython

from uav_sim.maths cimport clamp, sqrt_controller, wrap_pi

cdef double DT, GRAVITY, RATE_LIMIT_RP, YAW_RATE_ERROR_FILTER_HZ, ACCEL_Z_ERROR_FILTER_HZ, ACCEL_XY_MAX, OVERSPEED_GAIN_Z
cdef double ACCEL_Z_DOWN_MAX

cdef class Gains:
    cdef public double ang_rll_p, ang_pit_p, ang_yaw_p, yaw_rate_max, angle_max, posxy_p, velxy_p, velxy_i
    cdef public double velxy_d, velxy_imax, posz_p, velz_p, accz_p, accz_i, accz_imax, hover, spin_arm, spin_min
    cdef public double spin_max, yaw_headroom
    cdef public tuple rat_rll, rat_pit, rat_yaw

cdef class RatePid:
    cdef public double integrator, last_error, filtered_error
    cpdef void reset(self)
    @cython.locals(p=double, i=double, d=double, imax=double, alpha=double, derivative=double)
    cpdef double update(self, double error, tuple gains, bint integrate, double error_filter_hz=*)

cdef class AttitudeController:
    cdef public Gains gains
    cdef public RatePid roll_pid, pitch_pid, yaw_pid
    cdef public double yaw_target, angle_error
    cdef public list motor_cmd
    cpdef void reset(self, double yaw)
    @cython.locals(lim=double, e_roll=double, e_pitch=double, e_yaw=double, p_t=double, q_t=double, r_t=double, cr=double, sr=double, cp=double, g=Gains)
    cpdef tuple rates_from_angles(self, double roll_t, double pitch_t, double yaw_rate_ff, bint yaw_hold,
                                  double roll, double pitch, double yaw)
    @cython.locals(roll_in=double, pitch_in=double, yaw_in=double, yaw_lim=double, hi=double, lo=double, shift=double, span=double, g=Gains, out=list, m0=double, m1=double, m2=double, m3=double, m=double, i=int)
    cpdef list mix(self, double throttle, double p_t, double q_t, double r_t, double p, double q, double r,
                   bint integrate)
    @cython.locals(out=list, i=int)
    cpdef list idle(self, double spin)

cdef class PositionController:
    cdef public Gains gains
    cdef public double tn, te, tvn, tve, tan, tae, vi_n, vi_e, last_ve_n, last_ve_e
    cdef public double talt, tclimb, acc_i, acc_err, limit_z, climb_err, taccel_z
    cpdef void reset_xy(self, double n, double e, double vn, double ve)
    @cython.locals(dn=double, de=double, dist=double, want=double, wn=double, we=double)
    cpdef void shape_xy_to(self, double goal_n, double goal_e, double speed, double accel)
    @cython.locals(step=double, dvn=double, dve=double, dv=double)
    cpdef void shape_xy_vel(self, double want_n, double want_e, double accel)
    cpdef void set_xy_target(self, double n, double e, double vn, double ve, double an, double ae)
    @cython.locals(cmd_vn=double, cmd_ve=double, en=double, ee=double, an=double, ae=double, a=double, g=Gains)
    cpdef tuple lean_angles(self, double n, double e, double vn, double ve, double yaw, bint integrate)
    cpdef void reset_z(self, double alt, double climb)
    @cython.locals(err=double, want=double)
    cpdef void shape_z_to(self, double goal_alt, double up, double down, double accel)
    @cython.locals(gain=double, rise=double, fall=double, step=double, lagging=bint)
    cpdef void shape_z_rate(self, double want_climb, double accel, double up=*, double down=*)
    @cython.locals(cmd_climb=double, accel_target=double, err_cmss=double, alpha=double, thr=double, g=Gains)
    cpdef double throttle(self, double alt, double climb, double accel_up, double tilt_cos, bint integrate)

@cython.locals(cy=double, sy=double, fwd=double, right=double, pitch=double, roll=double)
cpdef tuple accel_to_lean(double an, double ae, double yaw)
