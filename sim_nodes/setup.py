"""ament_python package definition of sim_nodes (colcon build in ros_ws/)."""

from setuptools import find_packages, setup

PACKAGE = "sim_nodes"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={"vbench_physics": ["config/*.yaml", "config/suspensions/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="vbench developers",
    maintainer_email="vbench@example.org",
    description="vbench simulated bench: physics core and bench node",
    license="Apache-2.0",
    entry_points={"console_scripts": ["bench_node = sim_nodes.bench_node:main"]},
)
