"""Benchmark (not a test): the console's E-STOP, from the click to the trip and the taper.

    .venv/bin/python tests/bench/bench_console_estop.py [--presses 20] [--baseline 10]

A ``vbench console`` on the simulated bench, real-time runs (class D, 15 km/h, seed 1), driven in
headless Chromium. Each press: start a run, wait 1-3 s into its stationary part, click E-STOP
(the page stamps the click with ``performance.timeOrigin + performance.now()``), wait for the
run to end, acknowledge and reset. From the run's bag (log times: the recorder's receive time,
the same wall clock as the browser's on this machine):

- **e-stop**: the click to the recorder's receipt of ``/vbench/estop`` (the supervisor and
  the road node subscribe to it the same way);
- **trip**: the click to the first supervisor status that says tripped (the status goes out
  at 10 Hz: this bounds the trip from above by up to 100 ms);
- **taper**: the click to the first setpoint that leaves the nominal schedule (the road node's
  taper; on a paced bench it plays ``lead_s`` later, by its stamp).

The baseline: the same run, with the e-stop published straight from an rclpy node in this
process (no browser, no HTTP); the ratio of the medians says what the console adds. The goal is
100 ms from the click to the taper.
"""

from __future__ import annotations

import argparse
import os
import random
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))
from vbench_core import contract  # noqa: E402
from vbench_core.playback import played  # noqa: E402
from vbench_core.road import generate, make_spec  # noqa: E402

ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
DURATION_S = 12.0


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def nominal() -> np.ndarray:
    """The run's nominal setpoints (m), ramps included."""
    spec = make_spec(road_class="D", speed_kmh=15.0, duration_s=DURATION_S, highpass_hz=0.1)
    w, _, _ = played(generate(spec, 1000, 1), 2.0, 2.0)
    return np.asarray(w)


def latencies(bag: Path, t_press_ns: int, w_nom: np.ndarray) -> dict[str, float]:
    """Milliseconds from the press to the e-stop's receipt, the tripped status, the taper."""
    from rosbags.highlevel import AnyReader

    out: dict[str, float] = {}
    w, t_w = [], []
    with AnyReader([bag]) as rd:
        for c, t, raw in rd.messages():
            if c.topic == contract.ESTOP.name and "estop" not in out:
                if rd.deserialize(raw, c.msgtype).data:
                    out["estop"] = (t - t_press_ns) / 1e6
            elif c.topic == contract.STATUS_SUPERVISOR.name and "trip" not in out:
                st = rd.deserialize(raw, c.msgtype).status[0]
                if any(kv.key == "tripped" and kv.value for kv in st.values):
                    out["trip"] = (t - t_press_ns) / 1e6
            elif c.topic == contract.ACTUATOR_SETPOINT.name:
                m = rd.deserialize(raw, c.msgtype)
                w.append((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m.position[0]))
                t_w.append(t)
    # each setpoint against the nominal sample its stamp names (k = (stamp - first) / 1 ms):
    # a message the recorder lacked shifts nothing
    k = np.rint((np.array([s for s, _ in w]) - w[0][0]) / 1e6).astype(int)
    wr = np.array([x for _, x in w])
    ok = k < w_nom.size
    off = np.nonzero(np.abs(wr[ok] - w_nom[k[ok]]) > 1e-9)[0]
    if off.size:
        out["taper"] = (t_w[off[0]] - t_press_ns) / 1e6
    return out


