"""The contract's QoS specs and message types as rclpy objects (:mod:`vbench_core.contract`
holds the specs; this is the one place that turns them into ROS objects)."""

from __future__ import annotations

import importlib
from typing import Any

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from vbench_core.contract import QosSpec, Topic


def qos_profile(spec: QosSpec) -> Any:
    """Build the rclpy QoSProfile for a :class:`QosSpec`."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        reliability=(
            ReliabilityPolicy.RELIABLE
            if spec.reliability == "reliable"
            else ReliabilityPolicy.BEST_EFFORT
        ),
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL
            if spec.durability == "transient_local"
            else DurabilityPolicy.VOLATILE
        ),
    )


def msg_class(topic: Topic) -> Any:
    """Import and return the Python message class of a topic."""
    pkg, _, name = topic.msg_type.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)
