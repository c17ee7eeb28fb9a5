# Cython declarations of base.py (setup.py compiles the module with them; the .py runs as it is without).
# Vehicle is a C type so that the copter's Copter (vehicle.pxd) can be one: the state every vehicle shares is
# kept in C fields (Python objects, the same values and types as before), the rest, and any attribute a vehicle
# or a test sets later, in the instance dict.
from uav_sim.world cimport Wind

cdef class Vehicle:
    cdef dict __dict__
    cdef public object params, home0, texts, mission, rng, home, steps, rc, rc_override, rc_override_t
    cdef public object wind_vec, home_sent, gcs_seen_t
    cdef public Wind wind
    cdef public double t
    cpdef rc_in(self, ch)
