"""Exception types of the bag floor: one for writing and recovery, one for reading, one base.

The CLI turns any of them (a :class:`vbench_core.errors.VbenchError`) into one line on stderr
and exit code 2.
"""

from vbench_core.errors import VbenchError


class BagError(VbenchError):
    """A bag cannot be written, read or recovered."""


class RecordingError(BagError):
    """A bag cannot be written or recovered."""


class BagReadError(BagError):
    """A bag cannot be read: not found, not MCAP, truncated, wrong profile, missing channel."""
