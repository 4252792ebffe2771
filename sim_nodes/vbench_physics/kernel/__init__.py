"""Compiled quarter-car kernel (numba): suspension forces, actuator, tyre, Runge-Kutta stepping.

Pure numerics, no ROS, no I/O. One module per concern, each importing only those above it:

* :mod:`.layout`: suspension kinds, the state vector and the parameter, trace and metrics
  columns (plain constants, no numba).
* :mod:`.end_stops`, :mod:`.hp_strut`, :mod:`.air_chambers`: the suspension force laws.
* :mod:`.quarter_car`: the suspension per kind (the linear law inline), tyre, actuator and the
  state derivatives.
* :mod:`.stepping`: the Bogacki-Shampine step and its substeps.
* :mod:`.runs`: the entry points (one lockstep sample, a full trace, batch metrics).

The small force laws are ``inline="always"`` (numba copies them into their caller before
LLVM sees it). The step's stages, the state derivatives and the per-kind suspension dispatch
are not: inlined, the three-stage step copied the dispatch into every stage, and a cold compile
of every entry point took 213 s; compiled once each and called, 15 s, with results bit-identical
(``tests/bench/bench_compile.py``), the step about as fast (200 s of hp_original 81 -> 93 ms,
air_spring 173 ms either way, best of 5). numba caches each function
under its own file only: a change to a helper in another module does not invalidate a caller
that inlined it (numba's documented limitation), so after editing any module here clear numba's
cache (``NUMBA_CACHE_DIR``, or the ``__pycache__`` folders) before trusting a run.
"""
