"""The operator console's control: who may act, what runs, and the event log.

One browser session controls; the others view until control is handed over (released, or
the controller's page stops polling for ``STALE_S``). A run or campaign is validated as the
CLI validates it and pre-flighted before it may start, then runs as ``vbench run`` /
``vbench campaign``, the same processes the CLI starts, on the console's ROS domain. Every
press, state change and trip is an event: on the page, in ``events.jsonl`` of the console's
folder, and on ``/vbench/events`` into the run's bag.
"""

from __future__ import annotations

import json
import os
import secrets
import signal
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from vbench_cli.road import road_report, spec_from_args
from vbench_cli.run import prepare, run_parser
from vbench_core.campaign import campaign_runs, load_campaign
from vbench_core.errors import ConfigError
from vbench_core.eta import fmt_duration, remaining_s
from vbench_core.events import ERROR, FATAL, INFO, WARN, Event
from vbench_core.grammar import OneLineParser
from vbench_core.station import meters, page_state

STALE_S = 15.0
"""A controlling page that has not polled for this long (s) gives control up."""
POLL_S = 0.1
"""The monitor's period (s): state changes, trips and the end of a run."""


class InputError(ConfigError):
    """A request the console refuses: one line for the page."""


class _Raising(OneLineParser):
    def error(self, message: str) -> Any:  # type: ignore[override]
        raise InputError(message)


@dataclass
class RunRequest:
    """What the operator chose: a run (its road and suspension) or a campaign file."""

    kind: str  # "run" or "campaign"
    suspension: str = "hp_original"
    road_class: str = "D"
    speed_kmh: float = 15.0
    duration_s: float = 20.0
    seed: int = 1
    highpass_hz: float | None = 0.1
    realtime: bool = True
    campaign: str = ""
    foxglove: bool = False  # serve the run live to Foxglove (vbench run --foxglove)

    def argv(self) -> list[str]:
        """``vbench run`` arguments of a run (without the console's own)."""
        a = [
            "--suspension",
            self.suspension,
            "--class",
            self.road_class,
            "--speed-kmh",
            f"{self.speed_kmh:g}",
            "--duration-s",
            f"{self.duration_s:g}",
            "--seed",
            str(self.seed),
        ]
        if self.highpass_hz:
            a += ["--highpass-hz", f"{self.highpass_hz:g}"]
        return a + self.live()

    def live(self) -> list[str]:
        """The live feed's option, for a run or a campaign."""
        return ["--foxglove"] if self.foxglove else []


@dataclass
class Session:
    """One browser page."""

    id: str
    seen: float
    label: str = ""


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
    links: dict[str, str] = field(default_factory=dict)
    stderr_tail: list[str] = field(default_factory=list)
    first: tuple[float, float] | None = None  # (monotonic s, sample) of the first sample seen


