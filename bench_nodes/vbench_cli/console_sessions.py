"""Who may act on the console: one page controls, every other views until control is handed
over (released, or the controlling page silent for ``STALE_S``). Not thread-safe on its own:
the station holds its lock around every call."""

from __future__ import annotations

import secrets
import time
from dataclasses import dataclass

from vbench_cli.console_request import InputError

STALE_S = 15.0
"""A controlling page that has not polled for this long (s) gives control up."""
FORGET_S = 600.0
"""A viewing page silent this long (s) is forgotten (it may join again)."""


@dataclass
class Session:
    """One browser page."""

    id: str
    seen: float
    label: str


class Sessions:
    """The pages, and which one is in control."""

    def __init__(self) -> None:
        self.pages: dict[str, Session] = {}
        self.controller: str | None = None

    def join(self) -> Session:
        """A new page, in control when nobody is."""
        self._forget()
        sid = secrets.token_hex(8)
        s = self.pages[sid] = Session(sid, time.monotonic(), f"console/{sid[:6]}")
        if self.controller is None:
            self.controller = sid
        return s

    def get(self, sid: str) -> Session:
        """The page, marked seen; an unknown one is refused."""
        s = self.pages.get(sid)
        if s is None:
            raise InputError("unknown console session: reload the page")
        s.seen = time.monotonic()
        return s

    def find(self, sid: str) -> Session | None:
        """The page, if it is one (the e-stop asks nobody to be known)."""
        return self.pages.get(sid)

    def holder(self) -> Session | None:
        """The page in control, if any (one silent for ``STALE_S`` has let go)."""
        c = self.pages.get(self.controller or "")
        if c is not None and time.monotonic() - c.seen > STALE_S:
            self.controller = None
            return None
        return c

    def require_control(self, sid: str) -> Session:
        """The page, which must be in control."""
        s = self.get(sid)
        holder = self.holder()
        if holder is None or holder.id != sid:
            who = holder.label if holder else "nobody"
            raise InputError(
                f"view-only: {who} has control (it can hand control over, or take it when free)"
            )
        return s

    def claim(self, sid: str) -> Session:
        """Take control when it is free."""
        s = self.get(sid)
        holder = self.holder()
        if holder is not None and holder.id != sid:
            raise InputError(f"{holder.label} has control: it must hand it over first")
        self.controller = sid
        return s

    def release(self, sid: str) -> Session:
        """Hand control over: any page may take it."""
        s = self.require_control(sid)
        self.controller = None
        return s

    def _forget(self) -> None:
        now = time.monotonic()
        for sid in [k for k, s in self.pages.items() if now - s.seen > FORGET_S]:
            if sid != self.controller:
                del self.pages[sid]
