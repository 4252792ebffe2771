"""vbench_ros.priority: the paced nodes' scheduling priority, read back from /proc (this machine
runs the tests as root, with CAP_SYS_NICE; elsewhere the refusal is the outcome checked)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from tests.conftest import REPO

PROBE = """
import os, threading, time
from pathlib import Path
from vbench_ros.priority import REALTIME_NICE, raise_priority
before = threading.Thread(target=time.sleep, args=(2,)); before.start()
note = raise_priority()
after = threading.Thread(target=time.sleep, args=(2,)); after.start()
nices = [os.getpriority(os.PRIO_PROCESS, int(t.name)) for t in Path("/proc/self/task").iterdir()]
group = Path("/proc/self/autogroup")
words = group.read_text().split() if group.exists() else []
print(repr(note), sorted(set(nices)), words[-1] if words else "-")
"""


def _probe(new_session: bool) -> tuple[str, str, str]:
    r = subprocess.run(
        [sys.executable, "-c", PROBE],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
        start_new_session=new_session,
    )
    assert r.returncode == 0, r.stderr
    note, nices, group = r.stdout.strip().rsplit(" ", 2)
    return note, nices, group


def test_every_thread_and_its_own_session_are_raised() -> None:
    """A session leader: all its threads (those before and after the call) and its session's
    autogroup at nice -10; or, without the privilege, the reason, and nothing changed."""
    note, nices, group = _probe(new_session=True)
    if os.geteuid() == 0:
        assert note == "''" and nices == "[-10]", (note, nices)
        assert group in ("-10", "-"), group
    else:
        assert "cannot raise" in note and nices == "[0]", (note, nices)


def test_a_terminal_session_is_left_alone() -> None:
    """Not a session leader (started in a terminal's, here this test's, session): its threads
    are raised, but the session's autogroup, which every process of the terminal shares, is
    not."""
    group_file = Path("/proc/self/autogroup")
    words = group_file.read_text().split() if group_file.exists() else []
    mine = words[-1] if words else "-"  # empty in the root task group (a container's, often)
    note, nices, group = _probe(new_session=False)
    if os.geteuid() == 0:
        assert note == "''" and nices == "[-10]", (note, nices)
    assert group == mine, (group, mine)
