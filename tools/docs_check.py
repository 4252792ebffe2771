"""The docs test: every command quoted in README.md and docs/*.md is checked against the program.

    .venv/bin/python tools/docs_check.py [FILE.md ...]     # default: README.md and docs/*.md

Two kinds of quote:

- A **transcript**: in a fenced block, a line ``$ command`` (continued by a trailing ``\\``)
  and the lines after it, up to the next ``$`` or the block's end, are what it prints. The
  command runs in bash, in a scratch folder that links the repo's top-level entries (so
  ``bags/reference`` reads the committed bags and a ``--plot road.png`` lands in the scratch
  folder), with ``.venv/bin`` first on PATH, stdout and stderr merged as a terminal shows them.
  The output must equal the quote line by line (trailing spaces aside); a line ``...`` stands
  for any number of lines, for an excerpt.
- A **command**: any other ``vbench ...`` line of a fenced block, and any inline
  ```vbench ...``` span of the prose. Its subcommand must exist and every ``--option`` it names
  must be an option of that subcommand today (a renamed option's old name is not).

Prints one line per difference (``FILE:LINE: ...``, with a diff for a transcript) and exits 1
on any; exits 0 with a count when everything matches.
"""

from __future__ import annotations

import argparse
import difflib
import os
import re
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FENCE = re.compile(r"^(```|~~~)")
INLINE = re.compile(r"`(vbench [^`]+)`")
OPTION = re.compile(r"(?<![\w-])(--[a-z][a-z0-9-]*)")
ELLIPSIS = "..."
TIMEOUT_S = 300


@dataclass
class Transcript:
    """One ``$ command`` and the output the docs quote for it."""

    path: Path
    line: int
    command: str
    expected: list[str]


@dataclass
class Command:
    """A ``vbench`` command the docs quote without its output."""

    path: Path
    line: int
    text: str


def _blocks(lines: list[str]) -> Iterator[tuple[int, list[str]]]:
    """(first line number, lines) of each fenced block."""
    inside, start, body = False, 0, []
    for i, line in enumerate(lines, 1):
        if FENCE.match(line.strip()):
            if inside:
                yield start, body
            inside, start, body = not inside, i + 1, []
        elif inside:
            body.append(line)


def _joined(body: list[str], i: int) -> tuple[str, int]:
    """The logical line at ``body[i]`` with its ``\\`` continuations, and the next index."""
    parts = [body[i]]
    while parts[-1].rstrip().endswith("\\") and i + 1 < len(body):
        parts[-1] = parts[-1].rstrip()[:-1]
        i += 1
        parts.append(body[i])
    return " ".join(p.strip() for p in parts), i + 1


def parse(path: Path) -> tuple[list[Transcript], list[Command]]:
    """The transcripts and commands quoted in one Markdown file."""
    lines = path.read_text().splitlines()
    transcripts, commands = [], []
    in_block = set()
    for start, body in _blocks(lines):
        in_block.update(range(start - 1, start + len(body) + 1))
        i = 0
        while i < len(body):
            if body[i].startswith("$ "):
                text, j = _joined(body, i)
                k = j
                while k < len(body) and not body[k].startswith("$ "):
                    k += 1
                transcripts.append(Transcript(path, start + i, text[2:], body[j:k]))
                if re.match(r"(\.venv/bin/)?vbench\s", text[2:]):
                    commands.append(Command(path, start + i, text[2:]))
                i = k
                continue
            text, j = _joined(body, i)
            if re.match(r"(\.venv/bin/)?vbench\s", text.strip()):
                commands.append(Command(path, start + i, text.split(" #")[0].strip()))
            i = j
    for n, line in enumerate(lines, 1):
        if n not in in_block:
            commands += [Command(path, n, m.group(1)) for m in INLINE.finditer(line)]
    return transcripts, commands


def _scratch(d: Path) -> Path:
    """Link every top-level entry of the repo into ``d`` (writes stay in ``d``)."""
    for entry in REPO.iterdir():
        if not entry.name.startswith(".") or entry.name == ".venv":
            (d / entry.name).symlink_to(entry)
    return d


