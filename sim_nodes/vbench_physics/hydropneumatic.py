"""Hydro-pneumatic strut with three orifices and a check valve (paper section 2.2.1).

Reading of the paper (Eqs. 2-4), chosen where it is garbled or inconsistent:

* Areas. ``A_2 = pi d_2^2 / 4`` is the rodless (bore) side and ``A_1 = pi (d_2^2 - d_1^2) / 4``
  the annulus, so ``A_2 - A_1 = pi d_1^2 / 4`` is the rod area A_r. Both chambers connect to one
  accumulator: the rodless chamber through orifice 4 in parallel with check valve 5 and orifice
  6, the annulus through orifice 7. Compressing by ``x`` sends ``A_r x`` of oil into the
  accumulator, the volume Eq. 3 uses. ``F = (P_gas - p_atm) A_r + A_2 dp_46 + A_1 dp_7``.
* Statics, the YAML key ``statics`` (see docs/physics.md):

  - ``load_levelled`` (default). ``P_0``, ``V_0`` are the accumulator's precharge (gas only);
    the height valve (8, Fig. 2) fills oil until the strut sits at its ride height, so the
    static gas pressure is set by the load, ``P_s = m_s g / A_r + p_atm``, at
    ``V_s = V_0 P_0 / P_s`` (slow, isothermal filling). Default because it is how a strut with
    a precharged accumulator and a height valve works, and because it is the only reading in
    which Table 1 carries 2400 kg on one strut (12 MPa on the 35 mm rod carries 11.5 kN, half of
    23.5 kN). Then ``k = r (m_s g)^2 / (P_0 V_0)``: d_1 drops out of the static stiffness.
  - ``static_operating_point`` (Eq. 3 literally). ``P_0``, ``V_0`` are the gas state at the
    static position, so ``k = r P_0 A_r^2 / V_0`` grows as ``d_1^4 / V_0`` (Fig. 6's trends).
    One such strut carries only ``(P_0 - p_atm) A_r``; the load is taken through a lever of
    force ratio ``i = m_s g / ((P_0 - p_atm) A_r)`` (2.07 for Table 1: two struts per corner
    would do the same), the strut moving ``i`` times the wheel travel.
* Orifices (Eq. 4 read as the flows it stands for; Eq. 4 adds a laminar conductance to an
  area and omits the 1/2 of the orifice law). Every orifice is a hole of diameter d and length
  L. Orifice 4 is sharp-edged and thick-walled (a short tube): ``dp = rho Q|Q| / (2 Cq^2 A^2)``
  with the paper's Cq = 0.82, the classical short-tube value (1/Cq^2 = 1.49 velocity heads).
  Orifices 6 and 7 are slender: ``dp = f(Re) (L/d) rho v^2/2 + K rho v^2/2``, wall friction plus
  the entry and exit loss. f is Darcy's: 64/Re (Hagen-Poiseuille, so the friction term is
  ``128 mu L Q / (pi d^4)``) up to Re 2300, Blasius ``0.3164 Re^-0.25`` above 4000 (smooth
  tube, valid to 1e5), linear in Re between. K (key ``orifice_minor_loss_coefficient``) defaults
  to 1.5: a sharp-edged entrance 0.5 plus the exit into a large chamber 1.0 (Idelchik,
  Handbook of Hydraulic Resistance, 3rd ed., diagrams 3-1 and 4-1; the same values in
  White, Fluid Mechanics, table 6.5). With K >= 1 no law gives less than the jet's dynamic
  pressure ``rho v^2 / 2`` at any flow. Check valve 5 opens only in compression (Eq. 4's
  ``(1/2 + sign/2)^2``), with no cracking pressure.
* Validity reported by the kernel: chamber pressures (rating, cavitation), the gas ratio to
  the precharge, the rod force (Euler buckling) and the largest Reynolds number of orifices 6
  and 7 (Blasius holds to 1e5). See :func:`limit_report`.
* Levelling during a run: the height valve 8 is an on-off valve (Fig. 2), closed while the
  bench plays a road, so ``levelling_time_constant_s: 0`` (no levelling) is the shipped value.
  A positive value models a slow integral action ``dq/dt = A_r c / tau`` for studies of an
  automatic levelling system. End stops at +/- half the 600 mm stroke from the ride height.
* Not in the paper, assumptions in the YAML: the slender orifices' length, oil density and
  viscosity (ISO VG 46 near 40 C), K, and the hardware limits (rating, pin length, safety
  factor, accumulator ratio, cavitation floor), each with its basis in the YAML.
"""

