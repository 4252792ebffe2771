"""Linear suspension: a spring and a viscous damper (Eq. 1 with constant k_s, c_s)."""

from __future__ import annotations

import numpy as np

from vbench_physics.kernel import layout

SCHEMA = {
    "type": ("linear",),
    "stiffness_n_per_m": (1.0, 1e8),
    "damping_n_s_per_m": (0.0, 1e7),
}


def pack(values: dict[str, float], _vehicle: object) -> tuple[np.ndarray, np.ndarray]:
    """Kernel parameters and initial internal states (none)."""
    p = np.zeros(layout.N_PARAM)
    p[layout.L_K] = values["stiffness_n_per_m"]
    p[layout.L_C] = values["damping_n_s_per_m"]
    return p, np.zeros(2)
