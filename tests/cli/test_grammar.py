"""One CLI grammar (issue 24 §5): every ``--help`` states its defaults with units and an example
that parses; one name per idea (``--out`` a folder, ``--json`` a flag, ``--pop-size``,
``--rrd``); the old names are refused with the new one, in one line."""

from __future__ import annotations

import argparse
import shlex

import pytest

from tests.cli.option_checks import one_line_exit_2
from tests.conftest import vbench_inprocess
from vbench_cli.main import build_parser
from vbench_core.grammar import UNITLESS, leaf_parsers, shows_default, unit_of

LEAVES = [(" ".join(words), p) for words, p in leaf_parsers(build_parser())]
OWN_ARGS = {"optimise bench-zdt"}
"""Commands that hand every argument to a program of their own (checked below, by its help)."""


def _options(p: argparse.ArgumentParser) -> list[argparse.Action]:
    return [
        a
        for a in p._actions
        if a.option_strings
        and a.help != argparse.SUPPRESS
        and not isinstance(a, argparse._HelpAction)
    ]


def _help_of(p: argparse.ArgumentParser, a: argparse.Action) -> str:
    """The option's own text in ``--help``, as the formatter writes it (unwrapped)."""
    return p._get_formatter()._expand_help(a)


def test_the_walk_finds_every_command() -> None:
    names = {n for n, _ in LEAVES}
    assert {"road check", "simulate", "run", "campaign", "bag recover", "compare"} <= names
    assert {"drive make sweep", "drive identify", "drive iterate", "bench check", "view"} <= names
    assert "console" in names and len(names) == 17, names


@pytest.mark.parametrize(("name", "parser"), LEAVES, ids=[n for n, _ in LEAVES])
def test_every_help_has_an_example_that_parses(name: str, parser: argparse.ArgumentParser) -> None:
    if name in OWN_ARGS:
        return
    epilog = parser.epilog or ""
    assert epilog.startswith("example:\n"), f"{name}: no example"
    examples = [line.strip() for line in epilog.splitlines()[1:] if line.strip()]
    assert examples
    for ex in examples:
        words = shlex.split(ex)
        assert words[: 1 + len(name.split())] == ["vbench", *name.split()], ex
        build_parser(words[1:]).parse_args(words[1:])  # a usage error exits 2 here
    assert "example:\n  vbench " in parser.format_help()


@pytest.mark.parametrize(("name", "parser"), LEAVES, ids=[n for n, _ in LEAVES])
def test_every_option_says_what_it_is_and_its_default_with_its_unit(
    name: str, parser: argparse.ArgumentParser
) -> None:
    for a in _options(parser):
        text = _help_of(parser, a)
        opt = a.option_strings[0]
        assert a.help, f"{name} {opt}: no help"
        if shows_default(a):
            assert "default" in text, f"{name} {opt}: its default {a.default!r} is not shown"
        if a.type in (int, float) and opt not in UNITLESS:
            assert unit_of(a) or "(" in text, f"{name} {opt}: a number without a unit"
        if unit_of(a) and shows_default(a) and "(default: " in text:
            assert text.endswith(f"(default: {a.default} {unit_of(a)})"), text


def test_a_default_is_shown_with_its_unit_in_the_help_text() -> None:
    out = vbench_inprocess("road", "check", "--help").stdout
    flat = " ".join(out.split())
    assert "raised-cosine ramp-in (default: 2.0 s)" in flat
    assert "band low limit (default: 0.011 cycles/m)" in flat
    assert "sample rate (default: 1000 Hz)" in flat
    assert "road seed (default: 1)" in flat


@pytest.mark.parametrize(("name", "parser"), LEAVES, ids=[n for n, _ in LEAVES])
def test_one_name_per_idea(name: str, parser: argparse.ArgumentParser) -> None:
    opts = {s: a for a in _options(parser) for s in a.option_strings}
    assert not {"--pop", "--save", "--rerun-save"} & set(opts), name
    if "--out" in opts:  # a folder, in every command
        assert "folder" in (opts["--out"].help or ""), f"{name}: --out is not a folder"
    if "--json" in opts:  # a flag, in every command
        assert opts["--json"].nargs == 0, f"{name}: --json takes a value"
    for flag in ("--csv", "--rrd", "--frf-out"):
        if flag in opts:
            assert opts[flag].metavar == "FILE", f"{name} {flag}"


@pytest.mark.parametrize(
    ("argv", "new"),
    [
        (["optimise", "suspension", "--pop", "20", "--out", "x"], "--pop is now --pop-size"),
        (["view", "bags/reference", "--save", "x.rrd"], "--save is now --rrd"),
        (["simulate", "--suspension", "linear", "--out", "r.csv"], "--out is now --csv"),
        (["road", "generate", "--out", "r.csv"], "--out is now --csv"),
        (["drive", "make", "noise", "--out", "n.csv"], "--out is now --csv"),
        (["drive", "identify", "a.csv", "--out", "f.npz"], "--out is now --frf-out"),
        (["run", "--suspension", "linear", "--rerun-save", "x.rrd"], "--rerun-save is now --rrd"),
        (["optimise", "bench-zdt", "--json", "r.json"], "write 'r.json' with --results FILE"),
    ],
)
def test_an_old_name_is_refused_with_the_new_one(argv: list[str], new: str, tmp_path) -> None:
    one_line_exit_2(vbench_inprocess(*argv), new)


def test_bench_zdt_help_shows_its_defaults_and_an_example() -> None:
    r = vbench_inprocess("optimise", "bench-zdt", "--help")
    assert r.returncode == 0
    flat = " ".join(r.stdout.split())
    assert "population size (default: 50)" in flat
    assert "runs per algorithm (seeds s..s+n-1) (default: 10)" in flat
    assert "example: vbench optimise bench-zdt --seeds 2" in flat
    assert "(default: None)" not in flat and "(default: False)" not in flat