from __future__ import annotations

import math

import numpy as np

from vbench_core.errors import ConfigError
from vbench_physics.kernel import layout

P_ATM_PA = 101_325.0
END_STOP_STIFFNESS_N_PER_M = 5.0e6
STATICS = ("load_levelled", "static_operating_point")

SCHEMA = {
    "type": ("hydropneumatic",),
    "statics": STATICS,
    "piston_rod_diameter_m": (0.005, 0.3),
    "bore_diameter_m": (0.01, 0.5),
    "orifice_4_diameter_m": (1e-4, 0.05),
    "orifice_6_7_diameter_m": (1e-4, 0.05),
    "orifice_6_7_length_m": (1e-3, 0.5),
    "orifice_minor_loss_coefficient": (1.0, 3.0),
    "precharge_pressure_pa": (1e5, 1e8),
    "precharge_volume_m3": (1e-5, 0.1),
    "stroke_m": (0.05, 2.0),
    "polytropic_index": (1.0, 1.67),
    "discharge_coefficient": (0.3, 1.0),
    "oil_density_kg_per_m3": (600.0, 1200.0),
    "oil_viscosity_pa_s": (1e-4, 1.0),
    "levelling_time_constant_s": (0.0, 1e4),
    "rated_pressure_pa": (1e6, 1e8),
    "rod_pin_length_m": (0.05, 5.0),
    "rod_extension_m": (0.0, 5.0),
    "tube_allowable_stress_pa": (5e7, 1e9),
    "rod_youngs_modulus_pa": (1e10, 5e11),
    "buckling_safety_factor": (1.0, 10.0),
    "accumulator_max_pressure_ratio": (1.0, 10.0),
    "cavitation_floor_pa": (0.0, 1e6),
}
OPTIONAL = {
    "statics": "load_levelled",
    "orifice_minor_loss_coefficient": 1.5,
    "levelling_time_constant_s": 0.0,
    "rod_youngs_modulus_pa": 210e9,
    "tube_allowable_stress_pa": 160e6,
    "buckling_safety_factor": 3.0,
    "accumulator_max_pressure_ratio": 4.0,
    "cavitation_floor_pa": 1.0e5,
}
"""Defaults of the keys a user's file may leave out (the shipped files state every key)."""

RE_VALID_MAX = 1.0e5
"""Largest Reynolds number of the slender-orifice law (Blasius' range)."""


def areas(values: dict[str, float]) -> tuple[float, float, float]:
    """Bore area A_2, annulus area A_1 and rod area A_r = A_2 - A_1 (m^2)."""
    a2 = math.pi * values["bore_diameter_m"] ** 2 / 4.0
    ar = math.pi * values["piston_rod_diameter_m"] ** 2 / 4.0
    return a2, a2 - ar, ar


def slender_coefficients(values: dict[str, float]) -> dict[str, float]:
    """Coefficients of the slender-orifice law for flow Q (m^3/s), see kernel.hp_strut.slender_dp:
    ``lam`` (Pa s/m^3, Hagen-Poiseuille 128 mu L / (pi d^4)), ``turb`` (Blasius, Pa (s/m^3)^1.75),
    ``minor`` (K rho / (2 A^2), Pa s^2/m^6), ``re`` (Reynolds number per m^3/s) and ``fric``
    ((L/d) rho / (2 A^2), so that the friction drop is ``fric f Q^2``)."""
    d, L = values["orifice_6_7_diameter_m"], values["orifice_6_7_length_m"]
    rho, mu = values["oil_density_kg_per_m3"], values["oil_viscosity_pa_s"]
    a = math.pi * d * d / 4.0
    fric = (L / d) * rho / (2.0 * a * a)
    re = rho * d / (a * mu)
    return {
        "lam": 128.0 * mu * L / (math.pi * d**4),
        "turb": fric * 0.3164 * re**-0.25,
        "minor": values["orifice_minor_loss_coefficient"] * rho / (2.0 * a * a),
        "re": re,
        "fric": fric,
    }


