"""Tests of the vbench command (vbench_cli)."""
