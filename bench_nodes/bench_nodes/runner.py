"""Orchestration of one bench run: start the node processes, watch, stop them, summarise.

Used by ``vbench run`` and ``vbench campaign``. The nodes are separate processes talking DDS;
this module only starts them, follows the status topic for progress, and ends them cleanly:
road node first (it ramps out), then the bench, the supervisor, and last the recorder, which
closes the bag once everything sent has arrived.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from vbench_core import contract
from vbench_core.errors import VbenchError
from vbench_core.eta import fmt_duration, remaining_s
from vbench_ros import rostypes
from vbench_ros.middleware import init_rclpy

BIN = Path(sys.executable).parent
REPO_PARAMS = Path(__file__).resolve().parents[2] / "ros_ws" / "params"


@dataclass
class RunSpec:
    """Everything one run needs."""

    bag: Path
    suspension: str
    road_params: dict[str, Any]
    run_info: dict[str, str]
    hardware: bool = False
    realtime: bool = False
    flow_window: int = 8
    safety_file: str = ""
    vehicle_file: str = ""
    actuator_file: str = ""
    actuator_mode: str = ""
    sensors_file: str = ""
    envelope_file: str = ""
    total_samples: int = 0
    rerun: dict[str, Any] | None = None  # the live Rerun bridge's parameters (url or save)
    foxglove: dict[str, Any] | None = None  # the Foxglove bridge's parameters (host, port)
    lead_s: float = contract.SETPOINT_LEAD_S  # hardware: play stamps this far ahead (s)
    specimen: dict[str, float] = field(default_factory=dict)
    """The supervisor's specimen checks: end_stop_travel_m, static_tyre_deflection_m (m; 0:
    not checked), tyre_time_constant_s (s)."""


HARDWARE_TAIL_S = 1.0
"""On the real bench, recording goes on this long (s) past the last setpoint's play time: the
bag shows the actuator play the end of the road (or its taper) and then at rest. With the 0.3 s
that a simulated run waits, a tripped run's bag here ended 0.64 s past the last setpoint's stamp
(test_hardware_ros.py, the stand-in frozen): barely past the play of the road's last samples."""


@dataclass
class Progress:
    """What the status topic said last."""

    sample: int = 0
    total: int = 0
    state: str = ""
    rms_accel: str = ""
    rms_travel: str = ""
    margins: dict[str, str] = field(default_factory=dict)
    tripped: str = ""
    received: dict[str, int] = field(default_factory=dict)
    publishers: dict[str, int] = field(default_factory=dict)
    road_sent: int | None = None
    bench_samples: int | None = None
    first: tuple[float, int] | None = None
    """(monotonic time, sample) of the first status with a sample: the pace for the ETA."""
    interrupted: bool = False
    """A Ctrl-C asked the road node to stop (its stop service answered)."""


class StatusWatcher:
    """A small rclpy node in this process: reads the status topic, calls the stop service."""

    _n = 0

    def __init__(self) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.experimental import EventsExecutor
        from std_srvs.srv import Trigger

        if not rclpy.ok():
            init_rclpy()
        self._rclpy = rclpy
        StatusWatcher._n += 1  # one node name per watcher (a campaign makes several)
        self.node = rclpy.create_node(f"vbench_cli_{os.getpid()}_{StatusWatcher._n}")
        self.progress = Progress()
        self._trigger = Trigger
        self.stop_client = self.node.create_client(Trigger, contract.ROAD_STOP_SERVICE)
        for t in contract.status_topics():  # every node's, on its own topic
            self.node.create_subscription(
                DiagnosticArray, t.name, self._on_status, rostypes.qos_profile(t.qos)
            )
        self.executor = EventsExecutor()
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def _on_status(self, msg: Any) -> None:
        pr = self.progress
        for st in msg.status:
            v = {kv.key: kv.value for kv in st.values}
            if st.name == contract.ROAD_NODE:
                pr.sample, pr.total = int(v.get("sample", 0)), int(v.get("total_samples", 0))
                if pr.first is None and pr.sample > 0:
                    pr.first = (time.monotonic(), pr.sample)
                pr.state, pr.road_sent = v.get("state", ""), int(v.get("sent", 0))
                pr.tripped = pr.tripped or v.get("tripped", "")
            elif st.name == contract.SUPERVISOR_NODE:
                pr.rms_accel, pr.rms_travel = v.get("rms_accel", ""), v.get("rms_travel", "")
                pr.margins = {k[7:]: x for k, x in v.items() if k.startswith("margin:")}
                pr.tripped = v.get("tripped", "") or pr.tripped
            elif st.name == contract.RECORDER_NODE:
                pr.received = {k[9:]: int(x) for k, x in v.items() if k.startswith("received:")}
                pr.publishers = {
                    k[11:]: int(x) for k, x in v.items() if k.startswith("publishers:")
                }
            elif st.name == contract.BENCH_NODE:
                pr.bench_samples = int(v.get("samples", 0))

    def publishers(self, topic: str) -> int:
        """How many publishers this process sees on ``topic``."""
        return self.node.count_publishers(topic)

    def request_stop(self) -> bool:
        """Ask the road node to taper out; False when its stop service is not up yet."""
        if not self.stop_client.service_is_ready():
            return False
        self.stop_client.call_async(self._trigger.Request())
        return True

    def close(self) -> None:
        """End the watcher node."""
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.node.destroy_node()


