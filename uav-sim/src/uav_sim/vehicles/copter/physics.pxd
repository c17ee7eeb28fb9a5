# Cython declarations of physics.py (setup.py compiles the module with them; the .py runs as it is without).
cimport cython

from uav_sim.maths cimport quat_from_euler

cdef double DT, GRAVITY, MASS, INERTIA_XX, INERTIA_YY, INERTIA_ZZ, THRUST_MAX, YAW_TORQUE_PER_N
cdef double DRAG_LINEAR, DRAG_QUADRATIC, ROT_DAMPING, IMPACT_TIPOVER_SPEED, GROUND_FRICTION_DECEL
cdef double MOTOR_X0, MOTOR_X1, MOTOR_X2, MOTOR_X3, MOTOR_Y0, MOTOR_Y1, MOTOR_Y2, MOTOR_Y3
cdef double MOTOR_DIR0, MOTOR_DIR1, MOTOR_DIR2, MOTOR_DIR3, MOTOR_LAG, HOVER_OUTPUT, CURRENT_AT_HOVER

cdef class Airframe:
    cdef public double pn, pe, pd, vn, ve, vd, qw, qx, qy, qz, p, q, r, touchdown_speed, fx, fy, fz
    cdef public double r00, r01, r02, r10, r11, r12, r20, r21, r22
    cdef public list motor, motor_health
    cdef public bint on_ground, tipped_over
    cdef public tuple _euler
    cpdef void reset(self, double yaw)
    @cython.locals(w=double, x=double, y=double, z=double)
    cdef void _update_rotation(self)
    cpdef tuple euler(self)
    @cython.locals(m=list)
    cpdef double total_motor_output(self)
    @cython.locals(m=list, h0=double, h1=double, h2=double, h3=double, c0=double, c1=double, c2=double, c3=double,
                   k=double, m0=double, m1=double, m2=double, m3=double, t0=double, t1=double, t2=double, t3=double,
                   t_total=double, tau_x=double, tau_y=double, tau_z=double, an=double, ae=double, ad=double,
                   air=double, drag=double, fn=double, fe=double, fd=double, acc_n=double, acc_e=double,
                   acc_d=double, p=double, q=double, r=double, dp=double, dq=double, dr=double, lift_off=bint,
                   w=double, x=double, y=double, z=double, norm=double, sn=double, se=double, sd=double)
    cpdef void step(self, list motor_cmd, double wind_n, double wind_e, double wind_d)
    @cython.locals(speed=double, scale=double)
    cdef void _ground_friction(self)
    @cython.locals(roll=double, pitch=double, yaw=double)
    cdef void _touch_down(self)

@cython.locals(per_motor=double)
cpdef double battery_current(double motor_output_sum)
