"""Exception types of the bench_nodes package.

The CLI turns any :class:`VbenchError` into one line on stderr and exit code 2.
"""


class VbenchError(Exception):
    """Base of every error a user can cause (bad input, refused run)."""


class ConfigError(VbenchError):
    """A config file or argument is missing, malformed or out of range."""


class PreflightError(VbenchError):
    """A drive profile would leave the actuator envelope."""
