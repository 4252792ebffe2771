"""The ROS packages build with colcon in a copy of the workspace, and the node runs from it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import BIN, REPO


@pytest.mark.slow
def test_colcon_build_of_a_workspace_copy(tmp_path: Path, ros_env: dict[str, str]) -> None:
    ws = tmp_path / "ws"
    shutil.copytree(
        REPO / "ros_ws",
        ws,
        symlinks=False,
        ignore=shutil.ignore_patterns("build", "install", "log", "__pycache__"),
    )
    env = dict(ros_env)
    env["PATH"] = f"{BIN}{os.pathsep}{env['PATH']}"
    r = subprocess.run(
        [str(BIN / "colcon"), "build"], cwd=ws, env=env, capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "2 packages finished" in r.stdout
    inst = ws / "install"
    for pkg in ("bench_nodes", "sim_nodes"):
        assert (inst / pkg / "share/ament_index/resource_index/packages" / pkg).exists()
        assert (inst / pkg / "share" / pkg / "package.xml").exists()
    node = inst / "bench_nodes/lib/bench_nodes/road_node"
    assert node.exists()
    assert (inst / "bench_nodes/share/bench_nodes/config/envelope.yaml").exists()
    assert (inst / "sim_nodes/lib/sim_nodes/bench_node").exists()
    # run the installed node from the install tree only (not the repo's editable install)
    site = next((inst / "bench_nodes/lib").glob("python3*/site-packages"))
    sim_site = next((inst / "sim_nodes/lib").glob("python3*/site-packages"))
    env["PYTHONPATH"] = f"{site}{os.pathsep}{sim_site}"
    out = subprocess.run(
        [sys.executable, "-c", "import bench_nodes.road_node as m; print(m.__file__)"],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=60,
    )
    assert out.returncode == 0 and str(site) in out.stdout, out.stderr
    bad = subprocess.run(
        [sys.executable, str(node), "--ros-args", "-p", "road_class:=Z"],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=60,
    )
    assert bad.returncode == 2 and "unknown ISO 8608 road class" in bad.stderr
    # the bench node finds its shipped suspension files in the installed package
    bad = subprocess.run(
        [sys.executable, str(inst / "sim_nodes/lib/sim_nodes/bench_node"), "--ros-args",
         "-p", "suspension:=hp_imaginary"],
        env=env, capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert bad.returncode == 2 and "shipped: air_spring, hp_optimised" in bad.stderr, bad.stderr