class Station:
    """The console's state and its actions (thread-safe)."""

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
        self.sessions: dict[str, Session] = {}
        self.controller: str | None = None
        self.events: list[Event] = []
        self.carry: list[Event] = []  # events since the last run's bag closed: into the next
        self.job: Job | None = None
        self.latched = ""  # the trip check that latched ("" after a reset)
        self.latched_reason = ""
        self.preflight: dict[str, Any] | None = None
        self.history: list[str] = []
        self._road_state: str | None = None
        self._trip_logged = False
        self._warned = ""
        self._stop = threading.Event()
        self._log = out / "events.jsonl"
        self._monitor = threading.Thread(target=self._watch, daemon=True)
        self._monitor.start()

    # -- sessions and authority -----------------------------------------------------------
    def join(self) -> dict[str, Any]:
        """A new page: a session, in control when nobody is."""
        with self.lock:
            sid = secrets.token_hex(8)
            self.sessions[sid] = Session(sid, time.monotonic(), f"console/{sid[:6]}")
            if self.controller is None:
                self.controller = sid
            return {"session": sid, "who": self.sessions[sid].label}

    def _session(self, sid: str) -> Session:
        s = self.sessions.get(sid)
        if s is None:
            raise InputError("unknown console session: reload the page")
        s.seen = time.monotonic()
        return s

    def _require_control(self, sid: str) -> Session:
        s = self._session(sid)
        self._expire()
        if self.controller != sid:
            holder = self.sessions.get(self.controller or "")
            who = holder.label if holder else "nobody"
            raise InputError(
                f"view-only: {who} has control (it can hand control over, or take it when free)"
            )
        return s

    def _expire(self) -> None:
        c = self.sessions.get(self.controller or "")
        if c is not None and time.monotonic() - c.seen > STALE_S:
            self._event(INFO, c.label, f"control released (page silent for {STALE_S:g} s)")
            self.controller = None

    def claim(self, sid: str) -> None:
        """Take control when it is free."""
        with self.lock:
            s = self._session(sid)
            self._expire()
            if self.controller not in (None, sid):
                holder = self.sessions[self.controller].label  # type: ignore[index]
                raise InputError(f"{holder} has control: it must hand it over first")
            self.controller = sid
            self._event(INFO, s.label, "took control")

    def release(self, sid: str) -> None:
        """Hand control over: any page may take it."""
        with self.lock:
            s = self._require_control(sid)
            self.controller = None
            self._event(INFO, s.label, "handed control over")

    # -- the event log --------------------------------------------------------------------
    def _event(self, level: int, who: str, text: str, stamp_ns: int | None = None) -> Event:
        ev = Event(self.node.sample_clock_ns() if stamp_ns is None else stamp_ns, level, who, text)
        self.events.append(ev)
        with self._log.open("a") as fh:
            fh.write(json.dumps(asdict(ev)) + "\n")
        if self.node.events_pub is not None:
            self.node.publish_event(ev)
        else:
            self.carry.append(ev)
        return ev

    # -- choosing and pre-flight ----------------------------------------------------------
    def check(self, sid: str, req: RunRequest) -> dict[str, Any]:
        """Validate the choice as the CLI does and pre-flight its road; the verdict."""
        with self.lock:
            self._session(sid)
        if req.kind == "campaign":
            path = self._campaign_path(req.campaign)
            camp = load_campaign(path)
            if "drive" in camp:
                raise InputError("a campaign of drive files is run from the CLI")
            road = RunRequest(
                "run",
                suspension=camp["suspensions"][0],
                road_class=str(camp["road_class"]),
                speed_kmh=float(camp["speed_kmh"]),
                duration_s=float(camp["duration_s"]),
                highpass_hz=camp["highpass_hz"] or None,
            )
            report = self._road(road)
            runs = [
                {"name": r.name, "suspension": r.suspension, "seed": r.seed}
                for r in campaign_runs(camp)
            ]
            report["runs"] = runs
        else:
            report = self._road(req)
        verdict = {
            "request": asdict(req),
            "ok": bool(report["preflight_ok"]),
            "violations": report["violations"],
            "warnings": report["warnings"],
            "suggestions": report["suggestions"],
            "peaks": {
                "stroke_mm": round(report["peak_stroke_m"] * 1e3, 1),
                "velocity_mps": round(report["peak_velocity_mps"], 3),
                "force_kn": round(report["peak_force_n"] / 1e3, 1),
            },
            "runs": report.get("runs", []),
        }
        with self.lock:
            self.preflight = verdict
        return verdict

    def _campaign_path(self, name: str) -> Path:
        files = {p.name: p for p in self.campaigns.glob("*.yaml")}
        if name not in files:
            raise InputError(f"no campaign {name!r} in {self.campaigns}")
        return files[name]

    def _road(self, req: RunRequest) -> dict[str, Any]:
        """The CLI's own parse, validation and pre-flight of ``vbench run``'s road."""
        ns = run_parser("vbench run", parser_class=_Raising).parse_args(req.argv())
        spec = spec_from_args(ns)
        prepare(ns, ns.suspension, self.out / ".preflight-never-written", spec)
        report, _, _ = road_report(ns)
        return report

    def campaign_names(self) -> list[str]:
        """The campaign files offered."""
        return sorted(p.name for p in self.campaigns.glob("*.yaml"))

    # -- start, stop, e-stop, reset -------------------------------------------------------
    def start(self, sid: str, req: RunRequest) -> None:
        """Start the run or campaign that passed pre-flight."""
        with self.lock:
            s = self._require_control(sid)
            if self.job is not None and self.job.exit_code is None:
                raise InputError("a run is under way: stop it first")
            if self.latched:
                raise InputError(f"reset first: {self.latched_reason}")
            if self.preflight is None or self.preflight["request"] != asdict(req):
                raise InputError("run the pre-flight check of this choice first")
            if not self.preflight["ok"]:
                raise InputError("pre-flight refused this choice: see its verdict")
            stamp = time.strftime("%Y%m%d-%H%M%S")
            folder = self.out / f"{req.kind}-{stamp}-{secrets.token_hex(2)}"
            cmd = [self.vbench]
            if req.kind == "campaign":
                cmd += ["campaign", str(self._campaign_path(req.campaign)), "--out", str(folder)]
                cmd += req.live()
            else:
                cmd += ["run", *req.argv(), "--out", str(folder), "--json"]
            cmd += ["--domain-id", str(self.domain_id)]
            if self.hardware:
                cmd += ["--hardware", "--realtime"]
            elif req.realtime:
                cmd.append("--realtime")
            self.node.reset_run()
            self.node.open_events()
            for ev in self.carry:  # the reset's acknowledgement, and what came after the last bag
                self.node.publish_event(ev)
            self.carry.clear()
            what = req.campaign if req.kind == "campaign" else " ".join(req.argv())
            self._event(INFO, s.label, f"start {req.kind}: {what}")
            proc = subprocess.Popen(
                cmd,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                env=dict(os.environ),
                start_new_session=True,  # the console's Ctrl-C is not the run's
            )
            queue = [dict(r, outcome="queued") for r in self.preflight.get("runs", [])]
            self.job = Job(req, proc, folder, time.monotonic(), queue)
            self.history = ["pre-flight"]
            self._road_state = None
            self._trip_logged, self._warned = False, ""
            threading.Thread(target=self._read_stderr, args=(self.job,), daemon=True).start()

    def stop(self, sid: str) -> None:
        """Stop: the road tapers out through its stop service (a campaign ends after it)."""
        with self.lock:
            s = self._require_control(sid)
            job = self.job
            if job is None or job.exit_code is not None:
                raise InputError("no run is under way")
            self._event(INFO, s.label, "stop pressed")
            if job.request.kind == "campaign":  # the campaign's own Ctrl-C: taper, then end
                os.killpg(job.proc.pid, signal.SIGINT)
            elif not self.node.request_stop():
                raise InputError("the road node's stop service is not up yet: try again")

    def estop(self, sid: str) -> None:
        """E-STOP, from any page: the latched e-stop; a campaign runs no further run."""
        with self.lock:
            s = self._session(sid)
            self.node.estop(True)
            self._event(FATAL, s.label, "E-STOP pressed")
            job = self.job
            if not self.latched:
                self.latched, self.latched_reason = "estop", f"e-stop pressed by {s.label}"
            if job is not None and job.exit_code is None and job.request.kind == "campaign":
                os.killpg(job.proc.pid, signal.SIGINT)

    def reset(self, sid: str, acknowledged: str) -> None:
        """Reset after a trip or an e-stop, once the operator acknowledged its reason."""
        with self.lock:
            s = self._require_control(sid)
            if not self.latched:
                raise InputError("nothing to reset: no trip or e-stop is latched")
            if self.job is not None and self.job.exit_code is None:
                raise InputError("the run is still tapering out: wait for it to end")
            if acknowledged.strip() != self.latched_reason:
                raise InputError(f"acknowledge the reason first: {self.latched_reason}")
            self.node.estop(False)
            self._event(INFO, s.label, f"reset, acknowledged: {self.latched_reason}")
            self.latched = self.latched_reason = ""

    # -- watching the run -----------------------------------------------------------------
    def _read_stderr(self, job: Job) -> None:
        assert job.proc.stderr is not None
        for line in job.proc.stderr:
            line = line.rstrip("\n").split("\r")[-1]
            if not line.strip():
                continue
            with self.lock:
                job.stderr_tail = [*job.stderr_tail, line][-20:]
                if line.startswith("run ") and "/" in line.split(":")[0]:
                    k = int(line.split()[1].split("/")[0])
                    for i, q in enumerate(job.queue):
                        if i == k - 1:
                            q["outcome"] = "running"
                    self.node.reset_run()
                    self.node.open_events()
                    job.first = None  # each run of a campaign has its own pace and total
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
        if road.get("state") and road.get("state") != self._road_state:
            self._road_state = road["state"]
            st = self._state(snap)
            if not self.history or self.history[-1] != st:
                self.history.append(st)
                self._event(INFO, "vbench_road", f"state {st}")
        if sup.get("tripped") and not self._trip_logged:  # once a run: the supervisor's word
            self._trip_logged = True
            check = sup.get("trip_check", "")
            if not self.latched:
                self.latched, self.latched_reason = check, f"{check}: {sup['tripped']}"
            stamp = int(sup["trip_stamp_ns"]) if sup.get("trip_stamp_ns") else None
            self._event(
                FATAL if check == "estop" else ERROR,
                "vbench_supervisor",
                f"trip ({check}: {sup['tripped']})",
                stamp,
            )
        elif sup.get("warnings") and not self._warned:
            self._warned = sup["warnings"]
            self._event(WARN, "vbench_supervisor", f"warning: {sup['warnings']}")
        job = self.job
        if job is not None and job.exit_code is None and job.proc.poll() is not None:
            self._finished(job)

    def _finished(self, job: Job) -> None:
        job.exit_code = job.proc.returncode
        out = job.proc.stdout.read() if job.proc.stdout else ""
        job.outcome = _outcome(job.exit_code)
        if job.request.kind == "campaign":
            done = job.folder / job.request.campaign.removesuffix(".yaml")
            results = _campaign_results(job.folder)
            for q, r in zip(job.queue, results, strict=False):
                q["outcome"] = r.get("outcome", "?")
            for q in job.queue[len(results) :]:
                q["outcome"] = "not run"
            bags = done
        else:
            try:
                res = json.loads(out) if out.strip() else {}
            except ValueError:
                res = {}
            bags = Path(res["bag"]) if res.get("bag") else job.folder
        last = job.stderr_tail[-1] if job.stderr_tail else ""
        self._event(
            INFO if job.exit_code == 0 else WARN,
            "console",
            f"{job.request.kind} ended: {job.outcome} (exit {job.exit_code})"
            + (f": {last}" if job.exit_code == 2 and last else ""),
        )
        end = self.latched and ("e-stopped" if self.latched == "estop" else "tripped")
        end = end or "stopped"
        if not self.history or self.history[-1] != end:
            self.history.append(end)
        self.node.close_events()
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
        active = self.job is not None and self.job.exit_code is None
        return page_state(
            active=active,
            road_state=road.get("state"),
            trip=sup.get("tripped", "") if active else "",
            trip_check=sup.get("trip_check", ""),
            latched=self.latched,
        )

    # -- what the page polls --------------------------------------------------------------
    def view(self, sid: str) -> dict[str, Any]:
        """Everything the page shows, for one session."""
        with self.lock:
            s = self._session(sid)
            self._expire()
            snap = self.node.snapshot()
            road = snap["status"].get("vbench_road", {})
            sup = snap["status"].get("vbench_supervisor", {})
            rec = snap["status"].get("vbench_recorder", {})
            least = {
                k.split(":", 1)[1]: float(v)
                for k, v in sup.items()
                if k.startswith("margin:") and v not in ("", None)
            }
            job = self.job
            t0 = self.events[0].stamp_ns if self.events else 0
            first = self.node.first_stamp_ns or t0
            sample = int(road.get("sample") or 0)
            total = int(road.get("total_samples") or 0)
            elapsed = time.monotonic() - job.started if job else 0.0
            left = None
            if job and job.exit_code is None:
                if job.first is None and sample > 0:
                    job.first = (time.monotonic(), sample)
                left = remaining_s(job.first, sample, total, time.monotonic())
            return {
                "mode": "HARDWARE" if self.hardware else "SIMULATED",
                "session": s.id,
                "who": s.label,
                "control": self.controller == sid,
                "controller": self.sessions[self.controller].label
                if self.controller in self.sessions
                else None,
                "state": self._state(snap),
                "history": list(self.history),
                "reason": self.latched_reason,
                "traces": snap["traces"],
                "meters": meters(snap["present"], self.limits, least),
                "progress": {
                    "sample": sample,
                    "total": total,
                    "elapsed": fmt_duration(elapsed) if job else "",
                    "remaining": fmt_duration(left) if left is not None else "",
                    "queue": job.queue if job else [],
                },
                "recorder": {
                    "received": {
                        k.split(":", 1)[1]: v for k, v in rec.items() if k.startswith("received:")
                    },
                    "gaps": rec.get("gaps", ""),
                    "bag": str(job.folder) if job else "",
                },
                "preflight": self.preflight,
                "job": None
                if job is None
                else {
                    "kind": job.request.kind,
                    "outcome": job.outcome,
                    "exit_code": job.exit_code,
                    "links": dict(job.links),
                },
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

    def close(self) -> None:
        """Stop watching; a run under way is asked to stop (it tapers out)."""
        self._stop.set()
        job = self.job
        if job is not None and job.exit_code is None:
            os.killpg(job.proc.pid, signal.SIGINT)
            job.proc.wait(timeout=60)


def _outcome(code: int | None) -> str:
    return {
        0: "completed",
        1: "stopped",
        2: "refused",
        3: "stopped",
        4: "tripped",
        5: "incomplete",
        130: "interrupted",
    }.get(code or 0, f"exit {code}")


def _campaign_results(folder: Path) -> list[dict[str, Any]]:
    for p in folder.glob("*/campaign.json"):
        try:
            return list(json.loads(p.read_text())["runs"])
        except (OSError, ValueError, KeyError):
            return []
    return []


NUMBERS = {"speed_kmh": float, "duration_s": float, "seed": int, "highpass_hz": float}
TEXTS = ("suspension", "road_class", "campaign")
FLAGS = ("realtime", "foxglove")


def _field(name: str, value: Any) -> Any:
    """One field of the page's JSON, converted; a wrong type is one line."""
    if name in NUMBERS:
        if value in (None, ""):
            if name == "highpass_hz":
                return None  # none: no high-pass
            raise InputError(f"{name.replace('_', ' ')}: give a number")
        try:
            return NUMBERS[name](value)
        except (TypeError, ValueError):
            raise InputError(f"{name.replace('_', ' ')}: not a number: {value!r}") from None
    if name in TEXTS and not isinstance(value, str):
        raise InputError(f"{name}: not a string")
    if name in FLAGS and not isinstance(value, bool):
        raise InputError(f"{name}: not true or false")
    return value


def request_from(body: dict[str, Any]) -> RunRequest:
    """A RunRequest from the page's JSON, every field checked (types and known names)."""
    if not isinstance(body, dict):
        raise InputError("the request is not a JSON object")
    extra = set(body) - set(RunRequest.__dataclass_fields__)
    if extra:
        raise InputError(f"unknown field(s): {', '.join(sorted(extra))}")
    if body.get("kind") not in ("run", "campaign"):
        raise InputError("kind must be 'run' or 'campaign'")
    return RunRequest(**{k: _field(k, v) for k, v in body.items()})
