"""vbench simulated bench: quarter-car physics core and the node that stands in for hardware."""
