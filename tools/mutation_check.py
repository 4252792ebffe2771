"""Mutation check of the safety and integrity tests (issue 16's bar).

Each mutant replaces one limit check in ``bench_nodes/safety.py`` with "no event" (or makes
``StampTracker`` count no gaps), in a copy of the package put first on ``PYTHONPATH``; the
working tree is never touched. A mutant is *killed* when at least one test fails. Prints a
Markdown table and exits 1 if any mutant survives.

    .venv/bin/python tools/mutation_check.py [pytest args, default: the two unit-test files]
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PKG = REPO / "bench_nodes" / "bench_nodes"
TESTS = ["tests/test_safety.py", "tests/test_integrity.py"]
NO_EVENT = ast.parse("[]", mode="eval").body

Mutate = Callable[[ast.Module], int]


def _grade_call(check: str) -> Mutate:
    """The call ``self._grade("<check>", ...)`` becomes ``[]``."""

    def mutate(tree: ast.Module) -> int:
        hits = 0

        class T(ast.NodeTransformer):
            def visit_Call(self, node: ast.Call) -> ast.AST:
                self.generic_visit(node)
                f = node.func
                if (
                    isinstance(f, ast.Attribute)
                    and f.attr == "_grade"
                    and node.args
                    and isinstance(node.args[0], ast.Constant)
                    and node.args[0].value == check
                ):
                    nonlocal hits
                    hits += 1
                    return ast.copy_location(ast.List(elts=[], ctx=ast.Load()), node)
                return node

        T().visit(tree)
        return hits

    return mutate


def _body(func: str, cls: str | None = None, body: str = "return []") -> Mutate:
    """The body of ``func`` becomes ``body``."""

    def mutate(tree: ast.Module) -> int:
        hits = 0
        for node in ast.walk(tree):
            scope = node.body if isinstance(node, ast.ClassDef) and node.name == cls else None
            if cls is None and node is tree:
                scope = tree.body
            for fn in scope or []:
                if isinstance(fn, ast.FunctionDef) and fn.name == func:
                    fn.body = ast.parse(body).body
                    hits += 1
        return hits

    return mutate


def _if_body(func: str, test_src: str, body: str = "pass") -> Mutate:
    """In ``func``, the ``if`` whose test reads ``test_src`` gets the body ``body``."""

    def mutate(tree: ast.Module) -> int:
        hits = 0
        for fn in ast.walk(tree):
            if isinstance(fn, ast.FunctionDef) and fn.name == func:
                for node in ast.walk(fn):
                    if isinstance(node, ast.If) and ast.unparse(node.test) == test_src:
                        node.body = ast.parse(body).body
                        hits += 1
        return hits

    return mutate


MUTANTS: list[tuple[str, str, Mutate]] = [
    *[
        ("safety.py", f"{c}: no event", _grade_call(c))
        for c in (
            "setpoint_stroke",
            "setpoint_velocity",
            "actuator_stroke",
            "actuator_velocity",
            "sprung_accel",
            "suspension_travel",
            "tyre_unloading",
        )
    ],
    ("safety.py", "_grade: no trip event", _if_body("_grade", "abs(value) > trip", "pass")),
    (
        "safety.py",
        "_grade: no warn event",
        _if_body("_grade", "abs(value) > warn and check not in self.warnings", "pass"),
    ),
    ("safety.py", "_grade: NaN passes", _if_body("_grade", "not math.isfinite(value)", "pass")),
    ("safety.py", "saturation flags: no event", _body("_saturated", "Supervisor")),
    (
        "safety.py",
        "staleness: no event",
        _body("_lag", "Supervisor", "self.last_stamp[name] = stamp\nreturn []"),
    ),
    ("safety.py", "sensor silence: no event", _body("stale", "Supervisor")),
    ("safety.py", "e-stop: no event", _body("estop", "Supervisor")),
    ("safety.py", "undecodable message: no event", _body("fault", "Supervisor")),
    (
        "safety.py",
        "trip not latched (a later trip replaces it)",
        _if_body("_trip", "self.tripped is not None", "pass"),
    ),
    (
        "safety.py",
        "load_limits: warn >= trip accepted",
        _if_body(
            "load_limits",
            "getattr(lim, f'{q}_warn_{unit}') >= getattr(lim, f'{q}_trip_{unit}')",
            "pass",
        ),
    ),
    ("integrity.py", "StampTracker counts no gaps", _if_body("add", "n > 1", "pass")),
    ("integrity.py", "StampTracker: no disorder", _if_body("add", "step <= 0", "return")),
    (
        "integrity.py",
        "verdict ignores the publisher's count",
        _if_body("verdict", "pub is None", "pass"),
    ),
]


def run(pytest_args: list[str]) -> int:
    rows = []
    with tempfile.TemporaryDirectory(prefix="vbench-mutants-") as tmp:
        for module, name, mutate in MUTANTS:
            root = Path(tmp) / "m"
            shutil.rmtree(root, ignore_errors=True)
            shutil.copytree(PKG, root / "bench_nodes")
            target = root / "bench_nodes" / module
            tree = ast.parse(target.read_text())
            hits = mutate(tree)
            if hits == 0:
                rows.append((module, name, "NOT APPLIED", ""))
                continue
            target.write_text(ast.unparse(ast.fix_missing_locations(tree)))
            env = dict(os.environ, PYTHONPATH=f"{root}{os.pathsep}{REPO}")
            r = subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "pytest",
                    "-q",
                    "-p",
                    "no:cacheprovider",
                    "-x",
                    *pytest_args,
                ],
                cwd=REPO,
                env=env,
                capture_output=True,
                text=True,
            )
            first = next((ln for ln in r.stdout.splitlines() if ln.startswith("FAILED")), "")
            rows.append(
                (
                    module,
                    name,
                    "killed" if r.returncode != 0 else "SURVIVED",
                    first.removeprefix("FAILED ").split(" - ")[0],
                )
            )
    # the unmutated package passes (else every "killed" above means nothing)
    base = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *pytest_args],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    print("| module | mutant | result | first failing test |")
    print("|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    print(f"\nunmutated: {'pass' if base.returncode == 0 else 'FAIL'}")
    bad = base.returncode != 0 or any(r[2] != "killed" for r in rows)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(run(sys.argv[1:] or TESTS))
