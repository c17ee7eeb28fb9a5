# Cython declarations of world.py (setup.py compiles the module with them; the .py runs as it is without).
cimport cython


cdef class Wind:
    cdef public object rng
    cdef public double turb_n, turb_e, turb_d, gust_n, gust_e, next_gust, gust_end
    @cython.locals(to_rad=double, n=double, e=double, a=double, s=double, heading=double, strength=double)
    cpdef tuple update(self, double t, double speed, double from_deg, double turbulence, bint gusts, double dt=*)

cdef tuple OCV_SOC, OCV_CELL
cdef double RESISTANCE
cdef int CELLS

cdef class Battery:
    cdef public double idle_current, capacity_ah, full_voltage, consumed_ah, current, voltage
    cpdef void reset(self, double capacity_ah, double full_voltage)
    cpdef double soc(self)
    @cython.locals(soc=double, cell=double, ocv=double, s0=double, v0=double, s1=double, v1=double, i=Py_ssize_t)
    cpdef void step(self, double current, double dt)
