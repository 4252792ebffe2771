"""The exit codes of ``vbench`` and of the bench's node processes, in one table.

====  ===========================  =====================================================
code  name                         meaning
====  ===========================  =====================================================
0     EXIT_OK / EXIT_COMPLETED     done; a run played its whole road and was recorded;
                                   ``bag recover``: the bag is intact or was repaired
1     EXIT_PREFLIGHT_FAILED        ``road check``: pre-flight refuses the road
1     EXIT_NOT_CONVERGED           ``drive iterate``: the best drive misses ``--goal``
1     EXIT_CHECK_FAILED            ``bench check``: a check of the bench failed
2     EXIT_BAD_INPUT               bad input (one line on stderr); nothing was created;
                                   ``bag recover``: the bag cannot be recovered
3     EXIT_STOPPED                 a run stopped early (the road node was asked to stop)
4     EXIT_TRIPPED                 a run tripped the safety supervisor
5     EXIT_INCOMPLETE              a run's bag is incomplete (or was recovered)
130   EXIT_INTERRUPTED             interrupted by Ctrl-C (128 + SIGINT 2)
141   EXIT_BROKEN_PIPE             the reader of the output went away (128 + SIGPIPE 13)
====  ===========================  =====================================================

A campaign exits with the largest code of its runs.
"""

from __future__ import annotations

EXIT_OK = 0
EXIT_COMPLETED = 0
EXIT_PREFLIGHT_FAILED = 1
EXIT_NOT_CONVERGED = 1
EXIT_CHECK_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_STOPPED = 3
EXIT_TRIPPED = 4
EXIT_INCOMPLETE = 5
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141

OUTCOME_EXIT = {
    "completed": EXIT_COMPLETED,
    "stopped": EXIT_STOPPED,
    "tripped": EXIT_TRIPPED,
    "incomplete": EXIT_INCOMPLETE,
    "recovered": EXIT_INCOMPLETE,
}
"""The exit code of a run by its recorded outcome."""


def outcome_exit(outcome: str) -> int:
    """The exit code of a run whose recorded outcome is ``outcome`` (unknown: incomplete)."""
    return OUTCOME_EXIT.get(outcome, EXIT_INCOMPLETE)
