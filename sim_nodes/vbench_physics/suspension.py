"""Suspension configs: load a shipped name or a YAML path, validate, and bind to a vehicle."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vbench_core.errors import ConfigError
from vbench_core.yamlconfig import read_yaml, validate
from vbench_physics import air_spring, hydropneumatic, linear
from vbench_physics.kernel import layout
from vbench_physics.vehicle import CONFIG_DIR, Vehicle

SUSPENSION_DIR = CONFIG_DIR / "suspensions"
TYPES: dict[str, tuple[int, Any]] = {
    "linear": (layout.LINEAR, linear),
    "hydropneumatic": (layout.HYDROPNEUMATIC, hydropneumatic),
    "air_spring": (layout.AIR_SPRING, air_spring),
}


@dataclass(frozen=True)
class SuspensionConfig:
    """A validated suspension file: name, type, values (SI), and the file's full text."""

    name: str
    type: str
    values: dict[str, Any]
    source: str
    source_text: str

    def bind(self, vehicle: Vehicle) -> tuple[int, np.ndarray, np.ndarray]:
        """Kernel kind, parameter vector and initial internal states for this vehicle."""
        kind, module = TYPES[self.type]
        if hasattr(module, "check"):
            module.check(self.values, self.source, vehicle.sprung_mass_kg, vehicle.gravity_mps2)
        p, z = module.pack(self.values, vehicle)
        return kind, p, z


def shipped() -> list[str]:
    """Names of the shipped suspension files."""
    return sorted(p.stem for p in SUSPENSION_DIR.glob("*.yaml"))


def load_suspension(name_or_path: str | Path) -> SuspensionConfig:
    """Load a shipped suspension by name (``hp_original``) or any YAML path.

    Raises:
        ConfigError: naming the file and the key.
    """
    s = str(name_or_path)
    path = Path(s)
    if not s.endswith((".yaml", ".yml")) and "/" not in s:
        path = SUSPENSION_DIR / f"{s}.yaml"
        if not path.exists():
            raise ConfigError(
                f"unknown suspension '{s}' (shipped: {', '.join(shipped())}; or give a YAML path)"
            )
    data, text = read_yaml(path, "suspension")
    if not isinstance(data, dict):
        raise ConfigError(f"suspension file '{path}': expected a mapping of keys to values")
    kind = data.get("type")
    if kind not in TYPES:
        raise ConfigError(
            f"suspension file '{path}': key 'type' = {kind!r} is not one of {', '.join(TYPES)}"
        )
    module = TYPES[kind][1]
    values = validate(
        data, module.SCHEMA, str(path), "suspension", getattr(module, "OPTIONAL", None)
    )
    return SuspensionConfig(path.stem, kind, values, str(path), text)