def static_state(
    values: dict[str, float], sprung_mass_kg: float, g: float
) -> tuple[float, float, float]:
    """Static gas pressure (Pa, absolute), gas volume (m^3) and lever force ratio (-)."""
    _, _, ar = areas(values)
    if values.get("statics", "load_levelled") == "static_operating_point":
        p0 = values["precharge_pressure_pa"]
        return p0, values["precharge_volume_m3"], sprung_mass_kg * g / ((p0 - P_ATM_PA) * ar)
    ps = sprung_mass_kg * g / ar + P_ATM_PA
    return ps, values["precharge_volume_m3"] * values["precharge_pressure_pa"] / ps, 1.0


def check(values: dict[str, float], source: str, sprung_mass_kg: float, g: float) -> None:
    """Physical consistency: a rod narrower than its bore, a precharge that can take the load."""
    if values["piston_rod_diameter_m"] >= 0.95 * values["bore_diameter_m"]:
        raise ConfigError(
            f"suspension file '{source}': key 'piston_rod_diameter_m' must be below 95 % of "
            f"'bore_diameter_m' (a rod cannot be wider than its bore, and needs a wall)"
        )
    if values.get("statics", "load_levelled") == "static_operating_point":
        return
    ps, _, _ = static_state(values, sprung_mass_kg, g)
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
    ps, vs, ratio = static_state(values, ms, g)
    az = math.pi * values["orifice_4_diameter_m"] ** 2 / 4.0
    rho = values["oil_density_kg_per_m3"]
    sc = slender_coefficients(values)
    p = np.zeros(layout.N_PARAM)
    p[layout.H_A2], p[layout.H_A1], p[layout.H_AR] = a2, a1, ar
    p[layout.H_PS], p[layout.H_VS], p[layout.H_R] = ps, vs, values["polytropic_index"]
    p[layout.H_PATM], p[layout.H_RHO] = P_ATM_PA, rho
    p[layout.H_K4] = rho / (2.0 * (values["discharge_coefficient"] * az) ** 2)
    p[layout.H_JLAM], p[layout.H_JTURB], p[layout.H_JMINOR] = sc["lam"], sc["turb"], sc["minor"]
    p[layout.H_JRE], p[layout.H_JFRIC] = sc["re"], sc["fric"]
    tau = values["levelling_time_constant_s"]
    p[layout.H_ITAU] = 1.0 / tau if tau > 0.0 else 0.0
    p[layout.H_CMAX] = values["stroke_m"] / 2.0
    p[layout.H_KSTOP] = END_STOP_STIFFNESS_N_PER_M
    p[layout.H_MSG] = ms * g
    p[layout.H_RATIO] = ratio
    p[layout.H_O6] = 1.0
    return p, np.zeros(2)


def tube_wall_m(values: dict[str, float]) -> float:
    """Barrel wall (m) for the rated pressure by Barlow's thin-wall formula,
    ``t = p_rated d_2 / (2 sigma_allow)``."""
    return (
        values["rated_pressure_pa"]
        * values["bore_diameter_m"]
        / (2.0 * values["tube_allowable_stress_pa"])
    )


