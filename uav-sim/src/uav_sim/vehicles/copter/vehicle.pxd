# Cython declarations of vehicle.py (setup.py compiles the module with them; the .py runs as it is without).
# Copter extends the Python Vehicle, so its state stays Python objects; what is declared here are the compiled
# maths it calls, called at C level instead of through their Python wrappers (the same functions, the same floats).
from uav_sim.maths cimport clamp, sqrt_controller, wrap_pi
