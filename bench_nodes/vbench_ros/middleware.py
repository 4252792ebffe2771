"""The DDS middleware's settings for every vbench process: one Fast DDS profile, one init.

``config/fastdds.xml`` (its comments say why each setting is there) is loaded by Fast DDS
from ``FASTRTPS_DEFAULT_PROFILES_FILE`` when a process creates its first participant, so it
must be in the environment before ``rclpy.init``. A profile the user has set there is theirs
and is kept (the documented way to tune Fast DDS for a lab's network); it should carry the
same writer heartbeat, or a starved reader can hold a stream back for seconds.
"""

from __future__ import annotations

import os
from pathlib import Path

FASTDDS_XML = Path(__file__).with_name("config") / "fastdds.xml"
PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"  # Fast DDS 2.x (ROS 2 Jazzy)


def use_vbench_profile() -> str:
    """Point Fast DDS at vbench's profile unless the user chose one; returns the one in use
    (child processes inherit it)."""
    return os.environ.setdefault(PROFILE_ENV, str(FASTDDS_XML))


def init_rclpy(args: list[str] | None = None) -> None:
    """``rclpy.init`` with vbench's profile, and no rclpy signal handlers (the nodes and the
    CLI handle SIGINT and SIGTERM themselves, to taper a run rather than drop it)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    use_vbench_profile()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
