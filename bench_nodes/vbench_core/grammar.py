"""One grammar for every command line of vbench: one-line usage errors, defaults with their
units in every ``--help``, an example in every ``--help``, and renamed options that say their
new name.

The names: ``--out DIR`` is always a folder to create; a single file written is named by its
format (``--csv FILE``, ``--rrd FILE``, ``--results FILE`` for JSON, ``--frf-out FILE``);
``--json`` is always a flag (machine-readable output on stdout); a population is ``--pop-size``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any, NoReturn

from vbench_core.exitcodes import EXIT_BAD_INPUT

UNIT_SUFFIXES = {
    "-s": "s",
    "-hz": "Hz",
    "-kmh": "km/h",
    "-mm": "mm",
    "-kg": "kg",
    "-m": "m",
    "-mps": "m/s",
    "-mps2": "m/s^2",
    "-m3": "m^3",
}
"""An option's unit, read from the end of its name (``--duration-s``: seconds)."""

UNITS_BY_NAME = {"--fs": "Hz", "--band-lo": "cycles/m", "--band-hi": "cycles/m", "--gd-n0": "m^3"}
"""Options whose name does not end in a unit."""

UNITLESS = frozenset(
    {
        "--seed",
        "--seeds",
        "--first-seed",
        "--waviness",
        "--pop-size",
        "--generations",
        "--k",
        "--roads",
        "--workers",
        "--flow-window",
        "--iterations",
        "--gain",
        "--first-gain",
        "--goal",
        "--reg",
        "--rate",
        "--decimate",
        "--wait-subscribers",
        "--jobs",
        "--pc",
        "--pm",
        "--eta-c",
        "--eta-m",
        "--slope",
        "--port",
        "--domain-id",
    }
)
"""Numeric options that are counts, ratios or indices: no unit."""


def unit_of(action: argparse.Action) -> str | None:
    """The unit of an option's value, from its name; None for none known."""
    for name in action.option_strings:
        if name in UNITS_BY_NAME:
            return UNITS_BY_NAME[name]
        for suffix, unit in sorted(UNIT_SUFFIXES.items(), key=lambda kv: -len(kv[0])):
            if name.endswith(suffix):
                return unit
    return None


def shows_default(action: argparse.Action) -> bool:
    """Whether ``--help`` owes the reader this option's default: it has a value one can state
    (not None, not a flag's False)."""
    if not action.option_strings or action.required or action.help == argparse.SUPPRESS:
        return False
    d = action.default
    return d is not None and d is not False and d is not argparse.SUPPRESS


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions and epilogs kept as written (the example's lines), and ``(default: V unit)``
    added to every option whose help does not state its default already."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if shows_default(action) and "default" not in text:
            unit = unit_of(action)
            value = f"{action.default}{' ' + unit if unit else ''}"
            text = f"{text} (default: {value.replace('%', '%%')})".lstrip()
        return text


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit code 2, with the grammar's
    help formatter."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        """Print ``<prog>: error: message`` and exit 2."""
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def example(*commands: str) -> str:
    """An ``--help`` epilog: the example commands, one per line."""
    return "example:\n" + "\n".join(f"  {c}" for c in commands)


class _Renamed(argparse.Action):
    def __call__(self, parser: argparse.ArgumentParser, *_: Any, **__: Any) -> None:
        parser.error(f"{self.option_strings[0]} is now {self.const}")


def renamed(parser: argparse.ArgumentParser, old: str, new: str) -> None:
    """Refuse the old name of an option with its new one (hidden from ``--help``). ``new`` may
    carry a reason: ``"--csv FILE (--out is a folder everywhere)"``."""
    parser.add_argument(old, nargs="?", action=_Renamed, const=new, help=argparse.SUPPRESS)


def leaf_parsers(
    parser: argparse.ArgumentParser, path: Sequence[str] = ()
) -> list[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    """Every parser that runs a command (no further subcommand), with its words."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        return [(tuple(path), parser)]
    out = []
    for name, p in subs[0].choices.items():
        out += leaf_parsers(p, (*path, name))
    return out