def _matches(expected: list[str], actual: list[str]) -> bool:
    parts = [r"(?:[^\n]*\n)*?" if e.strip() == ELLIPSIS else re.escape(e) + r"\n" for e in expected]
    return re.fullmatch("".join(parts), "".join(a + "\n" for a in actual)) is not None


def run_transcript(t: Transcript, cwd: Path) -> list[str]:
    """The differences of one transcript (none when the output is the quote)."""
    env = dict(os.environ, PYTHONUNBUFFERED="1", COLUMNS="100", NO_COLOR="1")
    env["PATH"] = f"{REPO / '.venv' / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    try:
        r = subprocess.run(
            ["bash", "-c", t.command],
            cwd=cwd,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=TIMEOUT_S,
        )
    except subprocess.TimeoutExpired:
        return [f"{_where(t)}: '{t.command}' ran over {TIMEOUT_S} s"]
    actual = [a.rstrip() for a in r.stdout.splitlines()]
    expected = [e.rstrip() for e in t.expected]
    if _matches(expected, actual):
        return []
    diff = difflib.unified_diff(expected, actual, "quoted", "printed", lineterm="", n=1)
    return [f"{_where(t)}: '{t.command}' prints otherwise:", *(f"    {d}" for d in diff)]


def _where(x: Transcript | Command) -> str:
    return f"{x.path.relative_to(REPO) if x.path.is_relative_to(REPO) else x.path}:{x.line}"


def _parsers() -> dict[tuple[str, ...], argparse.ArgumentParser]:
    """Every command's parser by its words: the ``vbench`` tree and bench-zdt's own."""
    from analysis.bench import bench_zdt
    from vbench_cli.main import build_parser
    from vbench_core.grammar import leaf_parsers

    top = build_parser()
    found: dict[tuple[str, ...], argparse.ArgumentParser] = {(): top}
    found.update(dict(leaf_parsers(top)))
    found[("optimise", "bench-zdt")] = bench_zdt.parser("vbench optimise bench-zdt")
    return found


def check_command(c: Command, parsers: dict[tuple[str, ...], argparse.ArgumentParser]) -> list[str]:
    """The problems of one quoted command: an unknown subcommand or option."""
    words = c.text.replace("[", " ").replace("]", " ").replace("|", " ").split()[1:]
    path: tuple[str, ...] = ()
    groups = {k[: i + 1] for k in parsers for i in range(len(k))}
    for w in words:
        if (*path, w) in groups:
            path = (*path, w)
        elif w.startswith("<"):  # a placeholder ("vbench <command>")
            return []
        elif not w.startswith("-"):
            break
    if path == () and words and not words[0].startswith("-"):
        return [f"{_where(c)}: '{c.text}': no such vbench command"]
    if path not in parsers:
        if any(k[: len(path)] == path and len(k) > len(path) for k in parsers) and not [
            w for w in words[len(path) :] if w.startswith("--")
        ]:
            return []  # a group named on its own ("`vbench drive`")
        return [f"{_where(c)}: '{c.text}': no such vbench command"]
    p = parsers[path]
    known = {s for a in p._actions if a.help != argparse.SUPPRESS for s in a.option_strings}
    bad = [o for o in OPTION.findall(" ".join(words)) if o not in known]
    return [f"{_where(c)}: '{c.text}': vbench {' '.join(path)} has no option {o}" for o in bad]


def main(argv: list[str] | None = None) -> int:
    """Check the files; print the differences; exit 1 on any."""
    files = [Path(a).resolve() for a in (argv or [])] or [
        REPO / "README.md",
        *sorted((REPO / "docs").glob("*.md")),
    ]
    transcripts, commands = [], []
    for f in files:
        t, c = parse(f)
        transcripts += t
        commands += c
    parsers = _parsers()
    problems = [p for c in commands for p in check_command(c, parsers)]
    with tempfile.TemporaryDirectory(prefix="vbench-docs-") as tmp:
        cwd = _scratch(Path(tmp))
        for t in transcripts:
            problems += run_transcript(t, cwd)
    for p in problems:
        print(p)
    if problems:
        print(f"docs: {len([p for p in problems if not p.startswith('    ')])} difference(s)")
        return 1
    print(
        f"docs: {len(transcripts)} transcript(s) and {len(commands)} command(s) in "
        f"{len(files)} file(s) match the program"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
