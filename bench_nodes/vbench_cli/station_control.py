"""The operator console's control: what runs, the presses, the latch, and the event log.

A choice is checked and pre-flighted (:mod:`vbench_cli.console_request`) before it may start;
it runs as ``vbench run`` / ``vbench campaign``, the same processes the CLI starts, on the
console's ROS domain. Who may press what is :mod:`vbench_cli.console_sessions`'s; E-STOP is
every page's, known or not. A trip or an e-stop latches until a reset acknowledges its reason;
the latch is kept in the console's folder, so a restarted console is still latched.

Every press, state change, warning and trip is an event: on the page, in ``events.jsonl`` of
the console's folder, and on ``/vbench/events`` into a bag. A run's events go out on a publisher
made for that run (transient local: its recorder gets those before its discovery too), from
the start until its road has ended; what comes after (its end, a reset and its acknowledgement)
is carried into the next run's bag.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from vbench_cli.console_request import InputError, RunRequest, campaign_path, preflight
from vbench_cli.console_sessions import Sessions
from vbench_core.eta import fmt_duration, remaining_s
from vbench_core.events import ERROR, FATAL, INFO, WARN, Event
from vbench_core.station import meters, page_state

POLL_S = 0.1
"""The monitor's period (s): state changes, trips and the end of a run."""
CLOSE_GRACE_S = 0.3
"""After the road has ended, events still go to its run's bag this long (s): the supervisor's
last status (10 Hz) comes in it; the recorder stops later than that."""
CARRY_MAX = 90
"""Events carried into the next bag, at most (the newest; the topic keeps 100)."""
OUTCOMES = {
    0: "completed",
    2: "refused",
    3: "stopped",
    4: "tripped",
    5: "incomplete",
    130: "interrupted",
}
"""A run's or campaign's exit code as the page names it (vbench_core/exitcodes.py)."""


@dataclass
class Job:
    """The run or campaign under way (or the last one)."""

    request: RunRequest
    proc: subprocess.Popen[str]
    folder: Path
    started: float
    queue: list[dict[str, Any]] = field(default_factory=list)
    outcome: str = ""
    exit_code: int | None = None
    ended: float | None = None
    links: dict[str, str] = field(default_factory=dict)
    stderr_tail: list[str] = field(default_factory=list)
    first: tuple[float, float] | None = None  # (monotonic s, sample) of the first sample seen
    stdout: str = ""

    def active(self) -> bool:
        """Whether its process still runs."""
        return self.exit_code is None

    def interrupt(self) -> None:
        """The process's own Ctrl-C: a run tapers out; a campaign ends after it."""
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.proc.pid, signal.SIGINT)


