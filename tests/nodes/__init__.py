"""Tests of the ROS nodes over real DDS (bench_nodes, sim_nodes)."""
