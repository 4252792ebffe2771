"""What a console page asks to run, checked on the server: the JSON field by field, then the
choice as ``vbench run`` checks it (its own parser and ``prepare``), then its road
pre-flighted as ``vbench road check`` does, for every seed a campaign plays."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from vbench_cli.road import road_report, spec_from_args
from vbench_cli.run import prepare, run_parser
from vbench_core.campaign import campaign_runs, load_campaign
from vbench_core.errors import ConfigError
from vbench_core.grammar import OneLineParser
from vbench_physics.suspension import shipped

MAX_DURATION_S = 4 * 3600.0
"""The longest run a page may ask for (s): an hours-long endurance run, not a runaway check."""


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
            repr(self.speed_kmh),
            "--duration-s",
            repr(self.duration_s),
            "--seed",
            str(self.seed),
        ]
        if self.highpass_hz:
            a += ["--highpass-hz", repr(self.highpass_hz)]
        return a + self.live()

    def live(self) -> list[str]:
        """The live feed's option, for a run or a campaign."""
        return ["--foxglove"] if self.foxglove else []


NUMBERS = {"speed_kmh": float, "duration_s": float, "seed": int, "highpass_hz": float}
TEXTS = ("suspension", "road_class", "campaign")
FLAGS = ("realtime", "foxglove")


def _number(name: str, value: Any) -> Any:
    label = name.replace("_", " ")
    if value in (None, ""):
        if name == "highpass_hz":
            return None  # none: no high-pass
        raise InputError(f"{label}: give a number")
    if isinstance(value, bool):
        raise InputError(f"{label}: not a number: {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{label}: not a number: {value!r}") from None
    if NUMBERS[name] is int:
        if x != int(x):
            raise InputError(f"{label}: not a whole number: {value!r}")
        return int(x)
    return x


def _field(name: str, value: Any) -> Any:
    """One field of the page's JSON, converted; a wrong type is one line."""
    if name in NUMBERS:
        return _number(name, value)
    if name in TEXTS and not isinstance(value, str):
        raise InputError(f"{name}: not a string")
    if name in FLAGS and not isinstance(value, bool):
        raise InputError(f"{name}: not true or false")
    return value


def request_from(body: Any) -> RunRequest:
    """A RunRequest from the page's JSON, every field checked (types, known names, a shipped
    suspension, a duration up to :data:`MAX_DURATION_S`)."""
    if not isinstance(body, dict):
        raise InputError("the request is not a JSON object")
    extra = set(body) - set(RunRequest.__dataclass_fields__)
    if extra:
        raise InputError(f"unknown field(s): {', '.join(sorted(extra))}")
    if body.get("kind") not in ("run", "campaign"):
        raise InputError("kind must be 'run' or 'campaign'")
    req = RunRequest(**{k: _field(k, v) for k, v in body.items()})
    if req.kind == "run" and req.suspension not in shipped():
        raise InputError(f"suspension: {req.suspension!r} is not one of {', '.join(shipped())}")
    if req.kind == "run" and req.duration_s > MAX_DURATION_S:
        raise InputError(f"duration: at most {MAX_DURATION_S:g} s from the console")
    return req


def campaign_path(campaigns: Path, name: str) -> Path:
    """The campaign file a page named, among the folder's (never a path of its own)."""
    files = {p.name: p for p in campaigns.glob("*.yaml")}
    if name not in files:
        raise InputError(f"no campaign {name!r} in {campaigns}")
    return files[name]


def _road(req: RunRequest, out: Path) -> dict[str, Any]:
    """The CLI's own parse, validation and pre-flight of ``vbench run``'s road."""
    ns = run_parser("vbench run", parser_class=_Raising).parse_args(req.argv())
    spec = spec_from_args(ns)
    prepare(ns, ns.suspension, out / ".preflight-never-written", spec)
    report, _, _ = road_report(ns)
    return report


def preflight(req: RunRequest, campaigns: Path, out: Path) -> dict[str, Any]:
    """The verdict of a choice: ok, what refuses it, warnings, the fixes suggested, the peaks;
    a campaign's every seed (the road of each repeat) and its runs."""
    runs: list[dict[str, Any]] = []
    roads = [req]
    if req.kind == "campaign":
        camp = load_campaign(campaign_path(campaigns, req.campaign))
        if "drive" in camp:
            raise InputError("a campaign of drive files is run from the CLI")
        plan = campaign_runs(camp)
        runs = [{"name": r.name, "suspension": r.suspension, "seed": r.seed} for r in plan]
        roads = [
            RunRequest(
                "run",
                suspension=plan[0].suspension,
                road_class=str(camp["road_class"]),
                speed_kmh=float(camp["speed_kmh"]),
                duration_s=float(camp["duration_s"]),
                seed=int(seed),
                highpass_hz=camp["highpass_hz"] or None,
            )
            for seed in sorted({r.seed for r in plan})
        ]
    reports = [(r.seed, _road(r, out)) for r in roads]
    tag = len(reports) > 1
    return {
        "request": asdict(req),
        "ok": all(rep["preflight_ok"] for _, rep in reports),
        "violations": [
            f"{f'seed {s}: ' if tag else ''}{v}" for s, rep in reports for v in rep["violations"]
        ],
        "warnings": sorted({w for _, rep in reports for w in rep["warnings"]}),
        "suggestions": sorted({x for _, rep in reports for x in rep["suggestions"]}),
        "peaks": {
            "stroke_mm": round(max(rep["peak_stroke_m"] for _, rep in reports) * 1e3, 1),
            "velocity_mps": round(max(rep["peak_velocity_mps"] for _, rep in reports), 3),
            "force_kn": round(max(rep["peak_force_n"] for _, rep in reports) / 1e3, 1),
        },
        "runs": runs,
    }
