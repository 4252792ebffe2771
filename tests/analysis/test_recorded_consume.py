"""A recorded run built while it drops the bag's messages (``consume``, for memory) is the
one built from the bag kept whole, and the bag is left empty."""

from __future__ import annotations

import numpy as np

from analysis.recorded import FIELDS_READ, from_bag
from tests.conftest import REPO
from vbench_bag.reader import load


def test_a_consumed_lean_bag_gives_the_same_run() -> None:
    path = REPO / "bags" / "reference" / "hp_original"
    whole = from_bag(load(path))
    bag = load(path, FIELDS_READ)
    lean = from_bag(bag, consume=True)
    assert bag.stamps == {} and bag.fields == {}
    assert lean.window == whole.window and lean.metrics == whole.metrics
    assert lean.findings == whole.findings and lean.clock == whole.clock
    for key in ("accel_z", "wire_m", "rod_m", "road_m"):
        np.testing.assert_array_equal(getattr(lean, key), getattr(whole, key))
    assert lean.saturated.keys() == {"accel", "wire", "rod"}
    for key, flags in whole.saturated.items():
        np.testing.assert_array_equal(lean.saturated[key], flags)
    for topic, p in whole.placements.items():
        np.testing.assert_array_equal(lean.placements[topic].k, p.k)