def _params(name: str, values: dict[str, Any]) -> list[str]:
    args = ["--ros-args"]
    params_file = REPO_PARAMS / f"{name}.yaml"
    if params_file.exists():
        args += ["--params-file", str(params_file)]
    for k, v in values.items():
        args += ["-p", f"{k}:={v}" if v != "" else f"{k}:=''"]  # '' is YAML's empty string
    return args


class Processes:
    """Child processes in their own sessions; all ended, even on error."""

    def __init__(self, logdir: Path | None = None) -> None:
        """Logs go to ``logdir`` (created; default a fresh ``/tmp/vbench-run-*``)."""
        self.procs: dict[str, subprocess.Popen[str]] = {}
        if logdir is not None:
            logdir.mkdir(parents=True)
        self.logdir = logdir or Path(tempfile.mkdtemp(prefix="vbench-run-"))

    def start(self, name: str, exe: str, args: list[str]) -> subprocess.Popen[str]:
        """Start a node; its output goes to a log file (and the recorder's stdout to a pipe)."""
        log = open(self.logdir / f"{name}.log", "w")  # noqa: SIM115 (closed with the process)
        p = subprocess.Popen(
            [str(BIN / exe), *args],
            stdout=subprocess.PIPE,
            stderr=log,
            text=True,
            start_new_session=True,
        )
        self.procs[name] = p
        return p

    def stop(self, name: str, timeout: float = 20.0) -> tuple[int | None, str]:
        """SIGINT a node and wait; SIGKILL if it hangs. Returns (exit code, stdout)."""
        p = self.procs.get(name)
        if p is None:
            return None, ""
        if p.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                p.send_signal(signal.SIGINT)
        try:
            out, _ = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGKILL)
            out, _ = p.communicate()
        return p.returncode, out or ""

    def log_tail(self, name: str) -> str:
        """Last line of a node's log (for one-line errors)."""
        lines = (self.logdir / f"{name}.log").read_text().strip().splitlines()
        return lines[-1] if lines else ""

    def end_all(self) -> None:
        """Terminate anything still running."""
        for p in self.procs.values():
            if p.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(p.pid, signal.SIGTERM)
        for p in self.procs.values():
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def execute(spec: RunSpec, on_progress: Callable[[Progress], None] | None = None) -> dict[str, Any]:
    """Run one bench run to its end; returns the recorder's summary (plus timings).

    SIGINT during the run asks the road node to taper out; the bag is kept.
    """
    if spec.hardware and not spec.realtime:
        raise VbenchError("the real bench runs on its sample clock only (--realtime)")
    # the nodes' logs beside the bag while it is written, then in its `logs/` folder (rosbag2
    # readers go by metadata.yaml and ignore it); a run that made no bag leaves them beside
    procs = Processes(
        Path(tempfile.mkdtemp(prefix=f".{spec.bag.name}.logs-", dir=spec.bag.parent)) / "logs"
    )
    watcher = StatusWatcher()
    interrupted = threading.Event()
    old = signal.signal(signal.SIGINT, lambda *_: interrupted.set())
    t_start = time.monotonic()
    try:
        info = spec.bag.parent / f".{spec.bag.name}.run.yaml"
        info.write_text(yaml.safe_dump(spec.run_info))
        published = procs.logdir / "published.json"
        _start_listeners(spec, procs, watcher, info, published)
        road = procs.start("road", "vbench-road-node", _params("road_node", road_node_params(spec)))
        ended_early = _watch(procs, road, watcher, interrupted, on_progress)
        if road.returncode == 2:
            raise VbenchError(procs.log_tail("road").replace("vbench_road: ", ""))
        t_road = time.monotonic() - t_start
        # let the recorder receive everything the road sent before anything is stopped: the
        # road's own final count (its last status can still be in flight, or unread by a busy
        # recorder, when the road has ended)
        road_final = contract.parse_result(road.stdout.read() if road.stdout else "")
        _wait_recorded(spec, watcher, road_final.get("sent", watcher.progress.road_sent))
        summary, outs = _stop_nodes(spec, procs, road_final, published)
        if ended_early:  # the recorder's verdict names the loss; this names its cause
            summary = with_cause(summary, ended_early)
        summary["bag"] = str(spec.bag)
        # a Ctrl-C (or the console's Stop of a campaign) stopped this run: a campaign ends here
        summary["interrupted"] = watcher.progress.interrupted or interrupted.is_set()
        summary["wall_s"] = time.monotonic() - t_start
        summary["road_wall_s"] = t_road
        summary["road_exit"] = road.returncode
        summary["play_s"] = road_final.get("play_s")  # the road's own first-to-last sample time
        sup = contract.parse_result(outs[contract.SUPERVISOR_NODE])
        if spec.hardware:  # the oldest the supervisor's view of the bench got (s)
            summary["sensor_late_max_s"] = sup.get("late_max_s")
        # the specimen's end-stop contact and tyre lift-off, as the supervisor counted them
        # (None: it left no result), and which it checked
        summary["specimen_warnings"] = sup.get("specimen")
        summary["specimen_checked"] = [
            check
            for check, key in (
                ("end_stop_contact", "end_stop_travel_m"),
                ("tyre_lift_off", "static_tyre_deflection_m"),
            )
            if spec.specimen.get(key, 0.0) > 0.0
        ]
        if spec.rerun is not None:
            summary["rerun_logged"] = contract.parse_result(outs["rerun"]).get("logged", {})
        if spec.foxglove is not None:  # per topic, what a Foxglove client was sent
            fox = contract.parse_result(outs["foxglove"])
            summary["foxglove_forwarded"] = fox.get("forwarded", {})
        return summary
    finally:
        signal.signal(signal.SIGINT, old)
        procs.end_all()
        watcher.close()
        info_file = spec.bag.parent / f".{spec.bag.name}.run.yaml"
        if info_file.exists():
            info_file.unlink()
        _keep_logs(procs.logdir, spec.bag)


