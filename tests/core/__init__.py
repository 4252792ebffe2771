"""Tests of the pure core (vbench_core)."""
