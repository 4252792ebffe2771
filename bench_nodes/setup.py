"""ament_python package definition of bench_nodes (colcon build in ros_ws/)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "bench_nodes"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={"vbench_core": ["config/*.yaml"], "vbench_ros": ["config/*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (
            f"share/{PACKAGE}/config",
            glob("vbench_core/config/*.yaml") + glob("vbench_ros/config/*.xml"),
        ),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="vbench developers",
    maintainer_email="vbench@example.org",
    description="vbench bench side: road signal, safety, recording, CLI orchestration",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "road_node = bench_nodes.road_node:main",
            "recorder = bench_nodes.recorder:main",
            "supervisor = bench_nodes.supervisor:main",
            "replay = bench_nodes.replay:main",
            "rerun_bridge = bench_nodes.rerun_bridge:main",
            "foxglove_bridge = bench_nodes.foxglove_bridge:main",
        ],
    },
)
