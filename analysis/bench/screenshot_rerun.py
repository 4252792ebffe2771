"""Make ``docs/img/rerun_view.png``: ``vbench view`` of three simulated runs, in the native viewer.

    .venv/bin/python analysis/bench/screenshot_rerun.py [--out docs/img/rerun_view.png]

Steps: the three paper suspensions (air spring, original HP, optimised HP) run on the same ISO road
through the simulated bench's physics core (``vbench_physics.model.simulate``, no ROS); each run is
written as a vbench bag with ``vbench_bag.writer.BagWriter``; ``vbench view --rrd`` turns the bags
into one .rrd; the Rerun viewer opens it in a virtual X display and saves a screenshot (``rerun
FILE.rrd --screenshot-to PNG --window-size WxH``), which is then scaled down to 1600x1000 and
reduced to 256 colours.

Needs Debian's ``xvfb`` (unless a DISPLAY is set) and a Vulkan driver: ``mesa-vulkan-drivers``
gives lavapipe, a software rasteriser (``apt-get install -y xvfb mesa-vulkan-drivers``).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from vbench_bag.cdr import IMU_DOUBLES, IMU_LINEAR_ACCEL, ImuCodec, JointStateCodec
from vbench_bag.writer import BagWriter
from vbench_core import contract
from vbench_core.playback import played, ramp_samples
from vbench_core.road import generate, make_spec
from vbench_physics.model import simulate
from vbench_physics.sensors import load_sensors
from vbench_physics.suspension import load_suspension
from vbench_physics.vehicle import load_actuator, load_vehicle

REPO = Path(__file__).resolve().parents[2]
SUSPENSIONS = ("air_spring", "hp_original", "hp_optimised")
ROAD_CLASS, SPEED_KMH, DURATION_S, SEED, FS = "D", 15.0, 30.0, 1, 1000
RAMP_S = 2.0
WINDOW = (1600, 1000)  # logical points; the viewer renders at 2 px per point
T0_NS = 1_780_000_000_000_000_000
STREAMS = contract.STREAMS  # the four sample streams, setpoint first


def simulated_bag(folder: Path, suspension: str, t0_ns: int) -> None:
    """Run ``suspension`` on the road through the physics core and write it as a bag."""

    spec = make_spec(road_class=ROAD_CLASS, speed_kmh=SPEED_KMH, duration_s=DURATION_S)
    veh, act, sen = load_vehicle(), load_actuator(), load_sensors()
    susp = load_suspension(suspension)
    prof = generate(spec, FS, SEED)
    w, wd, _ = played(prof, RAMP_S, RAMP_S)
    r = simulate(veh, susp, w, wd, FS, act, sen, SEED)
    rd = r.sensors
    assert rd is not None
    m = ramp_samples(RAMP_S, FS)
    info = {
        "suspension": susp.name,
        "suspension_type": susp.type,
        "suspension_yaml": susp.source_text,
        "road": spec.label(),
        "road_class": ROAD_CLASS,
        "speed_kmh": repr(SPEED_KMH),
        "duration_s": repr(DURATION_S),
        "seed": str(SEED),
        "fs_hz": str(FS),
        "ramp_in_samples": str(m),
        "ramp_out_samples": str(m),
        "run_samples": str(prof.n_samples),
        "tyre_stiffness_n_per_m": repr(veh.tyre_stiffness_n_per_m),
        "tyre_damping_n_s_per_m": repr(veh.tyre_damping_n_s_per_m),
        "mode": "offline physics core (screenshot_rerun.py)",
    }
    sp = JointStateCodec(contract.FRAME_ACTUATOR, ["actuator"], 1, 1, 0)
    fb = JointStateCodec(contract.FRAME_ACTUATOR, ["actuator"], 1, 1, 1)
    ds = JointStateCodec(contract.FRAME_BENCH, ["suspension", "tyre"], 2, 0, 2)
    imu = ImuCodec(contract.FRAME_SPRUNG_MASS)
    d = [0.0] * IMU_DOUBLES
    d[4] = d[16] = -1.0  # orientation and angular velocity: not measured
    bw = BagWriter(folder, STREAMS, info)
    for k in range(w.size):
        ns = t0_ns + k * (1_000_000_000 // FS)
        sec, nsec = divmod(ns, 1_000_000_000)
        d[IMU_LINEAR_ACCEL : IMU_LINEAR_ACCEL + 3] = rd.accel_mps2[k]
        d[IMU_LINEAR_ACCEL + 3] = -1.0 if rd.accel_saturated[k] else 0.0
        flags = [float(rd.wire_saturated[k]), float(rd.rod_saturated[k])]
        feedback = fb.encode(sec, nsec, [r.x_a[k]], [r.v_a[k]], [r.f_act_n[k]])
        for topic, data in (
            (contract.ACTUATOR_SETPOINT, sp.encode(sec, nsec, [w[k]], [wd[k]])),
            (contract.ACTUATOR_FEEDBACK, feedback),
            (contract.ACCELEROMETER, imu.encode(sec, nsec, d)),
            (contract.DISPLACEMENT, ds.encode(sec, nsec, [rd.wire_m[k], rd.rod_m[k]], [], flags)),
        ):
            bw.write(topic.name, data, ns, ns)
    bw.close({"outcome": "completed"})


def screenshot(rrd: Path, png: Path) -> None:
    """Open ``rrd`` in the native viewer (in Xvfb if there is no DISPLAY) and save a PNG."""
    env = dict(os.environ)
    exe = Path(sys.executable).parent / "rerun"
    xvfb = None
    with tempfile.TemporaryDirectory() as runtime:
        env["XDG_RUNTIME_DIR"] = runtime
        if not env.get("DISPLAY"):
            if shutil.which("Xvfb") is None:
                raise SystemExit("no DISPLAY and no Xvfb: apt-get install -y xvfb")
            display = f":{90 + os.getpid() % 100}"
            xvfb = subprocess.Popen(
                ["Xvfb", display, "-screen", "0", "3840x2400x24", "-nolisten", "tcp"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            time.sleep(2)
            env["DISPLAY"] = display
        try:
            # --port auto: never attach to a viewer that is already running
            subprocess.run(
                [
                    str(exe),
                    str(rrd),
                    "--bind",
                    "127.0.0.1",
                    "--port",
                    "auto",
                    "--screenshot-to",
                    str(png),
                    "--window-size",
                    f"{WINDOW[0]}x{WINDOW[1]}",
                ],
                env=env,
                check=True,
                timeout=600,
                stdout=subprocess.DEVNULL,
            )
        finally:
            if xvfb is not None:
                xvfb.terminate()
                xvfb.wait(timeout=10)


def main() -> int:
    """Simulate, write bags, ``vbench view --save``, screenshot."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "img" / "rerun_view.png")
    ap.add_argument("--keep", type=Path, help="keep the bags and the .rrd in this folder")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        bags = []
        for i, name in enumerate(SUSPENSIONS):
            bag = work / f"{name}_{ROAD_CLASS}_{SPEED_KMH:g}kmh"
            if not bag.exists():
                print(f"simulating {name} ...", flush=True)
                simulated_bag(bag, name, T0_NS + i * 3_600_000_000_000)
            bags.append(str(bag))
        rrd = work / "view.rrd"
        vbench = Path(sys.executable).parent / "vbench"
        subprocess.run([str(vbench), "view", *bags, "--save", str(rrd), "--force"], check=True)
        raw = work / "raw.png"
        screenshot(rrd, raw)
        from PIL import Image

        img = Image.open(raw).convert("RGB").resize(WINDOW, Image.Resampling.LANCZOS)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        # 256 colours: a quarter of the file size, and the viewer's flat theme does not suffer
        img = img.quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
        img.save(args.out, optimize=True)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
