"""Tests of the simulated bench's physics (vbench_physics)."""