class Bench:
    """A console, a page in control, and the run cycle."""

    def __init__(self, root: Path, domain: int) -> None:
        from playwright.sync_api import sync_playwright

        self.out = root / "bags"
        self.port = _port()
        vb = str(REPO / ".venv" / "bin" / "vbench")
        self.proc = subprocess.Popen(
            [
                vb,
                "console",
                "--port",
                str(self.port),
                "--out",
                str(self.out),
                "--domain-id",
                str(domain),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            start_new_session=True,
        )
        assert self.proc.stdout is not None
        self.url = ""
        while not self.url:
            line = self.proc.stdout.readline()
            if not line:
                raise SystemExit("the console did not start")
            if "http://" in line:
                self.url = line.split()[-1]
        self.pw = sync_playwright().start()
        chromium = shutil.which("chromium") or "/usr/bin/chromium"
        self.browser = self.pw.chromium.launch(executable_path=chromium, args=ARGS)
        self.page = self.browser.new_page()
        self.page.goto(self.url)
        self.page.wait_for_selector("#state[data-state]")
        self.page.evaluate(
            "document.getElementById('estop').addEventListener('click', () => "
            "{ window.pressedAt = performance.timeOrigin + performance.now(); }, true)"
        )
        self.page.fill("#duration_s", f"{DURATION_S:g}")
        self.page.select_option("#realtime", "1")
        self.page.click("#check")
        self.page.wait_for_selector("#verdict-text")

    def state(self) -> str:
        return str(self.page.get_attribute("#state", "data-state"))

    def wait(self, cond: Any, timeout: float = 120.0) -> None:
        t_end = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > t_end:
                raise SystemExit(f"timed out; state {self.state()}")
            time.sleep(0.05)

    def cycle(self, press: Any) -> tuple[Path, int]:
        """Start a run, press (``press()`` returns the press's wall time, ns), reset."""
        self.page.click("#check")
        self.page.wait_for_selector("#verdict-text")
        self.wait(lambda: not self.page.is_disabled("#start"))
        self.page.click("#start")
        self.wait(lambda: self.state() == "running")
        time.sleep(random.uniform(1.0, 3.0))
        t_ns = press()
        self.wait(lambda: self.page.query_selector("#outcome") is not None)
        self.page.check("#ack")
        self.page.click("#reset")
        self.wait(lambda: self.state() in ("idle", "stopped"))
        bags = sorted(self.out.glob("run-*/*/metadata.yaml"), key=lambda p: p.stat().st_mtime)
        return bags[-1].parent, t_ns

    def click(self) -> int:
        self.page.click("#estop")
        return int(self.page.evaluate("window.pressedAt") * 1e6)

    def close(self) -> None:
        self.browser.close()
        self.pw.stop()
        self.proc.terminate()
        self.proc.wait(timeout=30)


def _direct(domain: int) -> Any:
    """An rclpy e-stop publisher in this process, on the console's domain (the baseline)."""
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy
    from std_msgs.msg import Bool

    from vbench_ros import rostypes

    rclpy.init()
    node = rclpy.create_node("bench_estop")
    pub = node.create_publisher(Bool, contract.ESTOP.name, rostypes.qos_profile(contract.ESTOP.qos))

    def press() -> int:
        t = time.time_ns()
        pub.publish(Bool(data=True))
        return t

    def release() -> None:
        pub.publish(Bool(data=False))

    return press, release, node


def _summary(name: str, rows: list[dict[str, float]]) -> dict[str, float]:
    med = {}
    for key in ("estop", "trip", "taper"):
        xs = sorted(r[key] for r in rows if key in r)
        if not xs:
            continue
        q = np.percentile(xs, [0, 50, 90, 100])
        med[key] = statistics.median(xs)
        print(
            f"{name:9} {key:6} n={len(xs):2}  min {q[0]:6.1f}  median {q[1]:6.1f}  "
            f"p90 {q[2]:6.1f}  max {q[3]:6.1f} ms"
        )
    return med


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--presses", type=int, default=20, help="E-STOP clicks on the page")
    ap.add_argument("--baseline", type=int, default=10, help="e-stops published directly")
    args = ap.parse_args()
    domain = random.randrange(150, 230)
    w_nom = nominal()
    with tempfile.TemporaryDirectory(prefix="vbench-estop-") as tmp:
        b = Bench(Path(tmp), domain)
        press, release, node = _direct(domain)
        try:
            clicks, direct = [], []
            for i in range(args.presses + args.baseline):
                is_click = i < args.presses
                bag, t_ns = b.cycle(b.click if is_click else press)
                if not is_click:
                    release()  # our latched True would trip the next run
                rows = clicks if is_click else direct
                rows.append(latencies(bag, t_ns, w_nom))
                kind = "click" if is_click else "direct"
                print(f"press {i + 1}: {kind} {rows[-1]}", flush=True)
        finally:
            node.destroy_node()
            b.close()
    print(f"E-STOP latency (ms, wall clock; {DURATION_S:g} s real-time runs, class D 15 km/h)")
    m_click = _summary("console", clicks)
    m_direct = _summary("direct", direct)
    for key in m_click:
        if key in m_direct and m_direct[key] > 0:
            print(f"ratio console/direct {key}: {m_click[key] / m_direct[key]:.2f}")
    taper = [r["taper"] for r in clicks if "taper" in r]
    if taper:
        print(f"goal 100 ms click-to-taper: {sum(x <= 100 for x in taper)}/{len(taper)} presses")
    return 0


if __name__ == "__main__":
    sys.exit(main())
