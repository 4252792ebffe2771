"""The kernel's array layouts: suspension kinds, state, parameter, trace and metrics columns.

State vector ``y`` (SI units, deviations from static equilibrium, up positive):
``[x_s, v_s, x_u, v_u, x_a, v_a, z0, z1]``, sprung mass, unsprung mass, actuator platen, and
two internal states of the suspension (HP: levelling oil volume z0 in m^3; air spring: gas
masses z0, z1 in kg of the main and auxiliary chamber).

The parameter vectors are packed by :func:`vbench_physics.vehicle.pack` (``V_*``) and by each
suspension's ``pack`` (``L_*``, ``H_*``, ``A_*``). No numba here: plain integer constants, which
the compiled code freezes in as it compiles.
"""

from __future__ import annotations

# suspension kinds
LINEAR, HYDROPNEUMATIC, AIR_SPRING = 0, 1, 2
N_STATE = 8
N_K = N_STATE + 1
"""Length of the FSAL derivative array: the state derivatives and the damping decay rate."""
N_PARAM = 24
N_AUX = 5

# vehicle/actuator parameter vector
V_MS, V_MU, V_KT, V_CT, V_G, V_ACT, V_WA, V_ZA, V_STROKE, V_FMAX, V_MP, V_IMS, V_IMU, V_IMP = range(
    14
)
N_VEH = 14

# linear suspension parameters
L_K, L_C = 0, 1
# hydro-pneumatic parameters (see vbench_physics.hydropneumatic.pack)
(
    H_A2,
    H_A1,
    H_AR,
    H_PS,
    H_VS,
    H_R,
    H_PATM,
    H_RHO,
    H_K4,
    H_JLAM,
    H_JTURB,
    H_JMINOR,
    H_JRE,
    H_JFRIC,
    H_CMAX,
    H_KSTOP,
    H_MSG,
    H_ITAU,
    H_RATIO,
    H_O6,
) = range(20)
# air-spring parameters
(
    A_AE,
    A_VM,
    A_VA,
    A_PS,
    A_RHOS,
    A_N,
    A_PATM,
    A_KO,
    A_PEPS,
    A_CMAX,
    A_KSTOP,
    A_MSG,
) = range(12)

# trace outputs per sample
(
    O_XS,
    O_VS,
    O_AS,
    O_XU,
    O_VU,
    O_XA,
    O_VA,
    O_FS,
    O_FT,
    O_FACT,
    O_LIFT,
    O_STOP,
    O_PMAX,
    O_PMIN,
    O_PGAS,
    O_FROD,
    O_REG,
) = range(17)
N_OUT = 17
"""Trace columns: states, forces, flags, then the auxiliaries of the suspension at the sample
(AUX_*): highest and lowest absolute chamber pressure (Pa), gas pressure (Pa), the force in the
strut's rod (N, compression positive, static included) and the flow regime figure (HP: the
largest Reynolds number of orifices 6 and 7; air spring: the downstream/upstream pressure
ratio across the orifice)."""
AUX_PMAX, AUX_PMIN, AUX_PGAS, AUX_FROD, AUX_REG = range(5)


N_RES = 16
"""Columns of :func:`.runs.run_metrics`: n, sum/sumsq of a_s, deflection (x_s - x_u), F_t,
min/max deflection, lift-off and end-stop sample counts, then over the whole run (ramps
included) the highest and lowest chamber pressure, the highest gas pressure (Pa), the highest
rod force (N) and the extreme flow-regime figure (HP: max Reynolds; air: min pressure ratio)."""
