# Cython declarations of maths.py (setup.py compiles the module with them; the .py runs as it is without).
cpdef double wrap_pi(double a) noexcept
cpdef double clamp(double v, double lo, double hi) noexcept
cimport cython

@cython.locals(linear=double)
cpdef double sqrt_controller(double error, double p, double accel) noexcept
@cython.locals(cr=double, sr=double, cp=double, sp=double, cy=double, sy=double)
cpdef tuple quat_from_euler(double roll, double pitch, double yaw)
