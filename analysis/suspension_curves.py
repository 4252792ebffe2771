"""Force-deflection and force-velocity curves of the suspension models (cf. Figs. 6, 8, 9).

The paper's figures are not reproduced as images here; these are the same sweeps run through
our model (:mod:`vbench_physics.hydropneumatic` as read from Eqs. 3-4), so that they can be set
beside them: elastic force against deflection for V0, d1 and d2 (Fig. 6), damping force
against velocity for the orifice diameters and d2 (Fig. 8), and the three-orifice circuit
against the traditional two-orifice one, i.e. without check valve 5 and orifice 6 (Fig. 9).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vbench_physics.kernel import hp_strut, layout
from vbench_physics.suspension import SuspensionConfig, load_suspension
from vbench_physics.vehicle import Vehicle, load_vehicle


def _variant(base: SuspensionConfig, **changes: float) -> SuspensionConfig:
    return SuspensionConfig(base.name, base.type, {**base.values, **changes}, base.source, "")


def elastic_force(cfg: SuspensionConfig, veh: Vehicle, x_m: np.ndarray) -> np.ndarray:
    """Gas (elastic) force (N) against compression x (m), at zero velocity."""
    _, p, _ = cfg.bind(veh)
    return np.array([hp_strut.hp_force(p, float(x), 0.0, 0.0) for x in x_m])


def damping_force(
    cfg: SuspensionConfig, veh: Vehicle, v_mps: np.ndarray, two_orifice: bool = False
) -> np.ndarray:
    """Damping force (N) against compression velocity (m/s), at the static position."""
    _, p, _ = cfg.bind(veh)
    if two_orifice:
        p = p.copy()
        p[layout.H_O6] = 0.0
    static = hp_strut.hp_force(p, 0.0, 0.0, 0.0)
    return np.array([hp_strut.hp_force(p, 0.0, float(v), 0.0) - static for v in v_mps])


def plot_curves(out: Path) -> Path:
    """Write the figure (PNG) with nine panels."""
    # matplotlib is heavy: imported only when a figure is drawn
    import matplotlib

    matplotlib.use("Agg")
    # matplotlib is heavy: imported only when a figure is drawn
    import matplotlib.pyplot as plt

    veh = load_vehicle()
    orig, opt = load_suspension("hp_original"), load_suspension("hp_optimised")
    x = np.linspace(-0.1, 0.1, 201)
    v = np.linspace(-0.5, 0.5, 201)
    fig, axs = plt.subplots(3, 3, figsize=(14, 11), constrained_layout=True)
    sweeps = [
        (
            axs[0, 0],
            "precharge_volume_m3",
            [0.5e-3, 1.5e-3, 2.5e-3, 3.5e-3, 5e-3],
            1e3,
            "V0",
            "L",
            "Fig. 6a: elastic force vs V0",
        ),
        (
            axs[0, 1],
            "piston_rod_diameter_m",
            [0.025, 0.030, 0.035, 0.040, 0.045],
            1e3,
            "d1",
            "mm",
            "Fig. 6c: elastic force vs d1",
        ),
        (
            axs[0, 2],
            "bore_diameter_m",
            [0.045, 0.054, 0.063, 0.072, 0.081, 0.090],
            1e3,
            "d2",
            "mm",
            "Fig. 6e: elastic force vs d2 (curves coincide)",
        ),
    ]
    for ax, key, vals, scale, sym, unit, title in sweeps:
        for val in vals:
            ax.plot(
                x * 1e3,
                elastic_force(_variant(orig, **{key: val}), veh, x) / 1e3,
                label=f"{sym} = {val * scale:g} {unit}",
            )
        ax.set(title=title, xlabel="compression (mm)", ylabel="force (kN)")
        ax.legend(fontsize=7)
    dsweeps = [
        (
            axs[1, 0],
            "orifice_4_diameter_m",
            [0.002, 0.003, 0.004, 0.005, 0.006],
            "dz",
            "Fig. 8a: damping force vs dz",
        ),
        (
            axs[1, 1],
            "orifice_6_7_diameter_m",
            [0.002, 0.003, 0.004, 0.005, 0.006],
            "dj",
            "Fig. 8b: damping force vs dj",
        ),
        (
            axs[1, 2],
            "bore_diameter_m",
            [0.045, 0.054, 0.063, 0.072, 0.081, 0.090],
            "d2",
            "Fig. 8c: damping force vs d2",
        ),
    ]
    for ax, key, vals, sym, title in dsweeps:
        for val in vals:
            ax.plot(
                v,
                damping_force(_variant(orig, **{key: val}), veh, v) / 1e3,
                label=f"{sym} = {val * 1e3:g} mm",
            )
        ax.set(title=title, xlabel="compression velocity (m/s)", ylabel="force (kN)")
        ax.legend(fontsize=7)
    ax = axs[2, 0]
    for val, ls in ((0.054, "-"), (0.063, "--"), (0.072, ":")):
        c = _variant(orig, bore_diameter_m=val)
        ax.plot(
            v, damping_force(c, veh, v, True) / 1e3, "C0" + ls, label=f"2-orifice d2={val * 1e3:g}"
        )
        ax.plot(v, damping_force(c, veh, v) / 1e3, "C1" + ls, label=f"3-orifice d2={val * 1e3:g}")
    ax.set(
        title="Fig. 9a,b: two- vs three-orifice, d2",
        xlabel="compression velocity (m/s)",
        ylabel="force (kN)",
    )
    ax.legend(fontsize=7)
    ax = axs[2, 1]
    for val, ls in ((0.003, "-"), (0.004, "--"), (0.005, ":")):
        c = _variant(orig, orifice_4_diameter_m=val)
        ax.plot(
            v, damping_force(c, veh, v, True) / 1e3, "C0" + ls, label=f"2-orifice dz={val * 1e3:g}"
        )
        ax.plot(v, damping_force(c, veh, v) / 1e3, "C1" + ls, label=f"3-orifice dz={val * 1e3:g}")
    ax.set(
        title="Fig. 9c,d: two- vs three-orifice, dz",
        xlabel="compression velocity (m/s)",
        ylabel="force (kN)",
    )
    ax.legend(fontsize=7)
    ax = axs[2, 2]
    for cfg, col in ((orig, "C0"), (opt, "C3")):
        ax.plot(v, damping_force(cfg, veh, v) / 1e3, col, label=f"{cfg.name}: damping")
    ax2 = ax.twiny()
    for cfg, col in ((orig, "C0"), (opt, "C3")):
        ax2.plot(
            x * 1e3,
            (elastic_force(cfg, veh, x) - elastic_force(cfg, veh, x[100:101])[0]) / 1e3,
            col + "--",
            label=f"{cfg.name}: elastic",
        )
    ax.set(
        title="original vs optimised (Table 7)", xlabel="velocity (m/s), solid", ylabel="force (kN)"
    )
    ax2.set_xlabel("compression (mm), dashed")
    ax.legend(fontsize=7, loc="upper left")
    ax2.legend(fontsize=7, loc="lower right")
    for a in axs.flat:
        a.grid(True, alpha=0.3)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


if __name__ == "__main__":
    import sys

    print(plot_curves(Path(sys.argv[1] if len(sys.argv) > 1 else "out/suspension_curves.png")))
