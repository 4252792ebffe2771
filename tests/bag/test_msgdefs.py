"""Schemas byte for byte as rosbag2 Jazzy writes them.

rosbag2 Jazzy (``rosbag2_cpp`` ``LocalMessageDefinitionSource::get_full_text``) stores for a type
its ``.msg`` file as read, then for each dependency, taken from a ``std::set`` (sorted) at each
level and depth first, each type once: ``"\\n"``, 80 ``=``, ``"\\nMSG: pkg/Type\\n"`` and that
type's ``.msg`` file. The expected orders below are worked out by hand from the .msg files of
Jazzy's common_interfaces, not computed by the code under test: e.g. Imu's fields need
geometry_msgs/Quaternion, geometry_msgs/Vector3 and std_msgs/Header, which sort in that order,
and Header then brings builtin_interfaces/Time. A real rosbag2 PoseStamped schema in the
public corpus (geometry_msgs/Pose, Point, Quaternion before std_msgs/Header, Time; a blank
line before each separator) has the same shape.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from vbench_bag.msgdefs import SEPARATOR, schema_text, starts_with_header
from vbench_core import contract

SHARE = Path(sys.prefix) / "share"

EXPECTED_ORDER = {
    "sensor_msgs/msg/JointState": ["std_msgs/Header", "builtin_interfaces/Time"],
    "sensor_msgs/msg/Imu": [
        "geometry_msgs/Quaternion",
        "geometry_msgs/Vector3",
        "std_msgs/Header",
        "builtin_interfaces/Time",
    ],
    "diagnostic_msgs/msg/DiagnosticArray": [
        "diagnostic_msgs/DiagnosticStatus",
        "diagnostic_msgs/KeyValue",
        "std_msgs/Header",
        "builtin_interfaces/Time",
    ],
    "std_msgs/msg/Bool": [],
    # its constants (uint8 DEBUG=10 ...) are primitive fields to the pattern; the stamp's type
    "rcl_interfaces/msg/Log": ["builtin_interfaces/Time"],
    "builtin_interfaces/msg/Time": [],
}


def _msg(t: str) -> str:
    pkg, *_, name = t.split("/")
    return (SHARE / pkg / "msg" / f"{name}.msg").read_text()


def test_every_contract_type_is_covered() -> None:
    assert {t.msg_type for t in contract.TOPICS} == set(EXPECTED_ORDER)


@pytest.mark.parametrize("ros_type", sorted(EXPECTED_ORDER))
def test_schema_is_byte_identical_to_rosbag2(ros_type: str) -> None:
    expected = _msg(ros_type)
    for dep in EXPECTED_ORDER[ros_type]:
        expected += "\n" + "=" * 80 + "\nMSG: " + dep + "\n" + _msg(dep)
    got = schema_text(ros_type)
    assert got.encode() == expected.encode()
    if EXPECTED_ORDER[ros_type]:
        assert "\n\n" + SEPARATOR in got  # the .msg file's own final newline, then rosbag2's


def test_header_types() -> None:
    assert starts_with_header("sensor_msgs/msg/JointState")
    assert starts_with_header("sensor_msgs/msg/Imu")
    assert starts_with_header("diagnostic_msgs/msg/DiagnosticArray")
    assert not starts_with_header("std_msgs/msg/Bool")
    assert not starts_with_header("builtin_interfaces/msg/Time")
