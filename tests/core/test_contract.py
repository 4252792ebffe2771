"""The topic contract: one module, importable types, and the README table in sync."""

from __future__ import annotations

import itertools
import re
from pathlib import Path

from tests.conftest import source_files
from vbench_core import contract, sampletime
from vbench_ros import rostypes


def test_every_topic_type_imports_and_is_a_standard_interface() -> None:
    """common_interfaces types, and rcl_interfaces' Log for the event log (a core ROS 2
    package, in every install and in rosbags' typestore)."""
    allowed = {"sensor_msgs", "std_msgs", "diagnostic_msgs", "builtin_interfaces"}
    allowed.add("rcl_interfaces")
    for t in contract.TOPICS:
        cls = rostypes.msg_class(t)
        assert t.msg_type.split("/")[0] in allowed
        assert cls.__name__ == t.msg_type.split("/")[-1]
        assert t.name.startswith("/vbench/")
    assert len({t.name for t in contract.TOPICS}) == len(contract.TOPICS)


def test_stamps_are_exact_sample_clock_times() -> None:
    t0 = 1_700_000_000_123_456_789
    stamps = [sampletime.stamp_ns(t0, k, 1000) for k in range(5000)]
    assert all(b - a == 1_000_000 for a, b in itertools.pairwise(stamps))
    assert sampletime.stamp_ns(t0, 3, 3) == t0 + 1_000_000_000  # integer arithmetic, no drift


def test_the_event_log_topic() -> None:
    """The console's names: the event log is an event topic (no rate, so never a stream nor
    checked for gaps) after the e-stop, latched deep enough for a run's presses, and its
    levels are the Log message's own constants."""
    from rcl_interfaces.msg import Log

    from vbench_core import events

    t = contract.EVENTS
    assert (t.name, t.msg_type, t.rate_hz) == ("/vbench/events", "rcl_interfaces/msg/Log", None)
    assert t.qos == contract.EVENTS_QOS == contract.QosSpec("reliable", "transient_local", 100)
    assert t.frame_id == contract.FRAME_BENCH
    names = [x.name for x in contract.TOPICS]
    assert names.index(t.name) == names.index(contract.ESTOP.name) + 1
    assert t not in contract.STREAMS and not contract.is_status(t.name)
    assert rostypes.msg_class(t) is Log
    q = rostypes.qos_profile(t.qos)
    assert q.depth == 100 and q.durability.name == "TRANSIENT_LOCAL"
    got = (events.DEBUG, events.INFO, events.WARN, events.ERROR, events.FATAL)
    assert got == (Log.DEBUG, Log.INFO, Log.WARN, Log.ERROR, Log.FATAL)


def test_qos_profiles_build() -> None:
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    q = rostypes.qos_profile(contract.ESTOP.qos)
    assert q.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert q.reliability == ReliabilityPolicy.RELIABLE
    assert rostypes.qos_profile(contract.ACCELEROMETER.qos).depth == 10_000


def test_the_documented_table_matches_the_module() -> None:
    doc = (Path(__file__).resolve().parents[2] / "docs" / "contract.md").read_text()
    m = re.search(r"<!-- contract:begin -->\n(.*?)\n<!-- contract:end -->", doc, re.S)
    assert m, "docs/contract.md has no contract table"
    assert m.group(1).strip() == contract.markdown_table().strip()


def test_one_status_topic_per_node() -> None:
    """Each status publisher (road, bench, supervisor, recorder) has a topic of its own, all in
    the contract with the status type, QoS and rate; the legacy shared name is read only."""
    topics = contract.status_topics()
    assert [t.name for t in topics] == [
        "/vbench/status/road",
        "/vbench/status/bench",
        "/vbench/status/supervisor",
        "/vbench/status/recorder",
    ]
    assert set(contract.STATUS_BY_NODE) == {
        "vbench_road",
        "vbench_sim_bench",
        "vbench_supervisor",
        "vbench_recorder",
    }
    for t in topics:
        assert t in contract.TOPICS and contract.is_status(t.name)
        assert t.msg_type == "diagnostic_msgs/msg/DiagnosticArray" and t.rate_hz == 10.0
        assert t.qos == contract.STATUS_QOS and t.frame_id == contract.FRAME_BENCH
    assert contract.is_status("/vbench/status") and contract.LEGACY_STATUS not in {
        t.name for t in contract.TOPICS
    }
    assert not contract.is_status(contract.ESTOP.name)
    assert not contract.is_status("/vbench/status/other")


def test_no_module_spells_a_status_topic() -> None:
    """Only the contract names the status topics: nodes, CLI, analysis and the test helpers
    that run as processes import it (a module that spelled one would miss a rename)."""
    root = Path(__file__).resolve().parents[2]
    files = [*source_files(), *root.glob("tests/*probe*.py"), *root.glob("tests/hw_*.py")]
    assert len(files) > 30
    spelled = [
        f.relative_to(root)
        for f in files
        if f.name != "contract.py" and "/vbench/status" in f.read_text()
    ]
    assert not spelled, spelled
