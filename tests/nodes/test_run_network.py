"""`vbench run` network and hardware flags: refused combinations are one line and exit 2, a
simulated run discovers on localhost only unless --network (pure: no process is started)."""

from __future__ import annotations

import argparse
import os
import subprocess

import pytest

from tests.conftest import REPO, vbench_exe
from vbench_cli.run import configure_network
from vbench_core.errors import ConfigError

RUN = [
    "run",
    "--suspension",
    "hp_original",
    "--road",
    "D",
    "--speed-kmh",
    "10",
    "--duration-s",
    "5",
]


def _ns(**kw: object) -> argparse.Namespace:
    base = {
        "hardware": False,
        "realtime": False,
        "flow_window": None,
        "network": False,
        "domain_id": None,
    }
    return argparse.Namespace(**{**base, **kw})


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--hardware"], "--realtime"),
        (["--hardware", "--realtime", "--flow-window", "4", "--domain-id", "7"], "--flow-window"),
        (["--hardware", "--realtime"], "explicit ROS domain"),
        (["--hardware", "--realtime", "--domain-id", "7", "--network"], "--network"),
        (["--domain-id", "400"], "0..232"),
    ],
)
def test_refused_before_anything_starts(tmp_path, extra: list[str], needle: str) -> None:
    env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}
    r = subprocess.run(
        [vbench_exe(), *RUN, "--out", str(tmp_path), *extra],
        env=env,
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
    )
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and needle in lines[0], r.stderr
    assert not list(tmp_path.iterdir())  # no bag, no folder content


def test_simulated_runs_are_localhost_only_unless_network(monkeypatch) -> None:
    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    line = configure_network(_ns())
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert line == "ROS domain 0, discovery LOCALHOST"
    line = configure_network(_ns(network=True, domain_id=12))
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    assert os.environ["ROS_DOMAIN_ID"] == "12" and "--network" in line


def test_hardware_keeps_the_operators_discovery_range(monkeypatch) -> None:
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    monkeypatch.setenv("ROS_DOMAIN_ID", "21")
    line = configure_network(_ns(hardware=True, realtime=True))
    assert line == "ROS domain 21, discovery SUBNET"
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    with pytest.raises(ConfigError, match="--realtime"):
        configure_network(_ns(hardware=True))
