"""Multi-objective design of the hydro-pneumatic strut (paper sections 2.5 and 3.2).

The problem (section 2.5, Table 3): five decision variables, in Table 3's units,
``x = [V0 (L), d2 (mm), d1 (mm), dz (mm), dj (mm)]``; three objectives to minimise, the RMS
sprung acceleration (m/s^2), the RMS suspension dynamic deflection (m) and the RMS tyre dynamic
load (N) on an ISO class D road at the study's 40 km/h (section 2.2.2; 0.1 Hz high-pass), with
an ideal actuator: the design is the vehicle's strut, not the bench's (whose valve cannot play
class D at 40 km/h, see ros_ws/campaigns/paper_table9.yaml).

Choices made here (the paper does not state them):

* Common random numbers. Every individual of every generation is simulated on the same road
  realisations, generated once per problem: by default 2 realisations (seeds 101 and 102, not the
  campaign's seed 1, so that a check on seed 1 is out of sample) of 60 s at 500 Hz, each with
  2 s raised-cosine ramps; RMS over the analysis window (5 s settle after the ramp-in, ramps
  excluded), pooled over the realisations (RMS of the concatenated windows). 500 Hz changes the
  RMS values by < 0.05 % against 1 kHz for the Table 1 and Table 7 struts.
* A design study (``ProblemSpec.road.speeds_kmh``, ``ProblemSpec.sprung_masses_kg``; the CLI's
  ``--roads``, ``--speeds-kmh``, ``--sprung-mass-kg``): every seed is played at every speed, and
  the whole set with every sprung mass; each objective is the mean over the (mass, speed)
  conditions of the RMS pooled over that condition's realisations, the peak deflection and the
  precharge constraint the worst condition's. The default is one condition, 15 km/h and the
  vehicle's 2400 kg (Table 1), as in the paper. Table 1 does not say whether its 2400 kg is
  with a full tank; for the payload range docs/design.md's example reads it as full and takes
  1650 kg as empty, i.e. a 3000 L tank of water-like mix (~1 kg/L) over four wheels (an
  assumption of this project, typical of large self-propelled sprayers, not from the paper).
* Constraints, each ``g <= 0`` and dimensionless: (1) the wall margin ``d1 <= d2 - 10 mm`` (a
  5 mm radial annulus for the rod-side chamber and its seal; Table 1 has 14 mm, Table 7 17.5 mm),
  ``g = (d1 + margin - d2) / d2``; (2) section 2.5's deflection limit, read on the *peak*
  (``max |deflection - mean|`` over every window), the stricter reading of "the dynamic
  deflection is less than one third of the stroke": ``g = peak / (stroke / 3) - 1``; (3) the
  precharge must be below the static gas pressure that carries the load
  (vbench_physics.hydropneumatic refuses the strut otherwise), ``g = P0 / P_s - 1``. Within
  Table 3's box (3) always holds for the shipped vehicle; (4)-(8) the hardware limits of
  :mod:`vbench_physics.limits` over every road (rated pressure, cavitation floor, accumulator
  pressure ratio, rod buckling with its safety factor, the slender-orifice law's Reynolds range),
  each its margin ``value / allowed - 1``, with the limits taken from the base strut's YAML.
* Normalised front (progress hypervolume): objectives divided by those of ``hp_original`` on the
  same roads; reference point 2 in each (twice the original strut).
* Compromise rule (section 3.2.2), see :func:`compromise`; rounding (Table 7's last column), see
  :data:`ROUNDING_GRID` and :func:`best_grid_corner` (the neighbouring grid corners of the
  chosen point are evaluated and the best feasible one by the same rule is kept).

Pure numpy; the simulation is :func:`vbench_physics.model.simulate_batch` (numba, parallel over
individuals). The writers at the end do the file I/O (matplotlib only in :func:`plot_front`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from analysis.design.hypervolume import hypervolume
from analysis.design.problem import Problem
from analysis.design.survival import non_dominated_sort
from vbench_core.errors import ConfigError
from vbench_core.indicators import analysis_window
from vbench_core.playback import played, ramp_samples
from vbench_core.road import generate, make_spec
from vbench_physics import hydropneumatic, limits
from vbench_physics.model import simulate_batch
from vbench_physics.suspension import SuspensionConfig, load_suspension
from vbench_physics.vehicle import Actuator, Vehicle, load_actuator, load_vehicle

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
OBJECTIVES = ("rms_accel_mps2", "rms_deflection_m", "rms_tire_load_n")
LIMIT_CONSTRAINTS = (
    "rated_pressure",
    "cavitation",
    "accumulator_ratio",
    "rod_buckling",
    "orifice_reynolds",
)
CONSTRAINTS = (
    "wall_margin",
    "peak_deflection_third_stroke",
    "precharge_below_static",
    *LIMIT_CONSTRAINTS,
)
WALL_MARGIN_MM = 10.0
ROUNDING_GRID = (0.5, 5.0, 5.0, 0.5, 0.5)
"""Manufacturable steps (Table 7, last column): accumulator 0.5 L, bore and rod 5 mm, orifices
0.5 mm (drill sizes). Rounding Table 7's "improved NSGA-II" column to this grid gives its
"final design" column exactly (3.98 -> 4.0 L, 79.37 -> 80, 43.27 -> 45, 5.56 -> 5.5,
4.49 -> 4.5 mm)."""
HV_REFERENCE = 2.0
TYRE_TOLERANCE = 0.10
"""Section 3.2.2's "tyre dynamic load does not increase significantly": at most 10 % above the
reference strut (Sun et al. [34]: +10 % tyre dynamic load is +50 % road damage)."""
UNSIMULATED_F = 1e12
"""Objective placeholder of a design the strut model refuses (always infeasible by (1) or (3))."""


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


def load_problem_spec(path: str | Path) -> ProblemSpec:
    """Read a problem YAML: optional ``bounds: {V0_L: [lo, hi], ...}``, ``wall_margin_mm``,
    ``base_suspension`` and ``road: {duration_s, fs_hz, seeds, ...}`` (RoadSetup's fields).

    Raises:
        ConfigError: naming the file and the key (unknown keys, lower bound above upper, ...).
    """
    from vbench_core.yamlconfig import read_yaml

    data, _ = read_yaml(path, "problem")
    src = f"problem file '{path}'"
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{src}: expected a mapping of keys to values")
    top = {"bounds", "wall_margin_mm", "road", "base_suspension", "sprung_masses_kg"}
    unknown = sorted(set(data) - top)
    if unknown:
        raise ConfigError(f"{src}: unknown key '{unknown[0]}'")
    bounds = [list(b) for b in TABLE3_BOUNDS]
    given = data.get("bounds", {}) or {}
    if not isinstance(given, dict):
        raise ConfigError(f"{src}: key 'bounds' must map variable names to [lower, upper]")
    for name, b in given.items():
        if name not in VARIABLES:
            raise ConfigError(f"{src}: key 'bounds.{name}' is not one of {', '.join(VARIABLES)}")
        if not (isinstance(b, list) and len(b) == 2 and all(_is_number(v) for v in b)):
            raise ConfigError(f"{src}: key 'bounds.{name}' must be [lower, upper] (numbers)")
        bounds[VARIABLES.index(name)] = [float(b[0]), float(b[1])]
    road_data = data.get("road", {}) or {}
    if not isinstance(road_data, dict):
        raise ConfigError(f"{src}: key 'road' must be a mapping")
    fields = RoadSetup.__dataclass_fields__
    bad = sorted(set(road_data) - set(fields))
    if bad:
        raise ConfigError(f"{src}: unknown key 'road.{bad[0]}'")
    road_kw: dict[str, Any] = dict(road_data)
    for key, v in road_kw.items():
        if key == "road_class":
            if not isinstance(v, str):
                raise ConfigError(f"{src}: key 'road.road_class' must be a letter A-H")
        elif key == "fs_hz":
            if not isinstance(v, int) or isinstance(v, bool) or v <= 0:
                raise ConfigError(f"{src}: key 'road.fs_hz' must be a positive integer (Hz)")
        elif key not in ("seeds", "speeds_kmh") and (not _is_number(v) or v <= 0):
            raise ConfigError(f"{src}: key 'road.{key}' must be a number > 0")
    if "seeds" in road_kw:
        seeds = road_kw["seeds"]
        if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) for s in seeds)):
            raise ConfigError(f"{src}: key 'road.seeds' must be a non-empty list of integers")
        road_kw["seeds"] = tuple(seeds)
    if "speeds_kmh" in road_kw:
        road_kw["speeds_kmh"] = _positive_list(
            road_kw["speeds_kmh"], f"{src}: key 'road.speeds_kmh'"
        )
    masses = data.get("sprung_masses_kg", [])
    masses = _positive_list(masses, f"{src}: key 'sprung_masses_kg'") if masses else ()
    margin = data.get("wall_margin_mm", WALL_MARGIN_MM)
    if not _is_number(margin) or margin < 0:
        raise ConfigError(f"{src}: key 'wall_margin_mm' must be a number >= 0")
    spec = ProblemSpec(
        bounds=tuple((lo, hi) for lo, hi in bounds),
        wall_margin_mm=float(margin),
        road=RoadSetup(**road_kw),
        base_suspension=str(data.get("base_suspension", "hp_original")),
        sprung_masses_kg=masses,
    )
    check_spec(spec, src)
    return spec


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


@dataclass(frozen=True)
class Evaluation:
    """Objectives (pop, 3) in SI units (see OBJECTIVES), constraints (pop, 3) ``<= 0`` feasible,
    and the peak deflection (m) over every window."""

    F: np.ndarray
    G: np.ndarray
    peak_deflection_m: np.ndarray


def combine_extremes(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Run extremes (m, 5; see BatchMetrics.extremes) over two road sets: the highest pressure,
    gas pressure, rod force and Reynolds number, the lowest pressure."""
    out = np.maximum(a, b)
    out[:, 1] = np.minimum(a[:, 1], b[:, 1])
    return out


def deflection_constraint(peak_m: np.ndarray, stroke_m: np.ndarray) -> np.ndarray:
    """Section 2.5: peak dynamic deflection (m) below a third of the stroke (m); ``<= 0`` holds."""
    return np.asarray(peak_m) / (np.asarray(stroke_m) / 3.0) - 1.0


class SuspensionProblem:
    """The Table 3 problem as a vectorised function ``X (pop, 5) -> (F (pop, 3), G (pop, 3))``.

    The road realisations are generated once here and every call simulates on them (common
    random numbers), so an individual's objectives do not depend on its batch or generation.
    """

    name = PROBLEM_NAME
    variables = VARIABLES
    objectives = OBJECTIVES
    constraints = CONSTRAINTS

    def __init__(
        self,
        spec: ProblemSpec | None = None,
        vehicle: Vehicle | None = None,
        actuator: Actuator | None = None,
    ) -> None:
        self.spec = spec or ProblemSpec()
        check_spec(self.spec)
        self.vehicle = vehicle or load_vehicle()
        self.actuator = actuator or load_actuator(None, "ideal")
        self.base = load_suspension(self.spec.base_suspension)
        if self.base.type != "hydropneumatic":
            raise ConfigError(
                f"base suspension '{self.spec.base_suspension}' is {self.base.type}, "
                "not hydropneumatic"
            )
        self.xl = np.array([b[0] for b in self.spec.bounds])
        self.xu = np.array([b[1] for b in self.spec.bounds])
        self.n_var, self.n_obj, self.n_con = len(VARIABLES), len(OBJECTIVES), len(CONSTRAINTS)
        r = self.spec.road
        m_in = ramp_samples(r.ramp_s, r.fs_hz, "ramp-in")
        # road_sets[k]: the realisations (one per seed) at speed k; roads: all of them.
        self.road_sets: list[list[tuple[np.ndarray, np.ndarray, tuple[int, int]]]] = []
        for speed in r.speeds_kmh:
            road_spec = make_spec(
                road_class=r.road_class,
                speed_kmh=speed,
                duration_s=r.duration_s,
                highpass_hz=r.highpass_hz,
            )
            roads = []
            for seed in r.seeds:
                prof = generate(road_spec, r.fs_hz, seed)
                w, wd, _ = played(prof, r.ramp_s, r.ramp_s)
                win = analysis_window(m_in, prof.n_samples, r.fs_hz, r.settle_s)
                w.setflags(write=False)
                wd.setflags(write=False)
                roads.append((w, wd, (win.start, win.stop)))
            self.road_sets.append(roads)
        self.roads = [road for roads in self.road_sets for road in roads]
        masses = self.spec.sprung_masses_kg or (self.vehicle.sprung_mass_kg,)
        self.vehicles = [dataclasses.replace(self.vehicle, sprung_mass_kg=m) for m in masses]
        self.n_evaluations = 0
        self.reference_F = self.evaluate_values([dict(self.base.values)]).F[0]

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Objectives and constraints of every row of ``X`` (Table 3 units)."""
        ev = self.evaluate(X)
        return ev.F, ev.G

    def evaluate(self, X: np.ndarray) -> Evaluation:
        """As ``__call__``, with the peak deflection too."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != self.n_var:
            raise ValueError(f"expected {self.n_var} decision variables, got {X.shape[1]}")
        return self.evaluate_values([values_of(x, self.base) for x in X])

    def evaluate_values(self, designs: list[dict[str, Any]]) -> Evaluation:
        """Simulate struts given as full YAML value mappings (SI units) on the common roads.

        Each objective is the mean, over the conditions (every sprung mass at every speed), of
        the RMS pooled over that condition's road realisations (the RMS of their concatenated
        analysis windows); the peak deflection and the precharge constraint are the worst over
        the conditions. One condition (the default) gives the pooled RMS itself.
        """
        n = len(designs)
        G = np.zeros((n, self.n_con))
        F = np.full((n, self.n_obj), UNSIMULATED_F)
        peak = np.full(n, np.inf)
        margin = self.spec.wall_margin_mm * 1e-3
        ok = np.ones(n, dtype=bool)
        bound: list[list[Any]] = [[] for _ in self.vehicles]
        for i, v in enumerate(designs):
            d1, d2 = v["piston_rod_diameter_m"], v["bore_diameter_m"]
            G[i, 0] = (d1 + margin - d2) / d2
            G[i, 2] = -np.inf
            cfg = SuspensionConfig(f"x{i}", "hydropneumatic", v, "<optimiser>", "")
            for j, veh in enumerate(self.vehicles):
                ps, _, _ = hydropneumatic.static_state(v, veh.sprung_mass_kg, veh.gravity_mps2)
                G[i, 2] = max(G[i, 2], v["precharge_pressure_pa"] / ps - 1.0)
                if ok[i]:
                    try:
                        bound[j].append(cfg.bind(veh))
                    except ConfigError:
                        ok[i] = False
                        for k in range(j):  # drop it from the lighter loads bound before
                            bound[k].pop()
            if not ok[i]:
                G[i, 0] = max(G[i, 0], 1.0)
                G[i, 2] = max(G[i, 2], 1e-9)
        n_ok = int(ok.sum())
        if n_ok:
            total = np.zeros((n_ok, self.n_obj))
            pk = np.zeros(n_ok)
            n_cond = 0
            G[ok, 3:] = -np.inf
            idx = np.flatnonzero(ok)
            for veh, struts in zip(self.vehicles, bound, strict=True):
                ext = np.tile([-np.inf, np.inf, -np.inf, -np.inf, -np.inf], (n_ok, 1))
                for roads in self.road_sets:
                    sums = np.zeros((n_ok, self.n_obj))
                    count = 0
                    for w, wd, win in roads:
                        fs = self.spec.road.fs_hz
                        m = simulate_batch(veh, struts, w, wd, fs, self.actuator, win)
                        k = win[1] - win[0]
                        sums += k * np.column_stack(
                            [m.rms_accel_mps2**2, m.rms_deflection_m**2, m.rms_tire_load_n**2]
                        )
                        count += k
                        pk = np.maximum(pk, m.peak_deflection_m)
                        ext = combine_extremes(ext, m.extremes)
                    total += np.sqrt(sums / count)
                    n_cond += 1
                # the hardware limits under this load, over every road: the worst load counts
                for j, i in enumerate(idx):
                    cfg = SuspensionConfig(f"x{i}", "hydropneumatic", designs[i], "<optimiser>", "")
                    margins = limits.from_extremes(cfg, veh, ext[j]).margins
                    G[i, 3:] = np.maximum(G[i, 3:], [margins[c] for c in LIMIT_CONSTRAINTS])
            F[ok] = total / n_cond
            peak[ok] = pk
        stroke = np.array([v["stroke_m"] for v in designs])
        G[:, 1] = np.where(ok, deflection_constraint(peak, stroke), 1.0)
        G[~ok, 3:] = 1.0
        # a run that did not stay finite (should not happen: the kernel substeps stiff
        # damping) is an unsimulated design, infeasible, never a NaN handed to the optimiser
        bad = ~np.all(np.isfinite(F), axis=1) | ~np.all(np.isfinite(G), axis=1)
        F[bad] = UNSIMULATED_F
        G[bad] = np.where(np.isfinite(G[bad]), np.maximum(G[bad], 0.0), 1.0)
        G[bad, 1] = 1.0
        self.n_evaluations += n
        return Evaluation(F, G, peak)


# --- the optimiser's view, progress -----------------------------------------------------------


def as_nsga2_problem(problem: SuspensionProblem) -> Problem:
    """The problem for :func:`analysis.design.nsga2.minimize`; its name carries the set-up's
    fingerprint, so a checkpoint of another problem or another road set-up is refused."""
    return Problem(
        name=f"{PROBLEM_NAME}-{problem.spec.fingerprint()}",
        fn=problem,
        xl=problem.xl,
        xu=problem.xu,
        n_obj=problem.n_obj,
        n_con=problem.n_con,
    )


def normalised_hypervolume(F: np.ndarray, G: np.ndarray, reference_F: np.ndarray) -> float:
    """Hypervolume of the feasible first front of ``F / reference_F`` (dimensionless) against
    the point ``HV_REFERENCE`` in each objective (twice the reference strut)."""
    feas = np.all(np.asarray(G) <= 0.0, axis=1)
    if not feas.any():
        return 0.0
    Fn = np.asarray(F)[feas] / reference_F
    Fn = Fn[non_dominated_sort(Fn) == 0]
    return hypervolume(Fn, np.full(Fn.shape[1], HV_REFERENCE))


# --- K-means and the compromise rule (section 3.2.2) -------------------------------------------


def normalise(F: np.ndarray) -> np.ndarray:
    """Min-max scaling of each objective over the front to [0, 1] (a constant column -> 0);
    section 3.2.2's "standardization of spatial distance" before clustering."""
    F = np.asarray(F, dtype=float)
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return (F - lo) / span


@dataclass(frozen=True)
class Clusters:
    """K-means result: label per point, centres (k, n_obj) in the clustered space, inertia."""

    labels: np.ndarray
    centres: np.ndarray
    inertia: float


def kmeans(
    Fn: np.ndarray, k: int = 3, seed: int = 0, n_init: int = 10, max_iter: int = 300
) -> Clusters:
    """Lloyd's algorithm with k-means++ seeding, best of ``n_init`` starts (least inertia).

    Clusters are numbered by increasing first coordinate of their centre (for the front:
    acceleration), so the labels do not depend on the random starts.

    Raises:
        ValueError: if there are fewer points than clusters.
    """
    X = np.asarray(Fn, dtype=float)
    n = X.shape[0]
    if k < 1 or n < k:
        raise ValueError(f"k-means needs at least k = {k} points, got {n}")
    rng = np.random.default_rng(seed)
    best: Clusters | None = None
    for _ in range(n_init):
        c = _kmeanspp(X, k, rng)
        labels = np.zeros(n, dtype=np.int64)
        for it in range(max_iter):
            d2 = ((X[:, None, :] - c[None, :, :]) ** 2).sum(axis=2)
            new = np.argmin(d2, axis=1)
            for j in range(k):
                members = new == j
                if not members.any():  # re-seed an empty cluster at the farthest point
                    far = int(np.argmax(d2[np.arange(n), new]))
                    new[far] = j
                    members = new == j
                c[j] = X[members].mean(axis=0)
            if it > 0 and np.array_equal(new, labels):
                break
            labels = new
        inertia = float(((X - c[labels]) ** 2).sum())
        if best is None or inertia < best.inertia - 1e-12:
            best = Clusters(labels.copy(), c.copy(), inertia)
    assert best is not None
    order = np.lexsort(best.centres.T[::-1])
    rank = np.empty(k, dtype=np.int64)
    rank[order] = np.arange(k)
    return Clusters(rank[best.labels], best.centres[order], best.inertia)


def _kmeanspp(X: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    c = [X[rng.integers(X.shape[0])]]
    for _ in range(1, k):
        d2 = np.min(((X[:, None, :] - np.array(c)[None]) ** 2).sum(axis=2), axis=1)
        total = d2.sum()
        i = rng.choice(X.shape[0], p=d2 / total) if total > 0 else rng.integers(X.shape[0])
        c.append(X[i])
    return np.array(c, dtype=float)


@dataclass(frozen=True)
class Compromise:
    """The chosen cluster, its members' mean objectives (SI units), and the chosen point."""

    cluster: int
    index: int
    centre_objectives: np.ndarray
    admissible: np.ndarray


PRIORITIES = ("balanced", "comfort")


def compromise(
    F: np.ndarray,
    labels: np.ndarray,
    centres_n: np.ndarray,
    Fn: np.ndarray,
    tyre_limit_n: float | None = None,
    priority: str = "balanced",
) -> Compromise:
    """Section 3.2.2's choice of a design on the clustered front.

    1. Premise, "the tyre dynamic load does not increase significantly": a cluster is admissible
       if its mean tyre load (objective 2, N) is at most ``tyre_limit_n`` (the CLI passes the
       original strut's value +10 %, :data:`TYRE_TOLERANCE`); with no limit, the cluster with
       the largest mean tyre load is excluded ("should not be too large"). If no cluster is
       admissible, the one with the least mean tyre load is taken.
    2. Of the admissible clusters, with ``priority="balanced"`` (default): the one whose centre
       is nearest the ideal point (0, 0) of the normalised acceleration and deflection (the
       paper clusters these two "to minimize the objective function of the two", and reads its
       radar chart as "farther from the intersection of the axes is worse"); ties go to the
       lower acceleration (ride comfort has the highest priority). With ``"comfort"``: the
       lowest mean acceleration, ties to the lower deflection (a strict reading of the
       priority order, which picks the softest cluster).
    3. "The centre point of the cluster was selected": the member nearest the cluster's centre
       in the normalised space ``Fn`` (a front point, so a real design).

    Args:
        F: front objectives (n, 3), SI units. labels: cluster of each point.
        centres_n: cluster centres in the normalised space. Fn: the normalised front.
        tyre_limit_n: largest admissible mean tyre dynamic load (N), or None.
        priority: "balanced" or "comfort".
    """
    if priority not in PRIORITIES:
        raise ValueError(f"priority must be one of {PRIORITIES}, got {priority!r}")
    F = np.asarray(F, dtype=float)
    k = centres_n.shape[0]
    centre_objectives = np.array([F[labels == j].mean(axis=0) for j in range(k)])
    tyre = centre_objectives[:, 2]
    if tyre_limit_n is not None:
        adm = tyre <= tyre_limit_n
    else:
        adm = np.ones(k, dtype=bool)
        if k > 1 and tyre.max() > tyre.min():
            adm[int(np.argmax(tyre))] = False
    if not adm.any():
        adm = tyre == tyre.min()
    cand = np.flatnonzero(adm)
    acc, defl = centre_objectives[cand, 0], centre_objectives[cand, 1]
    if priority == "balanced":
        dist = np.hypot(centres_n[cand, 0], centres_n[cand, 1])
        j = int(cand[np.lexsort((acc, dist))[0]])
    else:
        j = int(cand[np.lexsort((defl, acc))[0]])
    members = np.flatnonzero(labels == j)
    d = ((np.asarray(Fn)[members] - centres_n[j]) ** 2).sum(axis=1)
    return Compromise(j, int(members[np.argmin(d)]), centre_objectives, adm)


# --- rounding to manufacturable sizes (Table 7) ------------------------------------------------


def round_design(
    x: Sequence[float],
    bounds: Sequence[tuple[float, float]] = TABLE3_BOUNDS,
    wall_margin_mm: float = WALL_MARGIN_MM,
    grid: Sequence[float] = ROUNDING_GRID,
) -> np.ndarray:
    """Round each variable to the nearest step of ``grid`` (Table 3 units) inside its bounds
    (the nearest in-bound step if the nearest is outside); if that breaks the wall margin, the
    rod goes down by steps (and the bore up, if the rod cannot) until it holds.

    Raises:
        ValueError: if no grid point satisfies the bounds or the margin.
    """
    x = np.asarray(x, dtype=float)
    out = np.empty_like(x)
    for i, (xi, (lo, hi), g) in enumerate(zip(x, bounds, grid, strict=True)):
        lo_g, hi_g = math.ceil(lo / g - 1e-9) * g, math.floor(hi / g + 1e-9) * g
        if lo_g > hi_g + 1e-12:
            raise ValueError(f"no {g:g} step of '{VARIABLES[i]}' lies in {lo:g}..{hi:g}")
        out[i] = min(max(round(xi / g) * g, lo_g), hi_g)
    i1, i2 = VARIABLES.index("d1_mm"), VARIABLES.index("d2_mm")
    g1, g2 = grid[i1], grid[i2]
    d1_lo = math.ceil(bounds[i1][0] / g1 - 1e-9) * g1
    d2_hi = math.floor(bounds[i2][1] / g2 + 1e-9) * g2
    while out[i1] > out[i2] - wall_margin_mm + 1e-9:
        if out[i1] - g1 >= d1_lo - 1e-9:
            out[i1] -= g1
        elif out[i2] + g2 <= d2_hi + 1e-9:
            out[i2] += g2
        else:
            raise ValueError("no grid design satisfies the bounds and the wall margin")
    return np.round(out, 9)


def grid_corners(
    x: Sequence[float],
    bounds: Sequence[tuple[float, float]] = TABLE3_BOUNDS,
    grid: Sequence[float] = ROUNDING_GRID,
) -> np.ndarray:
    """The grid points around ``x``: each variable at its grid step below and above (inside its
    bounds; one point where ``x`` is on the grid), all combinations (up to 2^5 = 32 rows)."""
    import itertools

    axes = []
    for xi, (lo, hi), g in zip(np.asarray(x, dtype=float), bounds, grid, strict=True):
        lo_g, hi_g = math.ceil(lo / g - 1e-9) * g, math.floor(hi / g + 1e-9) * g
        below = min(max(math.floor(xi / g + 1e-9) * g, lo_g), hi_g)
        above = min(max(math.ceil(xi / g - 1e-9) * g, lo_g), hi_g)
        axes.append(sorted({round(below, 9), round(above, 9)}))
    return np.array(list(itertools.product(*axes)), dtype=float)


def best_grid_corner(
    X: np.ndarray,
    F: np.ndarray,
    G: np.ndarray,
    front_F: np.ndarray,
    tyre_limit_n: float | None,
) -> int | None:
    """Index of the corner kept by the compromise rule's own terms: among the feasible corners
    (every ``G <= 0``) whose tyre load is admissible, the one nearest the ideal point of the
    front's normalised acceleration and deflection (ties: lower acceleration); if no corner's
    tyre load is admissible, the feasible one with the least tyre load; None if none is
    feasible."""
    feas = np.all(np.asarray(G) <= 0.0, axis=1)
    if not feas.any():
        return None
    F = np.asarray(F, dtype=float)
    lo, hi = front_F.min(axis=0), front_F.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    Fn = (F - lo) / span
    adm = feas & (F[:, 2] <= tyre_limit_n if tyre_limit_n is not None else True)
    if not adm.any():
        cand = np.flatnonzero(feas)
        return int(cand[np.argmin(F[cand, 2])])
    cand = np.flatnonzero(adm)
    dist = np.hypot(Fn[cand, 0], Fn[cand, 1])
    return int(cand[np.lexsort((F[cand, 0], dist))[0]])


# --- writers (file I/O) ------------------------------------------------------------------------


def design_yaml(x: Sequence[float], base: SuspensionConfig, header: str) -> str:
    """A suspension YAML: ``base``'s keys in order, the five variables of ``x`` replaced."""
    v = values_of(x, base)
    design_keys = {YAML_KEYS[n][0]: n for n in VARIABLES}
    lines = [f"# {h}" if h else "#" for h in header.splitlines()]
    for key in base.values:
        val = v[key]
        text = repr(round(val, 12)) if isinstance(val, float) else str(val)
        note = f"  # {design_keys[key]} (optimised)" if key in design_keys else ""
        lines.append(f"{key}: {text}{note}")
    return "\n".join(lines) + "\n"


def write_front_csv(
    path: Path, X: np.ndarray, F: np.ndarray, peak_m: np.ndarray, labels: np.ndarray
) -> None:
    """The front: decision variables (Table 3 units), objectives (SI), peak deflection, cluster."""
    cols = [*VARIABLES, *OBJECTIVES, "peak_deflection_m", "cluster"]
    rows = np.column_stack([X, F, peak_m, labels])
    with path.open("x") as fh:
        fh.write(",".join(cols) + "\n")
        for r in rows:
            fh.write(",".join(f"{v:.9g}" for v in r[:-1]) + f",{int(r[-1])}\n")


def write_clusters_csv(
    path: Path,
    c: Clusters,
    comp: Compromise,
    X: np.ndarray,
    F: np.ndarray,
    reference_F: np.ndarray,
) -> None:
    """Per cluster: size, mean objectives (SI and relative to the reference strut), the centre
    in the normalised space, whether it is admissible and chosen, and its nearest member."""
    cols = [
        "cluster",
        "size",
        *OBJECTIVES,
        *(f"{o}_ratio" for o in OBJECTIVES),
        *(f"{o}_centre_n" for o in OBJECTIVES),
        "admissible",
        "chosen",
        "chosen_index",
        *VARIABLES,
    ]
    with path.open("x") as fh:
        fh.write(",".join(cols) + "\n")
        for j in range(c.centres.shape[0]):
            size = int((c.labels == j).sum())
            chosen = j == comp.cluster
            xi = X[comp.index] if chosen else np.full(X.shape[1], np.nan)
            mean_f = comp.centre_objectives[j]
            vals = [*mean_f, *(mean_f / reference_F), *c.centres[j]]
            fh.write(
                f"{j},{size},"
                + ",".join(f"{v:.9g}" for v in vals)
                + f",{int(comp.admissible[j])},{int(chosen)},"
                + (str(comp.index) if chosen else "")
                + ","
                + ",".join("" if np.isnan(v) else f"{v:.9g}" for v in xi)
                + "\n"
            )


def plot_front(
    path: Path,
    F: np.ndarray,
    labels: np.ndarray,
    reference_F: np.ndarray,
    chosen: int,
    chosen_rounded_F: np.ndarray | None = None,
) -> None:
    """The front relative to the reference strut: a 3-D view and the three 2-D projections,
    coloured by cluster, with the reference strut (1, 1, 1) and the chosen design."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    R = F / reference_F
    names = ("acceleration", "deflection", "tyre load")
    fig = plt.figure(figsize=(11, 9))
    ax = fig.add_subplot(2, 2, 1, projection="3d")
    ks = np.unique(labels)
    for j in ks:
        m = labels == j
        ax.scatter(R[m, 0], R[m, 1], R[m, 2], color=f"C{j}", s=10, label=f"cluster {j}")
    ax.scatter([1], [1], [1], c="red", marker="x", s=60, label="hp_original")
    ax.scatter(*R[chosen], c="black", marker="*", s=120, label="chosen")
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.set_zlabel(names[2])
    for n, (a, b) in enumerate(((0, 1), (0, 2), (1, 2))):
        ax2 = fig.add_subplot(2, 2, n + 2)
        for j in ks:
            m = labels == j
            ax2.scatter(R[m, a], R[m, b], color=f"C{j}", s=10, label=f"cluster {j}")
        ax2.scatter([1], [1], c="red", marker="x", s=60, label="hp_original")
        ax2.scatter(R[chosen, a], R[chosen, b], c="black", marker="*", s=120, label="chosen")
        if chosen_rounded_F is not None:
            Rr = chosen_rounded_F / reference_F
            ax2.scatter(
                Rr[a], Rr[b], facecolors="none", edgecolors="black", s=120, label="chosen, rounded"
            )
        ax2.set_xlabel(f"RMS {names[a]} / hp_original")
        ax2.set_ylabel(f"RMS {names[b]} / hp_original")
        ax2.grid(alpha=0.3)
        if n == 0:
            ax2.legend(fontsize=8)
    fig.suptitle("Pareto front (relative to hp_original), K-means clusters")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
