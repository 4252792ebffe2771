"""Tests of the bag format (vbench_bag)."""