def _start_listeners(
    spec: RunSpec, procs: Processes, watcher: StatusWatcher, info: Path, published: Path
) -> None:
    """Start the recorder, the supervisor, the simulated bench (or wait 30 s for the real
    one's feedback) and the Rerun and Foxglove bridges: every node that must listen before the
    road starts."""
    procs.start(
        "recorder",
        "vbench-recorder",
        _params(
            "recorder",
            {
                "bag": str(spec.bag),
                "run_info_file": str(info),
                "published_file": str(published),
                "realtime_priority": spec.hardware,
            },
        ),
    )
    procs.start(
        "supervisor",
        "vbench-supervisor",
        _params(
            "supervisor",
            {
                "limits_file": spec.safety_file,
                "paced": spec.hardware,
                "lead_s": spec.lead_s if spec.hardware else 0.0,
                **spec.specimen,
            },
        ),
    )
    if not spec.hardware:
        procs.start(
            "bench",
            "vbench-sim-bench",
            _params(
                "sim_bench",
                {
                    "suspension": spec.suspension,
                    "vehicle_file": spec.vehicle_file,
                    "actuator_file": spec.actuator_file,
                    "actuator_mode": spec.actuator_mode,
                    "sensors_file": spec.sensors_file,
                    "noise_seed": spec.road_params.get("seed", 1),
                    "mode": "lockstep",
                },
            ),
        )
    else:
        deadline = time.monotonic() + 30
        while watcher.publishers(contract.ACTUATOR_FEEDBACK.name) < 1:
            if time.monotonic() > deadline:
                raise VbenchError("no hardware bench publishing actuator feedback within 30 s")
            time.sleep(0.1)
    if spec.rerun is not None:
        procs.start("rerun", "vbench-rerun-bridge", _params("rerun_bridge", spec.rerun))
    if spec.foxglove is not None:
        procs.start("foxglove", "vbench-foxglove-bridge", _params("foxglove", spec.foxglove))


