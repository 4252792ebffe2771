"""vbench bench-side nodes: road signal, safety, recording, CLI orchestration."""
