"""Loading and validating YAML config files: errors name the file, the key and the range.

Config is data: every file is a flat mapping with the units in its keys. A schema maps each key
to its allowed range (numbers) or allowed values (strings).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import yaml

from vbench_core.errors import ConfigError

NumberRange = tuple[float, float]
Schema = dict[str, NumberRange | tuple[str, ...]]


def read_yaml(path: str | Path, what: str) -> tuple[Any, str]:
    """Parse a YAML file; returns (data, text).

    Raises:
        ConfigError: for a missing or unreadable file or a YAML syntax error (with its line).
    """
    p = Path(path)
    try:
        text = p.read_text()
        return yaml.safe_load(text), text
    except FileNotFoundError:
        raise ConfigError(f"{what} file '{p}' not found") from None
    except IsADirectoryError:
        raise ConfigError(f"{what} file '{p}' is a directory") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read {what} file '{p}': {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{what} file '{p}': YAML syntax error{where}") from None


def validate(
    data: Any,
    schema: Schema,
    source: str,
    what: str,
    optional: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Check a mapping against ``schema``: every key present (or in ``optional`` with its
    default), no unknown key, numbers finite and in range, strings among the allowed values.

    Returns:
        The validated values (numbers as float).
    """
    optional = optional or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{what} file '{source}': expected a mapping of keys to values")
    unknown = sorted(set(data) - set(schema))
    if unknown:
        raise ConfigError(f"{what} file '{source}': unknown key '{unknown[0]}'")
    out: dict[str, Any] = {}
    for key, rule in schema.items():
        if key not in data:
            if key in optional:
                out[key] = optional[key]
                continue
            raise ConfigError(f"{what} file '{source}': missing key '{key}'")
        v = data[key]
        if rule and isinstance(rule[0], str):
            if v not in rule:
                allowed = ", ".join(str(r) for r in rule)
                raise ConfigError(
                    f"{what} file '{source}': key '{key}' = {v!r} is not one of {allowed}"
                )
            out[key] = v
            continue
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ConfigError(f"{what} file '{source}': key '{key}' must be a finite number")
        lo, hi = rule  # type: ignore[misc]
        if not lo <= v <= hi:
            raise ConfigError(
                f"{what} file '{source}': key '{key}' = {v:g} is outside {lo:g}..{hi:g}"
            )
        out[key] = float(v)
    return out
