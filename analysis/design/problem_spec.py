"""The suspension design problem's set-up (paper section 2.5, Table 3): its decision variables
and bounds, the roads every design is simulated on, and the problem YAML that overrides them.

``x = [V0 (L), d2 (mm), d1 (mm), dz (mm), dj (mm)]`` in Table 3's units; :func:`values_of` and
:func:`design_of` map it to and from a strut's YAML values (SI units). The problem itself, its
objectives and constraints, is :mod:`analysis.design.suspension_opt`.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vbench_core.errors import ConfigError
from vbench_core.yamlconfig import read_yaml
from vbench_physics.suspension import SuspensionConfig

PROBLEM_NAME = "suspension"
VARIABLES = ("V0_L", "d2_mm", "d1_mm", "dz_mm", "dj_mm")
# decision variable -> (suspension YAML key, factor from the variable's unit to SI)
YAML_KEYS = {
    "V0_L": ("precharge_volume_m3", 1e-3),
    "d2_mm": ("bore_diameter_m", 1e-3),
    "d1_mm": ("piston_rod_diameter_m", 1e-3),
    "dz_mm": ("orifice_4_diameter_m", 1e-3),
    "dj_mm": ("orifice_6_7_diameter_m", 1e-3),
}
TABLE3_BOUNDS = ((2.5, 7.0), (55.0, 90.0), (20.0, 50.0), (3.0, 9.0), (3.0, 9.0))
"""Table 3: lower and upper limit of each variable, in the units of :data:`VARIABLES`."""
WALL_MARGIN_MM = 10.0


@dataclass(frozen=True)
class RoadSetup:
    """The common road realisations every individual sees (speeds km/h, durations s, rate Hz):
    each seed at each speed."""

    road_class: str = "D"
    speeds_kmh: tuple[float, ...] = (40.0,)
    highpass_hz: float = 0.1
    duration_s: float = 60.0
    fs_hz: int = 500
    seeds: tuple[int, ...] = (101, 102)
    ramp_s: float = 2.0
    settle_s: float = 5.0


@dataclass(frozen=True)
class ProblemSpec:
    """Bounds (Table 3 units), wall margin (mm), the roads, the strut the rest comes from, and
    the sprung masses (kg) the design must carry (empty: the vehicle's own, Table 1's 2400 kg)."""

    bounds: tuple[tuple[float, float], ...] = TABLE3_BOUNDS
    wall_margin_mm: float = WALL_MARGIN_MM
    road: RoadSetup = field(default_factory=RoadSetup)
    base_suspension: str = "hp_original"
    sprung_masses_kg: tuple[float, ...] = ()

    def fingerprint(self) -> str:
        """A short hash of everything that defines the problem (for resume files)."""
        text = json.dumps({"problem": PROBLEM_NAME, **asdict(self)}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


TOP_KEYS = ("bounds", "wall_margin_mm", "road", "base_suspension", "sprung_masses_kg")
"""The keys a problem YAML may have at its top level."""


def load_problem_spec(path: str | Path) -> ProblemSpec:
    """Read a problem YAML: optional ``bounds: {V0_L: [lo, hi], ...}``, ``wall_margin_mm``,
    ``base_suspension`` and ``road: {duration_s, fs_hz, seeds, ...}`` (RoadSetup's fields).

    Raises:
        ConfigError: naming the file and the key (unknown keys, lower bound above upper, ...).
    """

    data, _ = read_yaml(path, "problem")
    src = f"problem file '{path}'"
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{src}: expected a mapping of keys to values")
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        raise ConfigError(f"{src}: unknown key '{unknown[0]}'")
    bounds = _read_bounds(data.get("bounds", {}) or {}, src)
    road = _read_road(data.get("road", {}) or {}, src)
    masses = data.get("sprung_masses_kg", [])
    masses = _positive_list(masses, f"{src}: key 'sprung_masses_kg'") if masses else ()
    margin = data.get("wall_margin_mm", WALL_MARGIN_MM)
    if not _is_number(margin) or margin < 0:
        raise ConfigError(f"{src}: key 'wall_margin_mm' must be a number >= 0")
    spec = ProblemSpec(
        bounds=bounds,
        wall_margin_mm=float(margin),
        road=road,
        base_suspension=str(data.get("base_suspension", "hp_original")),
        sprung_masses_kg=masses,
    )
    check_spec(spec, src)
    return spec


def _read_bounds(given: object, src: str) -> tuple[tuple[float, float], ...]:
    """Table 3's bounds with the YAML's ``bounds`` section applied (Table 3 units)."""
    bounds = [list(b) for b in TABLE3_BOUNDS]
    if not isinstance(given, dict):
        raise ConfigError(f"{src}: key 'bounds' must map variable names to [lower, upper]")
    for name, b in given.items():
        if name not in VARIABLES:
            raise ConfigError(f"{src}: key 'bounds.{name}' is not one of {', '.join(VARIABLES)}")
        if not (isinstance(b, list) and len(b) == 2 and all(_is_number(v) for v in b)):
            raise ConfigError(f"{src}: key 'bounds.{name}' must be [lower, upper] (numbers)")
        bounds[VARIABLES.index(name)] = [float(b[0]), float(b[1])]
    return tuple((lo, hi) for lo, hi in bounds)


def _read_road(road_data: object, src: str) -> RoadSetup:
    """The YAML's ``road`` section: RoadSetup's fields, each checked (units as in RoadSetup)."""
    if not isinstance(road_data, dict):
        raise ConfigError(f"{src}: key 'road' must be a mapping")
    fields = RoadSetup.__dataclass_fields__
    bad = sorted(set(road_data) - set(fields))
    if bad:
        raise ConfigError(f"{src}: unknown key 'road.{bad[0]}'")
    road_kw: dict[str, Any] = dict(road_data)
    for key, v in road_kw.items():
        _check_road_value(key, v, src)
    if "seeds" in road_kw:
        seeds = road_kw["seeds"]
        if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) for s in seeds)):
            raise ConfigError(f"{src}: key 'road.seeds' must be a non-empty list of integers")
        road_kw["seeds"] = tuple(seeds)
    if "speeds_kmh" in road_kw:
        road_kw["speeds_kmh"] = _positive_list(
            road_kw["speeds_kmh"], f"{src}: key 'road.speeds_kmh'"
        )
    return RoadSetup(**road_kw)


def _check_road_value(key: str, v: object, src: str) -> None:
    """Check one scalar of the ``road`` section (the lists ``seeds`` and ``speeds_kmh``: apart)."""
    if key == "road_class":
        if not isinstance(v, str):
            raise ConfigError(f"{src}: key 'road.road_class' must be a letter A-H")
    elif key == "fs_hz":
        if not isinstance(v, int) or isinstance(v, bool) or v <= 0:
            raise ConfigError(f"{src}: key 'road.fs_hz' must be a positive integer (Hz)")
    elif key not in ("seeds", "speeds_kmh") and (not _is_number(v) or v <= 0):
        raise ConfigError(f"{src}: key 'road.{key}' must be a number > 0")


def _positive_list(v: object, what: str) -> tuple[float, ...]:
    if not (isinstance(v, list | tuple) and v and all(_is_number(x) and x > 0 for x in v)):
        raise ConfigError(f"{what} must be a non-empty list of numbers > 0")
    return tuple(float(x) for x in v)


def _is_number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def check_spec(spec: ProblemSpec, src: str = "problem") -> None:
    """Bounds finite, positive, lower < upper; a road with at least one realisation.

    Raises:
        ConfigError: naming the variable or key.
    """
    if len(spec.bounds) != len(VARIABLES):
        raise ConfigError(f"{src}: expected bounds for {len(VARIABLES)} variables")
    for name, (lo, hi) in zip(VARIABLES, spec.bounds, strict=True):
        if not (math.isfinite(lo) and math.isfinite(hi) and lo > 0.0):
            raise ConfigError(f"{src}: bounds of '{name}' must be finite and > 0")
        if lo >= hi:
            raise ConfigError(f"{src}: bounds of '{name}': lower {lo:g} is not below upper {hi:g}")
    r = spec.road
    if not r.seeds or any(s < 0 for s in r.seeds):
        raise ConfigError(f"{src}: key 'road.seeds' must be a non-empty list of integers >= 0")
    if not r.speeds_kmh or not all(_is_number(v) and v > 0 for v in r.speeds_kmh):
        raise ConfigError(f"{src}: key 'road.speeds_kmh' must be a non-empty list of numbers > 0")
    if not all(_is_number(m) and m > 0 for m in spec.sprung_masses_kg):
        raise ConfigError(f"{src}: key 'sprung_masses_kg' must be a list of numbers > 0")
    if not r.duration_s > r.settle_s:
        raise ConfigError(f"{src}: key 'road.duration_s' must exceed the {r.settle_s:g} s settle")


def values_of(x: Sequence[float], base: SuspensionConfig) -> dict[str, Any]:
    """The base strut's YAML values with the five design variables of ``x`` (SI units)."""
    v = dict(base.values)
    for name, xi in zip(VARIABLES, x, strict=True):
        key, scale = YAML_KEYS[name]
        v[key] = float(xi) * scale
    return v


def design_of(values: dict[str, Any]) -> np.ndarray:
    """Inverse of :func:`values_of`: the decision vector of a strut's values (Table 3 units)."""
    return np.array([values[YAML_KEYS[n][0]] / YAML_KEYS[n][1] for n in VARIABLES])
