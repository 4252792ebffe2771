"""Which of a damaged bag's run constants can be proven, and how (see :mod:`vbench_bag.recover`): a
record that fails its CRC is never trusted; a repair from another copy is kept only when it
makes the data section CRC match. No rclpy."""

from __future__ import annotations

import contextlib
import struct

import yaml

from vbench_bag.layout import BagFiles
from vbench_bag.records import Correction
from vbench_bag.scan import Scan
from vbench_bag.writer import (
    ROSBAG2_RECORD,
    RUN_RECORD,
    RUN_START_RECORD,
)

UNVERIFIED = ".unverified"  # suffix of a record that failed its CRC and could not be proven


OUTCOME_KEYS = ("outcome", "outcome_reason", "integrity", "end_ns")  # set at close, not constants


def records_named(found: Scan, name: str) -> list[tuple[int, dict[str, str]]]:
    """(file offset, key/values) of every metadata record called ``name``."""
    return [
        (at, dict(m.metadata))
        for at, m in zip(found.metadata_at, found.metadata, strict=True)
        if m.name == name
    ]


def value_offsets(fh_bytes: bytes) -> dict[str, tuple[int, int]]:
    """Offsets (in a metadata record, from its opcode) and lengths of each value's bytes."""
    (nlen,) = struct.unpack_from("<I", fh_bytes, 9)
    pos = 9 + 4 + nlen + 4  # opcode, length, name, the map's byte length
    out: dict[str, tuple[int, int]] = {}
    while pos < len(fh_bytes):
        (klen,) = struct.unpack_from("<I", fh_bytes, pos)
        key = fh_bytes[pos + 4 : pos + 4 + klen].decode("utf-8", "replace")
        pos += 4 + klen
        (vlen,) = struct.unpack_from("<I", fh_bytes, pos)
        out[key] = (pos + 4, vlen)
        pos += 4 + vlen
    return out


def prove_repair(
    found: Scan, bad_at: int, bad: dict[str, str], good: dict[str, str], keys: list[str]
) -> bool:
    """Whether giving the record at ``bad_at`` the other copy's values of ``keys`` (same
    lengths) makes the data section CRC match: a proof of which copy was damaged."""
    with open(found.path, "rb") as fh:
        fh.seek(bad_at + 1)
        (n,) = struct.unpack("<Q", fh.read(8))
        fh.seek(bad_at)
        raw = fh.read(9 + n)
    try:
        where = value_offsets(raw)
    except (struct.error, IndexError):
        return False
    fixes = []
    for k in keys:
        if k not in where or len(good[k].encode()) != where[k][1]:
            return False
        off, ln = where[k]
        fixes.append(Correction(bad_at + off, raw[off : off + ln], good[k].encode()))
    return found.data_crc_ok(tuple(fixes)) is True


def run_constants(found: Scan, where: BagFiles) -> tuple[dict[str, str], str, set[str]]:
    """The run record to carry on, how its constants were established, and which records
    are unverified; see the module docstring."""
    runs, starts = records_named(found, RUN_RECORD), records_named(found, RUN_START_RECORD)
    run_at, run = runs[-1] if runs else (None, None)
    start_at, start = starts[-1] if starts else (None, None)
    best = dict(run or start or {}) or where.custom_data()
    proof = found.data_crc_ok()
    if proof is not False:
        return best, "proven" if proof else "unverifiable", set()
    unverified = {RUN_RECORD, RUN_START_RECORD, ROSBAG2_RECORD}
    if run is not None and start is not None:
        differ = sorted(k for k in start if k not in OUTCOME_KEYS and run.get(k) != start[k])
        if differ and run_at is not None and prove_repair(found, run_at, run, start, differ):
            return {**run, **{k: start[k] for k in differ}}, "proven (run record repaired)", set()
        if differ and start_at is not None and prove_repair(found, start_at, start, run, differ):
            return run, "proven (start record repaired)", set()
    copies = [c for c in (run, start, where.custom_data() or None) if c]
    keys = sorted({k for c in copies for k in c if k not in OUTCOME_KEYS})
    agreed, unknown = {}, []
    for k in keys:
        vals = {c[k] for c in copies if k in c}
        if len(vals) == 1 and sum(k in c for c in copies) >= 2:
            agreed[k] = vals.pop()
        else:
            unknown.append(k)
    if unknown:
        agreed["run_constants_unknown"] = ",".join(unknown)
        return agreed, "unknown: " + ", ".join(unknown), unverified
    return agreed, "agreed (two or more copies; the records fail the data CRC)", unverified


def custom_data_of(found: Scan, run: dict[str, str]) -> dict[str, str]:
    """Custom data for a rebuilt ``metadata.yaml``: the file's ``rosbag2`` record's, else the
    run record's."""
    for _, rec in reversed(records_named(found, ROSBAG2_RECORD)):
        with contextlib.suppress(yaml.YAMLError, KeyError, TypeError, AttributeError):
            info = yaml.safe_load(rec["serialized_metadata"])
            cd = info.get("custom_data") or {}
            if cd:
                return {str(k): str(v) for k, v in cd.items()}
    return run
