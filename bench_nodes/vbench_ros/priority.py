"""Scheduling priority for the processes on the real-time path of a paced run.

On a shared computer, a paced run's road node, safety supervisor and bench driver compete for
the CPU with everything else on it. Starved, the supervisor falls behind the bench (its view of
the bench gets old: a lateness trip), and the road node behind its lead (an underrun). Both are
true trips, and both are what a loaded host made of a healthy bench, so these processes ask for
a higher scheduling priority (a lower nice value) than ordinary work. Measured with three busy
loops on two cores: see ``tests/bench/bench_spurious_trips.py``.

Linux keeps a nice value per thread, and a new thread inherits its creator's: every thread
this process has now is raised, and threads it starts later inherit the value. With
autogrouping on (``/proc/sys/kernel/sched_autogroup_enabled``, the default of most
distributions), the scheduler first shares the CPU between sessions, and a thread's nice value
counts only within its own session. A process that leads its own session (the runner starts
every node so) raises its session's too (``/proc/self/autogroup``, sched(7)); one started in
a terminal's session leaves that session's alone (it would raise every process of the terminal).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

REALTIME_NICE = -10
"""The nice value asked for: about nine times the CPU share of a nice-0 process (CFS
weights 9548 and 1024)."""


def raise_priority(nice: int = REALTIME_NICE) -> str:
    """Set every thread of this process to ``nice`` (never lower its priority); returns "" on
    success, else why not (without CAP_SYS_NICE, or an RLIMIT_NICE that allows it), for the
    node to log: the run goes on at the priority it had."""
    failed = ""
    for task in Path("/proc/self/task").iterdir():
        tid = int(task.name)
        try:
            if os.getpriority(os.PRIO_PROCESS, tid) > nice:
                os.setpriority(os.PRIO_PROCESS, tid, nice)
        except ProcessLookupError:  # a thread that has just ended
            continue
        except OSError as exc:
            failed = f"cannot raise the scheduling priority to nice {nice}: {exc.strerror}"
    group = Path("/proc/self/autogroup")
    if not failed and group.exists() and os.getsid(0) == os.getpid():
        try:
            group.write_text(f"{nice}\n")
        except OSError as exc:
            failed = f"cannot raise this session's scheduling priority to nice {nice}: {exc}"
    return failed


def raise_node_priority(node: Any) -> None:
    """:func:`raise_priority` for a node on the paced path; logs the outcome (an rclpy Node)."""
    failed = raise_priority()
    if failed:
        node.get_logger().warning(f"{failed}; a loaded host can make this node fall behind")
    else:
        node.get_logger().info(f"scheduling priority: nice {os.getpriority(os.PRIO_PROCESS, 0)}")
