"""The files of a suspension design run: the chosen strut's YAML, the front and cluster CSVs and
the front plot (the only matplotlib user of the design loop)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from analysis.design.compromise import Clusters, Compromise
from analysis.design.problem_spec import VARIABLES, YAML_KEYS, values_of
from analysis.design.suspension_opt import OBJECTIVES
from vbench_physics.suspension import SuspensionConfig


def design_yaml(x: Sequence[float], base: SuspensionConfig, header: str) -> str:
    """A suspension YAML: ``base``'s keys in order, the five variables of ``x`` replaced."""
    v = values_of(x, base)
    design_keys = {YAML_KEYS[n][0]: n for n in VARIABLES}
    lines = [f"# {h}" if h else "#" for h in header.splitlines()]
    for key in base.values:
        val = v[key]
        text = repr(round(val, 12)) if isinstance(val, float) else str(val)
        note = f"  # {design_keys[key]} (optimised)" if key in design_keys else ""
        lines.append(f"{key}: {text}{note}")
    return "\n".join(lines) + "\n"


def write_front_csv(
    path: Path, X: np.ndarray, F: np.ndarray, peak_m: np.ndarray, labels: np.ndarray
) -> None:
    """The front: decision variables (Table 3 units), objectives (SI), peak deflection, cluster."""
    cols = [*VARIABLES, *OBJECTIVES, "peak_deflection_m", "cluster"]
    rows = np.column_stack([X, F, peak_m, labels])
    with path.open("x") as fh:
        fh.write(",".join(cols) + "\n")
        for r in rows:
            fh.write(",".join(f"{v:.9g}" for v in r[:-1]) + f",{int(r[-1])}\n")


def write_clusters_csv(
    path: Path,
    c: Clusters,
    comp: Compromise,
    X: np.ndarray,
    F: np.ndarray,
    reference_F: np.ndarray,
) -> None:
    """Per cluster: size, mean objectives (SI and relative to the reference strut), the centre
    in the normalised space, whether it is admissible and chosen, and its nearest member."""
    cols = [
        "cluster",
        "size",
        *OBJECTIVES,
        *(f"{o}_ratio" for o in OBJECTIVES),
        *(f"{o}_centre_n" for o in OBJECTIVES),
        "admissible",
        "chosen",
        "chosen_index",
        *VARIABLES,
    ]
    with path.open("x") as fh:
        fh.write(",".join(cols) + "\n")
        for j in range(c.centres.shape[0]):
            size = int((c.labels == j).sum())
            chosen = j == comp.cluster
            xi = X[comp.index] if chosen else np.full(X.shape[1], np.nan)
            mean_f = comp.centre_objectives[j]
            vals = [*mean_f, *(mean_f / reference_F), *c.centres[j]]
            fh.write(
                f"{j},{size},"
                + ",".join(f"{v:.9g}" for v in vals)
                + f",{int(comp.admissible[j])},{int(chosen)},"
                + (str(comp.index) if chosen else "")
                + ","
                + ",".join("" if np.isnan(v) else f"{v:.9g}" for v in xi)
                + "\n"
            )


def plot_front(
    path: Path,
    F: np.ndarray,
    labels: np.ndarray,
    reference_F: np.ndarray,
    chosen: int,
    chosen_rounded_F: np.ndarray | None = None,
) -> None:
    """The front relative to the reference strut: a 3-D view and the three 2-D projections,
    coloured by cluster, with the reference strut (1, 1, 1) and the chosen design."""
    # matplotlib is heavy: imported only when a figure is drawn
    import matplotlib

    matplotlib.use("Agg")
    # matplotlib is heavy: imported only when a figure is drawn
    import matplotlib.pyplot as plt

    R = F / reference_F
    names = ("acceleration", "deflection", "tyre load")
    fig = plt.figure(figsize=(11, 9))
    ax = fig.add_subplot(2, 2, 1, projection="3d")
    ks = np.unique(labels)
    for j in ks:
        m = labels == j
        ax.scatter(R[m, 0], R[m, 1], R[m, 2], color=f"C{j}", s=10, label=f"cluster {j}")
    ax.scatter([1], [1], [1], c="red", marker="x", s=60, label="hp_original")
    ax.scatter(*R[chosen], c="black", marker="*", s=120, label="chosen")
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.set_zlabel(names[2])
    for n, (a, b) in enumerate(((0, 1), (0, 2), (1, 2))):
        ax2 = fig.add_subplot(2, 2, n + 2)
        for j in ks:
            m = labels == j
            ax2.scatter(R[m, a], R[m, b], color=f"C{j}", s=10, label=f"cluster {j}")
        ax2.scatter([1], [1], c="red", marker="x", s=60, label="hp_original")
        ax2.scatter(R[chosen, a], R[chosen, b], c="black", marker="*", s=120, label="chosen")
        if chosen_rounded_F is not None:
            Rr = chosen_rounded_F / reference_F
            ax2.scatter(
                Rr[a], Rr[b], facecolors="none", edgecolors="black", s=120, label="chosen, rounded"
            )
        ax2.set_xlabel(f"RMS {names[a]} / hp_original")
        ax2.set_ylabel(f"RMS {names[b]} / hp_original")
        ax2.grid(alpha=0.3)
        if n == 0:
            ax2.legend(fontsize=8)
    fig.suptitle("Pareto front (relative to hp_original), K-means clusters")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