def road_node_params(spec: RunSpec) -> dict[str, Any]:
    """The road node's parameters for this run: the road's, and how it waits and is gated."""
    # the recorder must see every stream publisher before the first sample is sent
    # (anything published before discovery is lost under VOLATILE durability): the road
    # node waits for the recorder's word (wait_recorder), so it can start at once
    # the simulated bench answers on the setpoints' clock: the road node is gated by the
    # supervisor's SAFETY_CHECKED, in both pacings (the trip-latency bound); the real bench
    # cannot wait, so there a paced road is not gated
    # on the real bench the road is paced, ungated, and stamps each setpoint with its play
    # time on the bench's clock, a lead ahead (the driver buffers and plays by stamp)
    gate = 0 if spec.hardware else contract.SAFETY_GATE_SAMPLES
    return dict(
        spec.road_params,
        wait_recorder=True,
        min_subscribers=3,  # the recorder, the supervisor and the bench (simulated or real)
        envelope_file=spec.envelope_file,
        answer_topic="feedback" if spec.hardware else "safety",
        wait_bench=not spec.hardware,
        # the bench's streams reach the supervisor and the recorder (and the
        # live Rerun bridge) from the first sample; the Foxglove bridge subscribes only
        # once a client watches
        bench_stream_subscribers=0 if spec.hardware else 2 + (spec.rerun is not None),
        lead_s=spec.lead_s if spec.hardware else 0.0,
        flow_window=0 if spec.realtime else spec.flow_window,
        gate_window=gate if spec.realtime else 0,
    )


def _watch(
    procs: Processes,
    road: subprocess.Popen[str],
    watcher: StatusWatcher,
    interrupted: threading.Event,
    on_progress: Callable[[Progress], None] | None,
) -> str:
    """Follow the run until the road node ends; returns why the run is incomplete ("" if it
    is not): a bench that died mid-run (its data is lost; the road still tapers out and the
    recorder closes the bag, exit 5).

    Raises:
        VbenchError: the recorder, the supervisor or the Foxglove bridge (say, its port taken
            since the CLI checked it) ended before the road.
    """
    ended_early = ""
    while road.poll() is None:
        for name in ("recorder", "supervisor", "bench", "foxglove"):
            p = procs.procs.get(name)
            if p is None or p.poll() is None:
                continue
            if name != "bench":
                raise VbenchError(f"{name} node ended early: {procs.log_tail(name)}")
            if not ended_early:
                ended_early = f"the bench node ended mid-run (exit code {p.returncode})"
                with contextlib.suppress(ProcessLookupError):
                    road.send_signal(signal.SIGINT)
        if interrupted.is_set() and watcher.request_stop():  # asked again until it is up
            interrupted.clear()
            watcher.progress.interrupted = True
        if on_progress is not None:
            on_progress(watcher.progress)
        time.sleep(0.1)
    return ended_early


def all_recorded(received: dict[str, int], sent: int, hardware: bool) -> bool:
    """Whether the recorder has received all ``sent`` setpoints and (a simulated bench) as many
    samples of every bench stream."""
    got = received.get(contract.ACTUATOR_SETPOINT.name, 0)
    bench = min(received.get(t.name, 0) for t in contract.BENCH_STREAMS)
    return got >= sent and (hardware or bench >= sent)


def _wait_recorded(spec: RunSpec, watcher: StatusWatcher, sent: int | None) -> None:
    """Wait (at most 10 s) until the recorder's status counts everything sent, then 0.3 s. On
    the real bench, also until ``HARDWARE_TAIL_S`` past the last setpoint's play time: the road
    has ended, so its last setpoint, stamped ``lead_s`` ahead, plays within ``lead_s`` from now.
    """
    start = time.monotonic()
    deadline = start + 10
    while time.monotonic() < deadline and sent is not None:
        if all_recorded(watcher.progress.received, sent, spec.hardware):
            break
        time.sleep(0.05)
    time.sleep(0.3)
    if spec.hardware:
        time.sleep(max(0.0, start + spec.lead_s + HARDWARE_TAIL_S - time.monotonic()))


