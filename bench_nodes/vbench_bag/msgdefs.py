"""ROS 2 message definitions as rosbag2 writes them into MCAP schemas (pure Python, no rclpy).

Reads the installed ``share/<pkg>/msg/<Type>.msg`` and ``<Type>.json`` files of the ROS
environment (the venv). The schema data reproduces rosbag2 Jazzy's message-definition source
byte for byte (see :func:`schema_text`); the type hash (``RIHS01_...``) comes from the
``.json`` file.
"""

from __future__ import annotations

import json
import os
import re
import sys
from functools import lru_cache
from pathlib import Path

from vbench_core.errors import VbenchError

# rosbag2 Jazzy, rosbag2_cpp/src/rosbag2_cpp/message_definitions/
# local_message_definition_source.cpp: the field-type pattern and the primitive set it skips
# (``wstring`` is not in it). Every match of the pattern over the raw .msg text is a field type.
MSG_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
PRIMITIVES = frozenset(
    {
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
    }
)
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


def _msg_text(ros_type: str) -> str:
    pkg, name = _split(ros_type)
    return _find(pkg, name, "msg").read_text()


def dependencies(pkg: str, text: str) -> list[str]:
    """The complex field types of a .msg text as ``pkg/Type``, sorted and unique: rosbag2's
    ``parse_msg_dependencies`` (a ``std::set``, so byte-wise sorted)."""
    out = set()
    for m in MSG_FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in PRIMITIVES:
            continue
        out.add(t if "/" in t else f"{pkg}/{t}")
    return sorted(out, key=lambda s: s.encode())


@lru_cache(maxsize=64)
def schema_text(ros_type: str) -> str:
    """The ``ros2msg`` schema of ``ros_type`` (``pkg/msg/Type``) exactly as rosbag2 Jazzy's
    ``LocalMessageDefinitionSource::get_full_text`` builds it: the type's .msg text as read,
    then for each dependency (sorted at each level, depth first, each type once) a newline, a
    line of 80 ``=``, a line ``MSG: pkg/Type`` and that type's .msg text as read."""
    seen: set[str] = set()

    def append(ros_t: str, depth: int) -> str:
        if depth <= 0:
            raise VbenchError(f"message definition of {ros_type} nests too deeply")
        text = _msg_text(ros_t)
        out = text
        for dep in dependencies(_split(ros_t)[0], text):
            if dep not in seen:
                seen.add(dep)
                out += f"\n{SEPARATOR}\nMSG: {dep}\n" + append(dep, depth - 1)
        return out

    return append(ros_type, 50)  # rosbag2's default maximum recursion depth


def starts_with_header(ros_type: str) -> bool:
    """Whether the first field of ``ros_type`` is a ``std_msgs/Header`` (so its CDR begins
    with the header stamp)."""
    first = MSG_FIELD_TYPE.search(_msg_text(ros_type))
    return first is not None and first.group(1) in ("std_msgs/Header", "Header")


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