class Station:
    """The console's state and its actions (thread-safe: one lock around each)."""

    def __init__(
        self,
        node: Any,
        *,
        out: Path,
        campaigns: Path,
        hardware: bool,
        domain_id: int,
        limits: Any,
        vbench: str,
    ) -> None:
        self.node = node
        self.out, self.campaigns, self.hardware = out, campaigns, hardware
        self.domain_id, self.limits, self.vbench = domain_id, limits, vbench
        self.lock = threading.RLock()
        self.sessions = Sessions()
        self.events: list[Event] = []
        self.carry: list[Event] = []
        self.job: Job | None = None
        self.preflights: dict[str, dict[str, Any]] = {}  # per page: its last verdict
        self.history: list[str] = []
        self._road_state: str | None = None
        self._trip_logged, self._warned = False, ""
        self._close_at: float | None = None
        self._log, self._latch_file = out / "events.jsonl", out / "latched.json"
        self.latched, self.latched_reason = "", ""
        if self._latch_file.exists():  # a restarted console is as latched as it was
            saved = json.loads(self._latch_file.read_text())
            self._latch(saved["check"], saved["reason"])
            self.node.estop(True)
            self._event(FATAL, "console", f"restarted latched: {self.latched_reason}")
        self._stop = threading.Event()
        self._monitor = threading.Thread(target=self._watch, daemon=True)
        self._monitor.start()

    # -- pages ----------------------------------------------------------------------------
    def join(self) -> dict[str, Any]:
        """A new page (in control when nobody is)."""
        with self.lock:
            s = self.sessions.join()
            return {"session": s.id, "who": s.label}

    def claim(self, sid: str) -> None:
        """Take control when it is free."""
        with self.lock:
            self._event(INFO, self.sessions.claim(sid).label, "took control")

    def release(self, sid: str) -> None:
        """Hand control over."""
        with self.lock:
            self._event(INFO, self.sessions.release(sid).label, "handed control over")

    # -- the event log and the latch ------------------------------------------------------
    def _event(self, level: int, who: str, text: str, stamp_ns: int | None = None) -> Event:
        ev = Event(self.node.sample_clock_ns() if stamp_ns is None else stamp_ns, level, who, text)
        self.events.append(ev)
        with self._log.open("a") as fh:
            fh.write(json.dumps(asdict(ev)) + "\n")
        if self.node.events_pub is not None:
            self.node.publish_event(ev)
        else:
            self.carry = [*self.carry, ev][-CARRY_MAX:]
        return ev

    def _open_bag_events(self) -> None:
        """A run's recorder is coming: a new event publisher, and what was carried."""
        self.node.open_events()
        for ev in self.carry:
            self.node.publish_event(ev)
        self.carry = []

    def _latch(self, check: str, reason: str) -> None:
        self.latched, self.latched_reason = check, reason
        self._latch_file.write_text(json.dumps({"check": check, "reason": reason}))

    # -- choosing and pre-flight ----------------------------------------------------------
    def check(self, sid: str, req: RunRequest) -> dict[str, Any]:
        """Validate the choice as the CLI does and pre-flight its road(s); the verdict, kept
        for this page."""
        with self.lock:
            self.sessions.get(sid)
        verdict = preflight(req, self.campaigns, self.out)
        with self.lock:
            self.preflights[sid] = verdict
        return verdict

    def campaign_names(self) -> list[str]:
        """The campaign files offered."""
        return sorted(p.name for p in self.campaigns.glob("*.yaml"))

    # -- start, stop, e-stop, reset -------------------------------------------------------
    def start(self, sid: str, req: RunRequest) -> None:
        """Start the run or campaign that passed this page's pre-flight."""
        with self.lock:
            s = self.sessions.require_control(sid)
            if self.job is not None and self.job.active():
                raise InputError("a run is under way: stop it first")
            if self.latched:
                raise InputError(f"reset first: {self.latched_reason}")
            verdict = self.preflights.get(sid)
            if verdict is None or verdict["request"] != asdict(req):
                raise InputError("run the pre-flight check of this choice first")
            if not verdict["ok"]:
                raise InputError("pre-flight refused this choice: see its verdict")
            folder = self.out / f"{req.kind}-{time.strftime('%Y%m%d-%H%M%S')}-{os.urandom(2).hex()}"
            cmd = [self.vbench]
            if req.kind == "campaign":
                cmd += ["campaign", str(campaign_path(self.campaigns, req.campaign))]
                cmd += ["--out", str(folder), *req.live()]
            else:
                cmd += ["run", *req.argv(), "--out", str(folder), "--json"]
            cmd += ["--domain-id", str(self.domain_id)]
            if self.hardware:
                cmd += ["--hardware", "--realtime"]
            elif req.realtime:
                cmd.append("--realtime")
            self.node.reset_run()
            self._open_bag_events()  # the first run's (a campaign's "run 1/n" keeps it)
            what = req.campaign if req.kind == "campaign" else " ".join(req.argv())
            self._event(INFO, s.label, f"start {req.kind}: {what}")
            proc = subprocess.Popen(
                cmd,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                start_new_session=True,  # the console's Ctrl-C is not the run's
            )
            queue = [dict(r, outcome="queued") for r in verdict.get("runs", [])]
            self.job = Job(req, proc, folder, time.monotonic(), queue)
            self.history = ["pre-flight"]
            self._new_run()
            for stream, reader in (
                (proc.stderr, self._read_stderr),
                (proc.stdout, self._read_stdout),
            ):
                threading.Thread(target=reader, args=(self.job, stream), daemon=True).start()

    def _new_run(self) -> None:
        self._road_state = None
        self._trip_logged, self._warned = False, ""
        self._close_at: float | None = None

    def stop(self, sid: str) -> None:
        """Stop: the road tapers out through its stop service; a campaign ends after it (its
        own Ctrl-C, which the runner turns into that stop)."""
        with self.lock:
            s = self.sessions.require_control(sid)
            job = self.job
            if job is None or not job.active():
                raise InputError("no run is under way")
            if job.request.kind == "campaign" or not self.node.request_stop():
                job.interrupt()  # before the road's service is up, the runner asks for it
            self._event(INFO, s.label, "stop pressed")

    def estop(self, sid: str) -> None:
        """E-STOP, from any page (known or not): the latched e-stop first, then the rest."""
        self.node.estop(True)
        with self.lock:
            page = self.sessions.find(sid)
            who = page.label if page else "console/unknown-page"
            self._event(FATAL, who, "E-STOP pressed")
            if not self.latched:
                self._latch("estop", f"e-stop pressed by {who}")
            job = self.job
            if job is not None and job.active() and job.request.kind == "campaign":
                job.interrupt()  # no further run of the campaign starts

    def reset(self, sid: str, acknowledged: str) -> None:
        """Reset after a trip or an e-stop, once the operator acknowledged its reason."""
        with self.lock:
            s = self.sessions.require_control(sid)
            if not self.latched:
                raise InputError("nothing to reset: no trip or e-stop is latched")
            if self.job is not None and self.job.active():
                raise InputError("the run is still tapering out: wait for it to end")
            if acknowledged.strip() != self.latched_reason:
                raise InputError(f"acknowledge the reason first: {self.latched_reason}")
            self.node.estop(False)
            self._event(INFO, s.label, f"reset, acknowledged: {self.latched_reason}")
            self.latched = self.latched_reason = ""
            self._latch_file.unlink(missing_ok=True)

    # -- watching the run -----------------------------------------------------------------
    def _read_stdout(self, job: Job, stream: Any) -> None:
        job.stdout = stream.read()  # drained as it comes: never a full pipe

    def _read_stderr(self, job: Job, stream: Any) -> None:
        for raw in stream:
            line = raw.rstrip("\n").split("\r")[-1]
            if not line.strip():
                continue
            with self.lock:
                job.stderr_tail = [*job.stderr_tail, line][-20:]
                head = line.split(":")[0].split()
                if len(head) == 2 and head[0] == "run" and "/" in head[1]:
                    self._campaign_run(job, int(head[1].split("/")[0]), line)

    def _campaign_run(self, job: Job, k: int, line: str) -> None:
        """``run k/n`` of a campaign: its queue row, and (after the first) its own bag's
        events, pace and flags."""
        for i, q in enumerate(job.queue):
            if i < k - 1 and q["outcome"] in ("queued", "running"):
                q["outcome"] = "ended"
            elif i == k - 1:
                q["outcome"] = "running"
        if k > 1:
            self.node.reset_run()
            self._open_bag_events()
            job.first = None
            self._new_run()
        self._event(INFO, "console", line.split(" (campaign ETA")[0])

    def _watch(self) -> None:
        while not self._stop.wait(POLL_S):
            try:
                with self.lock:
                    self._tick()
            except Exception as exc:  # the monitor must outlive any one bad status
                print(f"vbench console: monitor: {exc}", file=sys.stderr)

    def _tick(self) -> None:
        snap = self.node.snapshot()
        road = snap["status"].get("vbench_road", {})
        sup = snap["status"].get("vbench_supervisor", {})
        job = self.job
        if job is not None and job.active():
            self._follow(job, snap, road, sup)
            if job.proc.poll() is not None:
                self._finished(job)

    def _follow(self, job: Job, snap: dict[str, Any], road: dict, sup: dict) -> None:
        # the supervisor first: a trip's taper can end the road before its 10 Hz status says
        if sup.get("tripped") and not self._trip_logged:  # once a run: the supervisor's word
            self._trip_logged = True
            check = sup.get("trip_check", "")
            if not self.latched:
                self._latch(check, f"{check}: {sup['tripped']}")
            stamp = int(sup["trip_stamp_ns"]) if sup.get("trip_stamp_ns") else None
            level = FATAL if check == "estop" else ERROR
            self._event(level, "vbench_supervisor", f"trip ({check}: {sup['tripped']})", stamp)
            if job.request.kind == "campaign":
                job.interrupt()  # no further run starts on a tripped bench
        elif sup.get("warnings") and sup["warnings"] != self._warned:
            self._warned = sup["warnings"]
            self._event(WARN, "vbench_supervisor", f"warning: {sup['warnings']}")
        if road.get("state") and road["state"] != self._road_state:
            self._road_state = road["state"]
            st = self._state(snap)
            if not self.history or self.history[-1] != st:
                self.history.append(st)
                self._event(INFO, "vbench_road", f"state {st}")
            if road["state"] == "done":  # the recorder closes soon: then the rest to the next
                self._close_at = time.monotonic() + CLOSE_GRACE_S
        if self._close_at is not None and time.monotonic() >= self._close_at:
            self.node.close_events()
            self._close_at = None

    def _finished(self, job: Job) -> None:
        job.exit_code, job.ended = job.proc.returncode, time.monotonic()
        job.outcome = OUTCOMES.get(job.exit_code, f"exit {job.exit_code}")
        bags = job.folder
        if job.request.kind == "campaign":
            bags = job.folder / job.request.campaign.removesuffix(".yaml")
            results = _campaign_results(job.folder)
            for q, r in zip(job.queue, results, strict=False):
                q["outcome"] = r.get("outcome", "?")
            for q in job.queue[len(results) :]:
                q["outcome"] = "not run"
        last = job.stderr_tail[-1] if job.stderr_tail else ""
        self.node.close_events()
        self._event(
            INFO if job.exit_code == 0 else WARN,
            "console",
            f"{job.request.kind} ended: {job.outcome} (exit {job.exit_code})"
            + (f": {last}" if job.exit_code == 2 and last else ""),
        )
        end = "e-stopped" if self.latched == "estop" else "tripped" if self.latched else "stopped"
        if not self.history or self.history[-1] != end:
            self.history.append(end)
        if job.exit_code != 2:
            threading.Thread(target=self._products, args=(job, bags), daemon=True).start()

    def _products(self, job: Job, bags: Path) -> None:
        """The report and the .rrd of what was recorded, for the page's links."""
        report, rrd = job.folder / "report", job.folder / "runs.rrd"
        for cmd, key, path in (
            (
                [self.vbench, "compare", str(bags), "--report", str(report)],
                "report",
                report / "report.md",
            ),
            ([self.vbench, "view", str(bags), "--rrd", str(rrd)], "rrd", rrd),
        ):
            r = subprocess.run(cmd, capture_output=True, text=True)
            with self.lock:
                if r.returncode == 0 and path.exists():
                    job.links[key] = str(path.relative_to(self.out))
                else:
                    job.links[key + "_error"] = (r.stderr.strip().splitlines() or ["failed"])[-1]

    def _state(self, snap: dict[str, Any]) -> str:
        road = snap["status"].get("vbench_road", {})
        sup = snap["status"].get("vbench_supervisor", {})
        active = self.job is not None and self.job.active()
        return page_state(
            active=active,
            road_state=road.get("state"),
            trip=sup.get("tripped", "") if active else "",
            trip_check=sup.get("trip_check", ""),
            latched=self.latched,
        )

    # -- what the page polls --------------------------------------------------------------
    def view(self, sid: str) -> dict[str, Any]:
        """Everything the page shows, for one page."""
        with self.lock:
            s = self.sessions.get(sid)
            holder = self.sessions.holder()
            snap = self.node.snapshot()
            status = snap["status"]
            sup = status.get("vbench_supervisor", {})
            least = {
                k.split(":", 1)[1]: float(v)
                for k, v in sup.items()
                if k.startswith("margin:") and v
            }
            first = self.node.first_stamp_ns or (self.events[0].stamp_ns if self.events else 0)
            return {
                "mode": "HARDWARE" if self.hardware else "SIMULATED",
                "session": s.id,
                "who": s.label,
                "control": holder is not None and holder.id == sid,
                "controller": holder.label if holder else None,
                "state": self._state(snap),
                "history": list(self.history),
                "reason": self.latched_reason,
                "traces": snap["traces"],
                "meters": meters(snap["present"], self.limits, least),
                "progress": self._progress(status.get("vbench_road", {})),
                "recorder": self._recorder(status.get("vbench_recorder", {})),
                "preflight": self.preflights.get(sid),
                "job": None if self.job is None else self._job(self.job),
                "events": [
                    {
                        "t_s": round((e.stamp_ns - first) * 1e-9, 3),
                        "level": e.level,
                        "who": e.who,
                        "text": e.text,
                    }
                    for e in self.events[-200:]
                ],
                "campaigns": self.campaign_names(),
            }

    def _progress(self, road: dict[str, str]) -> dict[str, Any]:
        job = self.job
        sample, total = int(road.get("sample") or 0), int(road.get("total_samples") or 0)
        now = time.monotonic()
        left = None
        if job is not None and job.active():
            if job.first is None and sample > 0:
                job.first = (now, sample)
            left = remaining_s(job.first, sample, total, now)
        elapsed = ((job.ended or now) - job.started) if job else 0.0
        return {
            "sample": sample,
            "total": total,
            "elapsed": fmt_duration(elapsed) if job else "",
            "remaining": fmt_duration(left) if left is not None else "",
            "queue": job.queue if job else [],
        }

    def _recorder(self, rec: dict[str, str]) -> dict[str, Any]:
        return {
            "received": {
                k.split(":", 1)[1]: v for k, v in rec.items() if k.startswith("received:")
            },
            "gaps": rec.get("gaps", ""),
            "bag": str(self.job.folder) if self.job else "",
        }

    @staticmethod
    def _job(job: Job) -> dict[str, Any]:
        return {
            "kind": job.request.kind,
            "outcome": job.outcome,
            "exit_code": job.exit_code,
            "links": dict(job.links),
        }

    def close(self) -> None:
        """Stop watching; a run under way is asked to taper out, and ended if it does not."""
        self._stop.set()
        job = self.job
        if job is not None and job.active():
            job.interrupt()
            try:
                job.proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(job.proc.pid, signal.SIGTERM)


def _campaign_results(folder: Path) -> list[dict[str, Any]]:
    for p in folder.glob("*/campaign.json"):
        try:
            return list(json.loads(p.read_text())["runs"])
        except (OSError, ValueError, KeyError):
            return []
    return []
