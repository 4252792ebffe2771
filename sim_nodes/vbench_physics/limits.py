"""Hardware limits and model validity of a suspension over a run, from the kernel's auxiliaries.

One entry point for ``vbench simulate``, ``vbench run`` (run metadata) and the optimiser: the
highest and lowest absolute chamber pressure, the highest gas pressure and rod force, and the
flow-regime figure (see :mod:`vbench_physics.kernel.layout`, ``AUX_*``) go in, each limit's
margin comes out (``value / allowed - 1``, violated above 0). Pure Python, no ROS.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vbench_physics import air_spring, hydropneumatic
from vbench_physics.kernel import layout
from vbench_physics.suspension import SuspensionConfig
from vbench_physics.vehicle import Vehicle


@dataclass(frozen=True)
class LimitReport:
    """Pressures (Pa, absolute) over the run, and each limit's margin (violated if > 0)."""

    static_pressure_pa: float
    max_pressure_pa: float
    min_pressure_pa: float
    margins: dict[str, float]
    values: dict[str, float]

    @property
    def violated(self) -> list[str]:
        """Names of the violated limits, in a fixed order (empty when none)."""
        return [k for k, m in self.margins.items() if m > 0.0]

    def as_dict(self) -> dict[str, Any]:
        """The keys ``vbench simulate --json`` and the run metadata report."""

        def num(x: float) -> float | None:
            return None if x != x else x  # JSON has no NaN: a model without chambers gives null

        return {
            "static_pressure_pa": num(self.static_pressure_pa),
            "max_pressure_pa": num(self.max_pressure_pa),
            "min_pressure_pa": num(self.min_pressure_pa),
            "limits_violated": self.violated,
            "limit_margins": dict(self.margins),
            "limit_values": dict(self.values),
        }


def static_pressure_pa(susp: SuspensionConfig, vehicle: Vehicle) -> float:
    """Absolute static gas pressure (Pa) of the suspension under the vehicle (nan if none)."""
    if susp.type == "hydropneumatic":
        ps, _, _ = hydropneumatic.static_state(
            susp.values, vehicle.sprung_mass_kg, vehicle.gravity_mps2
        )
        return ps
    if susp.type == "air_spring":
        return susp.values["static_gauge_pressure_pa"] + air_spring.P_ATM_PA
    return float("nan")


def from_extremes(susp: SuspensionConfig, vehicle: Vehicle, ext: np.ndarray) -> LimitReport:
    """The report from the five run extremes (layout.N_RES columns 11-15, in that order)."""
    pmax, pmin, pgas, frod, reg = (float(x) for x in ext)
    ps = static_pressure_pa(susp, vehicle)
    if susp.type == "hydropneumatic":
        rep = hydropneumatic.limit_report(susp.values, ps, pmax, pmin, pgas, frod, reg)
    elif susp.type == "air_spring":
        rep = air_spring.limit_report(susp.values, pmax, pmin)
    else:
        return LimitReport(ps, float("nan"), float("nan"), {}, {})
    return LimitReport(
        ps, pmax, pmin, {k: m for k, (m, _) in rep.items()}, {k: v for k, (_, v) in rep.items()}
    )


def extremes_of(aux: np.ndarray, kind: str) -> np.ndarray:
    """Run extremes (as kernel.runs.metrics_one accumulates them) from a trace's auxiliaries."""
    reg = aux[:, layout.AUX_REG]
    return np.array(
        [
            aux[:, layout.AUX_PMAX].max(),
            aux[:, layout.AUX_PMIN].min(),
            aux[:, layout.AUX_PGAS].max(),
            aux[:, layout.AUX_FROD].max(),
            reg.min() if kind == "air_spring" else reg.max(),
        ]
    )


def from_trace(susp: SuspensionConfig, vehicle: Vehicle, aux: np.ndarray) -> LimitReport:
    """The report from a whole trace's auxiliaries (``Response.aux``)."""
    return from_extremes(susp, vehicle, extremes_of(aux, susp.type))
