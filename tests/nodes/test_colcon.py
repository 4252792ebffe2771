"""The ROS packages build with colcon in a copy of the workspace, and the node runs from it."""

from __future__ import annotations

import os
import re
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
    # every console script of the workspace imports from the install alone: the venv's editable
    # install of the repo (its meta-path finder) is taken away, so a dependency on a package that
    # is not in the workspace (say `analysis`) fails here
    scripts = {}
    for s_dir in (site, sim_site):
        for ep in s_dir.glob("*.egg-info/entry_points.txt"):
            for line in ep.read_text().splitlines():
                if "=" in line and ":" in line:
                    name, target = (x.strip() for x in line.split("=", 1))
                    scripts[name] = target.split(":")[0]
    assert set(scripts) >= {
        "road_node",
        "recorder",
        "supervisor",
        "replay",
        "rerun_bridge",
        "foxglove_bridge",
        "bench_node",
    }, scripts
    probe = """
import importlib, sys
repo, venv, inst, *mods = sys.argv[1:]
sys.meta_path = [f for f in sys.meta_path if "__editable__" not in getattr(f, "__module__", "")]
sys.path = [p for p in sys.path if p.startswith(venv) or not p.startswith(repo)]
try:
    import analysis
    raise SystemExit("analysis importable: the editable install is still on the path")
except ModuleNotFoundError:
    pass
for mod in mods:
    m = importlib.import_module(mod)
    assert m.__file__.startswith(inst), (mod, m.__file__)
ours = [n for n in sys.modules if n.split(".")[0] in ("bench_nodes", "sim_nodes", "vbench_core",
                                                 "vbench_bag", "vbench_physics", "vbench_ros")]
bad = [n for n in ours if getattr(sys.modules[n], "__file__", None)
       and not sys.modules[n].__file__.startswith(inst)]
assert not bad and "analysis" not in sys.modules, bad
print(" ".join(sorted({n.split(".")[0] for n in sys.modules})))
print(len(ours))
"""
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            probe,
            str(REPO),
            str(BIN.parent),
            str(inst),
            *sorted(set(scripts.values())),
        ],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert out.returncode == 0 and int(out.stdout.split()[-1]) > 10, out.stdout + out.stderr
    # the ROS packages the nodes import are declared (rclpy's own interfaces aside)
    imported = set(out.stdout.splitlines()[-2].split())
    ros = {m for m in imported if m == "rclpy" or m.endswith(("_msgs", "_srvs", "_interfaces"))}
    ros -= {"rcl_interfaces", "type_description_interfaces"}  # rclpy's
    declared = set()
    for pkg in ("bench_nodes", "sim_nodes"):
        xml = (inst / pkg / "share" / pkg / "package.xml").read_text()
        declared |= set(re.findall(r"<exec_depend>([^<]+)</exec_depend>", xml))
    assert len(ros) >= 6 and ros <= declared, ros - declared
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
        [
            sys.executable,
            str(inst / "sim_nodes/lib/sim_nodes/bench_node"),
            "--ros-args",
            "-p",
            "suspension:=hp_imaginary",
        ],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert bad.returncode == 2 and "shipped: air_spring, hp_optimised" in bad.stderr, bad.stderr
