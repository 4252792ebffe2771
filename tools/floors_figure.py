"""Draw the floors of vbench from the code's own imports: docs/img/floors.png.

Reads the import graph with grimp (the library import-linter checks the floors with), counts the
module-level imports between the Python packages, and draws each package as a box on its floor
(pyproject.toml's layers contract, top to bottom) with an arrow per package pair, labelled with
the number of importing modules. An arrow that ran upward would be drawn red (lint-imports
refuses it first).

Run from the repository root: ``.venv/bin/python tools/floors_figure.py [OUT.png]``.
"""

from __future__ import annotations

import sys
import tomllib
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def floors() -> list[list[str]]:
    """The layers of the import contract, top first, each a list of sibling packages."""
    cfg = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["importlinter"]
    layers = next(c for c in cfg["contracts"] if c["type"] == "layers")["layers"]
    return [[p.strip() for p in layer.replace(":", "|").split("|")] for layer in layers]


def package_edges(packages: list[str]) -> Counter[tuple[str, str]]:
    """(importer package, imported package) -> number of importing modules."""
    import grimp

    sys.path = [p for p in sys.path if Path(p or ".").resolve() != REPO]  # see the Makefile
    graph = grimp.build_graph(*packages)
    edges: Counter[tuple[str, str]] = Counter()
    for mod in graph.modules:
        src = mod.split(".")[0]
        seen = {d.split(".")[0] for d in graph.find_modules_directly_imported_by(mod)}
        for dst in seen - {src}:
            if dst in packages:
                edges[(src, dst)] += 1
    return edges


def draw(out: Path) -> None:
    """Write the figure to ``out``."""
    # matplotlib is heavy: imported only when a figure is drawn
    import matplotlib

    matplotlib.use("Agg")
    # matplotlib is heavy: imported only when a figure is drawn
    import matplotlib.pyplot as plt

    layers = floors()
    packages = [p for layer in layers for p in layer]
    level = {p: i for i, layer in enumerate(layers) for p in layer}
    pos: dict[str, tuple[float, float]] = {}
    for i, layer in enumerate(layers):
        for j, p in enumerate(layer):
            pos[p] = ((j + 1) / (len(layer) + 1) * 10.0, (len(layers) - 1 - i) * 1.6)
    fig, ax = plt.subplots(figsize=(10, 1.6 * len(layers) + 0.6))
    for (a, b), n in sorted(package_edges(packages).items()):
        (x0, y0), (x1, y1) = pos[a], pos[b]
        up = level[b] < level[a]
        ax.annotate(
            "",
            xy=(x1, y1 + 0.28),
            xytext=(x0, y0 - 0.28),
            arrowprops={"arrowstyle": "->", "color": "red" if up else "0.45", "lw": 0.8},
        )
        ax.text((x0 + x1) / 2, (y0 + y1) / 2, str(n), fontsize=7, color="0.3", ha="center")
    for p, (x, y) in pos.items():
        ax.text(
            x,
            y,
            p,
            ha="center",
            va="center",
            fontsize=10,
            family="monospace",
            bbox={"boxstyle": "round", "fc": "#eef3fb", "ec": "#4a6fa5"},
        )
    ax.set_xlim(0, 10)
    ax.set_ylim(-0.8, 1.6 * (len(layers) - 1) + 0.8)
    ax.axis("off")
    ax.set_title("vbench floors: package imports (arrows: importing modules), top imports down")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    draw(Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "docs" / "img" / "floors.png")
