"""A run summary's indicators, read back from the run's bag."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from analysis.recorded import from_bag
from vbench_bag.reader import load
from vbench_core.errors import VbenchError


def bag_metrics(bag: Path) -> dict[str, Any]:
    """The run summary's indicators read back from the run's bag, with ``findings``: its
    messages left off the run's sample grid (``vbench_core.samplegrid``); or, for a bag that
    gives none, ``metrics_error`` (one line)."""
    try:
        rec = from_bag(load(bag))
    except (VbenchError, ValueError) as exc:  # ValueError: a run shorter than the settle time
        return {"metrics_error": str(exc)}
    return {**rec.metrics.as_dict(), "findings": rec.findings}
