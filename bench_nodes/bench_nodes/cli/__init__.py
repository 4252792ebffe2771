"""The ``vbench`` command line: one console script with subcommands."""