def _stop_nodes(
    spec: RunSpec, procs: Processes, road_final: dict[str, Any], published: Path
) -> tuple[dict[str, Any], dict[str, str]]:
    """Stop the bench, hand the publishers' final counts to the recorder, stop the supervisor,
    the Rerun and Foxglove bridges and last the recorder. Returns the recorder's summary and the
    others' stdout (by node: ``contract.SUPERVISOR_NODE``, ``"rerun"``, ``"foxglove"``).

    Raises:
        VbenchError: the recorder failed.
    """
    _, bench_out = procs.stop("bench")
    final: dict[str, Any] = {contract.ROAD_NODE: road_final, "free_running": spec.hardware}
    if not spec.hardware:  # a bench we started: its exit count, or {} if it died unsaid
        final[contract.BENCH_NODE] = contract.parse_result(bench_out)
    published.write_text(json.dumps(final))  # the publishers' own final counts
    _, sup_out = procs.stop("supervisor")
    rerun_out = procs.stop("rerun")[1] if spec.rerun is not None else ""
    foxglove_out = procs.stop("foxglove")[1] if spec.foxglove is not None else ""
    rc, out = procs.stop("recorder", timeout=60)
    if rc != 0:
        raise VbenchError(f"recorder failed: {procs.log_tail('recorder')}")
    summary = contract.parse_result(out, default={"outcome": "incomplete"})
    return summary, {
        contract.SUPERVISOR_NODE: sup_out,
        "rerun": rerun_out,
        "foxglove": foxglove_out,
    }


def with_cause(summary: dict[str, Any], ended_early: str) -> dict[str, Any]:
    """The recorder's summary marked incomplete, its problems and reason led by
    ``ended_early`` (the cause) and the setpoints that have no bench sample."""
    got = {k: v.get("received", 0) for k, v in summary.get("topics", {}).items()}
    sp = got.get(contract.ACTUATOR_SETPOINT.name, 0)
    fb = got.get(contract.ACTUATOR_FEEDBACK.name, 0)
    cause = f"{ended_early}: {sp - fb} of {sp} recorded setpoints have no bench sample"
    reason = f"{cause}: {summary.get('outcome_reason', '')}"
    return dict(
        summary,
        outcome="incomplete",
        clean=False,
        problems=[cause, *summary.get("problems", [])],
        outcome_reason=reason,
    )


def _keep_logs(logdir: Path, bag: Path) -> None:
    """Move the run's node logs into ``bag/logs`` (if the bag folder exists)."""
    if bag.is_dir() and not (bag / "logs").exists():
        logdir.rename(bag / "logs")
        logdir.parent.rmdir()  # the empty hidden folder that held them


def eta_s(pr: Progress, now: float) -> float | None:
    """Seconds of wall time to the last sample at the pace since the first one seen (None
    before there is a pace)."""
    return remaining_s(pr.first, pr.sample, pr.total, now)


def progress_line(
    pr: Progress, width: int = 30, now: float | None = None, fs_hz: int = 1000
) -> str:
    """A one-line progress bar: samples and sample time of the total, the ETA, the state, the
    live RMS (over every sample so far, the ramps included) and the smallest limit margin."""
    frac = pr.sample / pr.total if pr.total else 0.0
    bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
    margin = ""
    if pr.margins:
        k, m = min(pr.margins.items(), key=lambda kv: float(kv[1]))
        margin = f" margin {k} {float(m):.0%}"
    rms = f" rms a {float(pr.rms_accel):.3f} m/s^2 incl. ramps" if pr.rms_accel else ""
    trip = f" TRIPPED: {pr.tripped}" if pr.tripped else ""
    eta = eta_s(pr, time.monotonic() if now is None else now)
    left = f" ETA {fmt_duration(eta)}" if eta is not None and frac < 1.0 else ""
    done = f" {pr.sample / fs_hz:.1f}/{pr.total / fs_hz:.1f} s" if pr.total else ""
    return f"[{bar}] {frac:6.1%}{done}{left} {pr.state:<9}{rms}{margin}{trip}"
