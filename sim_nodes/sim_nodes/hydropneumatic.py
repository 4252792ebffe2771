"""Hydro-pneumatic strut with three orifices and a check valve (paper section 2.2.1).

Reading of the paper (Eqs. 2-4), chosen where it is garbled or inconsistent:

* Areas. ``A_2 = pi d_2^2 / 4`` is the rodless (bore) side and ``A_1 = pi (d_2^2 - d_1^2) / 4``
  the annulus, so ``A_2 - A_1 = pi d_1^2 / 4`` is the rod area. With both chambers at one
  pressure, Eq. 2 gives ``F = P (A_2 - A_1)``, and compressing by ``x`` sends ``(A_2 - A_1) x``
  of oil into the accumulator, which is the volume Eq. 3 uses. This is the usual
  single-accumulator strut.
* Statics. ``P_0 = 12 MPa`` on the rod area carries 11.5 kN, not the 23.5 kN of 2400 kg (and on
  the bore area 37.4 kN): no reading of Table 1 balances the load. We take ``P_0``, ``V_0`` as
  the accumulator's precharge (gas only) and let the levelling valve (8) pump oil in until the
  strut sits at its ride height: the static gas pressure is then set by the load,
  ``P_s = m_s g / A_r + p_atm``, at volume ``V_s = V_0 P_0 / P_s`` (slow, isothermal filling).
  Dynamics are polytropic (Eq. 3, r = 1.4) about ``(P_s, V_s)``. A precharge above ``P_s``
  cannot carry the load and is refused.
* Damping (Eq. 4). Eq. 4 adds a laminar conductance ``pi d^4 / (128 mu L)`` (m^3/(Pa s)) to an
  area ``C_q A_z`` (m^2) and omits the 1/2 of the orifice law. We use the flows it stands for:
  the rodless chamber's flow ``A_2 x'`` passes orifice 4 (thick-walled, turbulent,
  ``Q = C_q A_z sqrt(2 dp / rho)``) in parallel with orifice 6 (slender, laminar, Hagen-
  Poiseuille) behind check valve 5, which opens only in compression (Eq. 4's
  ``(1/2 + sign/2)^2``); the annulus's flow ``A_1 x'`` passes orifice 7 (laminar, both ways).
  ``F = (P_gas - p_atm) A_r + A_2 dp_46 + A_1 dp_7``.
* Not in the paper, assumptions in the YAML: the length of the slender orifices, oil density
  and viscosity (ISO VG 46 near 40 C), and the levelling valve's time constant. Asymmetric
  damping pumps the strut down (jacking) under random input; the levelling valve is modelled
  as a slow integral action on the oil volume, ``dq/dt = A_r c / tau``, which holds the mean
  ride height. End stops at +/- half the 600 mm stroke from the ride height.
"""

from __future__ import annotations

import math

import numpy as np

from bench_nodes.errors import ConfigError
from sim_nodes import kernel

P_ATM_PA = 101_325.0
END_STOP_STIFFNESS_N_PER_M = 5.0e6

SCHEMA = {
    "type": ("hydropneumatic",),
    "piston_rod_diameter_m": (0.005, 0.3),
    "bore_diameter_m": (0.01, 0.5),
    "orifice_4_diameter_m": (1e-4, 0.05),
    "orifice_6_7_diameter_m": (1e-4, 0.05),
    "orifice_6_7_length_m": (1e-3, 0.5),
    "precharge_pressure_pa": (1e5, 1e8),
    "precharge_volume_m3": (1e-5, 0.1),
    "stroke_m": (0.05, 2.0),
    "polytropic_index": (1.0, 1.67),
    "discharge_coefficient": (0.3, 1.0),
    "oil_density_kg_per_m3": (600.0, 1200.0),
    "oil_viscosity_pa_s": (1e-4, 1.0),
    "levelling_time_constant_s": (0.0, 1e4),
}


def areas(values: dict[str, float]) -> tuple[float, float, float]:
    """Bore area A_2, annulus area A_1 and rod area A_r = A_2 - A_1 (m^2)."""
    a2 = math.pi * values["bore_diameter_m"] ** 2 / 4.0
    ar = math.pi * values["piston_rod_diameter_m"] ** 2 / 4.0
    return a2, a2 - ar, ar


