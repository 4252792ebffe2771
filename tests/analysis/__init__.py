"""Tests of analysis and design (analysis)."""