def buckling_load_n(values: dict[str, float]) -> float:
    """Critical load (N) of the strut as a pinned-pinned stepped column (ISO/TS 13725's model):
    the barrel (outer diameter ``d_2 + 2 t``, :func:`tube_wall_m`) from one pin, the rod for the
    last ``rod_extension_m`` to the other, ``rod_pin_length_m`` in all, steel of modulus E.

    With ``y_1 = A sin(k_1 x)`` on the barrel and ``y_2 = B sin(k_2 (L - x))`` on the rod,
    ``k_i^2 = P / (E I_i)``, continuity of deflection and slope at the step gives
    ``k_2 tan(k_1 a) + k_1 tan(k_2 b) = 0``; the smallest root P lies between the all-rod and
    the all-barrel Euler loads ``pi^2 E I / L^2``.
    """
    from scipy.optimize import brentq

    e = values["rod_youngs_modulus_pa"]
    length = values["rod_pin_length_m"]
    b = min(values["rod_extension_m"], length)
    a = length - b
    d1, d2 = values["piston_rod_diameter_m"], values["bore_diameter_m"]
    ei_rod = e * math.pi * d1**4 / 64.0
    dt = d2 + 2.0 * tube_wall_m(values)
    ei_tube = e * math.pi * (dt**4 - d2**4) / 64.0
    lo = math.pi**2 * min(ei_rod, ei_tube) / length**2
    hi = math.pi**2 * max(ei_rod, ei_tube) / length**2
    if a <= 0.0 or hi <= lo * (1.0 + 1e-12):
        return lo

    def g(p: float) -> float:
        k1, k2 = math.sqrt(p / ei_tube), math.sqrt(p / ei_rod)
        # the equation times cos(k1 a) cos(k2 b): continuous through the tangents' poles
        return k2 * math.sin(k1 * a) * math.cos(k2 * b) + k1 * math.sin(k2 * b) * math.cos(k1 * a)

    grid = np.linspace(lo, hi, 400)
    vals = [g(x) for x in grid]
    for x0, x1, g0, g1 in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
        if g0 == 0.0:
            return float(x0)
        if g0 * g1 < 0.0:
            return float(brentq(g, x0, x1, xtol=1e-9 * x1))
    return float(hi)


def limit_report(
    values: dict[str, float],
    static_pressure_pa: float,
    max_pressure_pa: float,
    min_pressure_pa: float,
    max_gas_pressure_pa: float,
    max_rod_force_n: float,
    max_reynolds: float,
) -> dict[str, tuple[float, float]]:
    """Each hardware and validity limit as ``name -> (margin, value)``; a limit is violated when
    its margin ``value / allowed - 1`` is above 0 (the optimiser's ``g <= 0`` form).

    rated_pressure: highest chamber gauge pressure / rating. cavitation: cavitation floor /
    lowest absolute chamber pressure. accumulator_ratio: highest gas pressure / precharge over
    the allowed ratio. rod_buckling: highest rod force times the safety factor / the stepped
    column's critical load.
    orifice_reynolds: largest Reynolds number / the slender law's range.
    """
    floor = values["cavitation_floor_pa"]
    return {
        "rated_pressure": (
            (max_pressure_pa - P_ATM_PA) / values["rated_pressure_pa"] - 1.0,
            max_pressure_pa,
        ),
        "cavitation": (floor / max(min_pressure_pa, 1.0) - 1.0, min_pressure_pa),
        "accumulator_ratio": (
            max_gas_pressure_pa
            / values["precharge_pressure_pa"]
            / values["accumulator_max_pressure_ratio"]
            - 1.0,
            max_gas_pressure_pa / values["precharge_pressure_pa"],
        ),
        "rod_buckling": (
            max_rod_force_n * values["buckling_safety_factor"] / buckling_load_n(values) - 1.0,
            max_rod_force_n,
        ),
        "orifice_reynolds": (max_reynolds / RE_VALID_MAX - 1.0, max_reynolds),
    }


def stiffness_eq3(values: dict[str, float], vehicle: object, x_m: float) -> float:
    """Eq. 3 as read here, at the strut: ``k(x) = r P_s V_s^r A_r^2 / (V_s - A_r x)^(r+1)``
    (N/m); at the wheel it is ``ratio^2`` times this."""
    ps, vs, _ = static_state(values, vehicle.sprung_mass_kg, vehicle.gravity_mps2)  # type: ignore[attr-defined]
    _, _, ar = areas(values)
    r = values["polytropic_index"]
    return r * ps * vs**r * ar**2 / (vs - ar * x_m) ** (r + 1.0)