def laminar_conductance(values: dict[str, float]) -> float:
    """Hagen-Poiseuille conductance of a slender orifice, pi d^4 / (128 mu L) (m^3/(Pa s))."""
    d = values["orifice_6_7_diameter_m"]
    return math.pi * d**4 / (128.0 * values["oil_viscosity_pa_s"] * values["orifice_6_7_length_m"])


def static_state(values: dict[str, float], sprung_mass_kg: float, g: float) -> tuple[float, float]:
    """Static gas pressure (Pa, absolute) and volume (m^3) once levelled under the load."""
    _, _, ar = areas(values)
    ps = sprung_mass_kg * g / ar + P_ATM_PA
    return ps, values["precharge_volume_m3"] * values["precharge_pressure_pa"] / ps


def check(values: dict[str, float], source: str, sprung_mass_kg: float, g: float) -> None:
    """Physical consistency: a rod narrower than its bore, a precharge that can take the load."""
    if values["piston_rod_diameter_m"] >= 0.95 * values["bore_diameter_m"]:
        raise ConfigError(
            f"suspension file '{source}': key 'piston_rod_diameter_m' must be below 95 % of "
            f"'bore_diameter_m' (a rod cannot be wider than its bore, and needs a wall)"
        )
    ps, _ = static_state(values, sprung_mass_kg, g)
    if values["precharge_pressure_pa"] >= ps:
        raise ConfigError(
            f"suspension file '{source}': key 'precharge_pressure_pa' "
            f"({values['precharge_pressure_pa']:.3g} Pa) must be below the static pressure "
            f"{ps:.3g} Pa that the load needs on this rod"
        )


def pack(values: dict[str, float], vehicle: object) -> tuple[np.ndarray, np.ndarray]:
    """Kernel parameters and initial internal states (levelling oil volume 0)."""
    ms, g = vehicle.sprung_mass_kg, vehicle.gravity_mps2  # type: ignore[attr-defined]
    a2, a1, ar = areas(values)
    ps, vs = static_state(values, ms, g)
    az = math.pi * values["orifice_4_diameter_m"] ** 2 / 4.0
    g_lam = laminar_conductance(values)
    p = np.zeros(kernel.N_PARAM)
    p[kernel.H_A2], p[kernel.H_A1], p[kernel.H_AR] = a2, a1, ar
    p[kernel.H_PS], p[kernel.H_VS], p[kernel.H_R] = ps, vs, values["polytropic_index"]
    p[kernel.H_PATM], p[kernel.H_RHO] = P_ATM_PA, values["oil_density_kg_per_m3"]
    p[kernel.H_K4] = (
        values["discharge_coefficient"] * az * math.sqrt(2.0 / values["oil_density_kg_per_m3"])
    )
    p[kernel.H_G6] = g_lam
    p[kernel.H_G7] = g_lam
    p[kernel.H_TAU] = values["levelling_time_constant_s"]
    tau = values["levelling_time_constant_s"]
    p[kernel.H_ITAU] = 1.0 / tau if tau > 0.0 else 0.0
    p[kernel.H_IG7] = 1.0 / g_lam
    p[kernel.H_CMAX] = values["stroke_m"] / 2.0
    p[kernel.H_KSTOP] = END_STOP_STIFFNESS_N_PER_M
    p[kernel.H_MSG] = ms * g
    return p, np.zeros(2)


def stiffness_eq3(values: dict[str, float], vehicle: object, x_m: float) -> float:
    """Eq. 3 as read here: ``k(x) = r P_s V_s^r A_r^2 / (V_s - A_r x)^(r+1)`` (N/m)."""
    ps, vs = static_state(values, vehicle.sprung_mass_kg, vehicle.gravity_mps2)  # type: ignore[attr-defined]
    _, _, ar = areas(values)
    r = values["polytropic_index"]
    return r * ps * vs**r * ar**2 / (vs - ar * x_m) ** (r + 1.0)
