"""ROS 2 message definitions as rosbag2 writes them into MCAP schemas (pure Python, no rclpy).

Reads the installed ``share/<pkg>/msg/<Type>.msg`` and ``<Type>.json`` files of the ROS
environment (the venv). The schema data is the type's ``.msg`` text followed by each dependency
once, depth-first, each after a line of 80 ``=`` and a line ``MSG: pkg/Type`` (the
``ros2msg`` encoding). The type hash (``RIHS01_...``) comes from the ``.json`` file.
"""

from __future__ import annotations

import json
import os
import re
import sys
from functools import lru_cache
from pathlib import Path

from bench_nodes.errors import VbenchError

PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
}  # fmt: skip
SEPARATOR = "=" * 80


def share_dirs() -> list[Path]:
    """Where installed interface files live: AMENT_PREFIX_PATH entries, then the venv."""
    dirs = [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(":") if p]
    dirs.append(Path(sys.prefix) / "share")
    return dirs


def _find(pkg: str, name: str, ext: str) -> Path:
    for d in share_dirs():
        p = d / pkg / "msg" / f"{name}.{ext}"
        if p.exists():
            return p
    raise VbenchError(f"message definition {pkg}/msg/{name}.{ext} not found in {share_dirs()}")


def _split(ros_type: str) -> tuple[str, str]:
    parts = ros_type.split("/")
    if len(parts) == 3:
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise VbenchError(f"not a ROS message type: {ros_type!r}")


def dependencies(pkg: str, text: str) -> list[str]:
    """The complex field types of a .msg text, as ``pkg/Type``, in field order."""
    out = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        if len(tokens) < 2 or "=" in tokens[1]:
            continue  # constants
        base = re.sub(r"\[.*\]$", "", tokens[0])
        base = re.sub(r"<=\d+$", "", base)
        if base in PRIMITIVES:
            continue
        out.append(base if "/" in base else f"{pkg}/{base}")
    return out


@lru_cache(maxsize=64)
def schema_text(ros_type: str) -> str:
    """The full concatenated ``ros2msg`` definition of ``ros_type`` (``pkg/msg/Type``)."""
    pkg, name = _split(ros_type)
    top = _find(pkg, name, "msg").read_text()
    seen: list[str] = []

    def walk(p: str, text: str) -> None:
        for dep in dependencies(p, text):
            if dep in seen:
                continue
            seen.append(dep)
            dp, dn = dep.split("/")
            walk(dp, _find(dp, dn, "msg").read_text())

    walk(pkg, top)
    parts = [top.rstrip("\n")]
    for dep in seen:
        dp, dn = dep.split("/")
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{_find(dp, dn, 'msg').read_text().rstrip()}")
    return "\n".join(parts) + "\n"


@lru_cache(maxsize=64)
def type_hash(ros_type: str) -> str:
    """The RIHS01 type hash of ``ros_type`` from its installed .json description."""
    pkg, name = _split(ros_type)
    data = json.loads(_find(pkg, name, "json").read_text())
    full = f"{pkg}/msg/{name}"
    for entry in data["type_hashes"]:
        if entry["type_name"] == full:
            return str(entry["hash_string"])
    raise VbenchError(f"no type hash for {full}")
