"""vbench offline analysis: road spectra, metrics, reports (pure numpy/scipy, no ROS)."""
