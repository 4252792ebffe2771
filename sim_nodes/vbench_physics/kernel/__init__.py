"""Compiled quarter-car kernel (numba): suspension forces, actuator, tyre, Runge-Kutta stepping.

Pure numerics, no ROS, no I/O. One module per concern, each importing only those above it:

* :mod:`.layout`: suspension kinds, the state vector and the parameter, trace and metrics
  columns (plain constants, no numba).
* :mod:`.end_stops`, :mod:`.hp_strut`, :mod:`.air_chambers`: the suspension force laws.
* :mod:`.quarter_car`: the suspension per kind (the linear law inline), tyre, actuator and the
  state derivatives.
* :mod:`.stepping`: the Bogacki-Shampine step and its substeps.
* :mod:`.runs`: the entry points (one lockstep sample, a full trace, batch metrics).

Every helper is ``inline="always"``: numba inlines it into the entry point that calls it, and
caches each entry point under its own file only. A change to a helper in another module does
not invalidate that cache (numba's documented limitation), so after editing any module here
clear numba's cache (``NUMBA_CACHE_DIR``, or the ``__pycache__`` folders) before trusting a run.
"""
