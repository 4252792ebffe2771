"""vbench_ros.middleware: every vbench process loads vbench's Fast DDS profile (unless the user
set one), Fast DDS parses it, and its writer heartbeat bounds a reliable stream's repair well
inside the supervisor's staleness limit (tests/bench/bench_stream_holds.py measures the hold)."""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from tests.conftest import REPO
from vbench_core.safety import load_limits
from vbench_ros import middleware

NS = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def _seconds(el: ET.Element) -> float:
    sec = el.find("f:sec", NS)
    nsec = el.find("f:nanosec", NS)
    return float(sec.text if sec is not None else 0) + 1e-9 * float(
        nsec.text if nsec is not None else 0
    )


def test_the_profile_is_set_unless_the_user_chose_one(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(middleware.PROFILE_ENV, raising=False)
    assert middleware.use_vbench_profile() == str(middleware.FASTDDS_XML)
    monkeypatch.setenv(middleware.PROFILE_ENV, "/lab/own_fastdds.xml")
    assert middleware.use_vbench_profile() == "/lab/own_fastdds.xml"


def test_the_writer_heartbeat_is_a_tenth_of_the_staleness_limit() -> None:
    root = ET.parse(middleware.FASTDDS_XML).getroot()
    writers = [w for w in root.findall("f:data_writer", NS) if w.get("is_default_profile")]
    assert len(writers) == 1
    period = writers[0].find("f:times/f:heartbeatPeriod", NS)
    assert period is not None
    assert 0.0 < _seconds(period) <= 0.1 * load_limits(None).stale_trip_s


def test_fast_dds_parses_the_profile() -> None:
    """Fast DDS reports a profile it cannot parse on stderr ("XMLPARSER Error") and goes on
    with its defaults; a participant and a writer made through init_rclpy report nothing."""
    probe = (
        "import rclpy\nfrom std_msgs.msg import Bool\n"
        "from vbench_ros.middleware import init_rclpy\ninit_rclpy()\n"
        "n = rclpy.create_node('vbench_profile_probe')\nn.create_publisher(Bool, '/p', 1)\n"
        "n.destroy_node()\nrclpy.shutdown()\nprint('made')\n"
    )
    env = {k: v for k, v in os.environ.items() if k != middleware.PROFILE_ENV}
    r = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, cwd=REPO, env=env, timeout=60
    )
    assert r.returncode == 0 and r.stdout.strip() == "made", r.stderr
    assert "XMLPARSER" not in r.stderr and "Error" not in r.stderr, r.stderr


def test_every_rclpy_init_goes_through_the_middleware() -> None:
    """One home: no product module calls rclpy.init itself."""
    calls = [
        f"{p.relative_to(REPO)}"
        for top in ("bench_nodes", "sim_nodes", "analysis")
        for p in Path(REPO, top).rglob("*.py")
        if "rclpy.init(" in p.read_text() and p.name != "middleware.py"
    ]
    assert calls == []
