"""The ``vbench`` command: the composition root. It may import every floor; nothing imports it."""
