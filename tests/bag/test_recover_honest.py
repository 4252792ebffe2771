"""Recovery that never lies (issue 20, defects 1-8), on copies of a committed reference bag.

Expected values come from the undamaged reference bag read by the independent ``mcap``
reader, or from ``vbench compare`` on the undamaged bag, never from the code under test.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader

from tests.conftest import REPO, vbench_inprocess

REF = REPO / "bags" / "reference" / "hp_original"
MCAP = "hp_original_0.mcap"
KT = "tyre_stiffness_n_per_m"


def _counts(mcap: Path) -> dict[str, int]:
    """Messages per topic, read with the mcap library."""
    out: dict[str, int] = {}
    with open(mcap, "rb") as fh:
        for _, ch, _ in make_reader(fh).iter_messages(log_time_order=False):
            out[ch.topic] = out.get(ch.topic, 0) + 1
    return out


@pytest.fixture(scope="module")
def reference() -> dict:
    """The undamaged bag's message counts and its comparison."""
    out = vbench_inprocess("compare", str(REF), "--json")
    assert out.returncode == 0, out.stderr
    return {"counts": _counts(REF / MCAP), "run": json.loads(out.stdout)["runs"][0]}


def _nonzero(counts: dict[str, int]) -> dict[str, int]:
    return {k: n for k, n in counts.items() if n}


def _copy(tmp_path: Path) -> Path:
    case = tmp_path / "hp_original"
    shutil.copytree(REF, case)
    return case


def _record_value(case: Path, record: str, key: str) -> int:
    """File offset of ``key``'s value in the last metadata record (opcode 0x0C) called
    ``record``, found in the raw bytes (MCAP's framing: opcode, u64 length, u32-prefixed
    name, then the key/value map)."""
    raw = (case / MCAP).read_bytes()
    name = len(record).to_bytes(4, "little") + record.encode()
    starts = [i - 9 for i in range(len(raw)) if raw.startswith(name, i) and raw[i - 9] == 0x0C]
    at = starts[-1]
    pos = raw.index(len(key).to_bytes(4, "little") + key.encode(), at) + 4 + len(key)
    return pos + 4  # past the value's length


def _set(case: Path, offset: int, new: bytes) -> None:
    data = bytearray((case / MCAP).read_bytes())
    data[offset : offset + len(new)] = new
    (case / MCAP).write_bytes(bytes(data))


def _recover(case: Path) -> dict:
    out = vbench_inprocess("bag", "recover", str(case), "--json")
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def _compare(case: Path) -> tuple[int, dict | None, str]:
    out = vbench_inprocess("compare", str(case), "--json")
    return out.returncode, json.loads(out.stdout) if out.returncode == 0 else None, out.stderr


@pytest.mark.parametrize("record", ["vbench.run", "vbench.run.start"])
def test_a_corrupted_run_constant_is_repaired_only_with_proof(tmp_path, reference, record):
    """Defect 1: 600000 -> 900000 in one record; the data CRC proves which copy was hit."""
    case = _copy(tmp_path)
    at = _record_value(case, record, KT)
    _set(case, at, b"9")  # '600000.0' -> '900000.0'
    rc, _, err = _compare(case)
    assert rc == 2 and "recover" in err
    res = _recover(case)
    rc, got, err = _compare(case)
    assert rc == 0, err
    run = got["runs"][0]
    assert run["rms_tyre_load"] == reference["run"]["rms_tyre_load"]  # 2419.8 N, not 3542.7
    assert "repaired by 'vbench bag recover'" in err
    assert res.get("run_constants", "").startswith("proven"), res


def test_run_constants_that_no_copy_proves_are_unknown_and_refused(tmp_path, reference) -> None:
    """Defect 1: both records damaged differently: no copy can be proven, compare refuses."""
    case = _copy(tmp_path)
    _set(case, _record_value(case, "vbench.run", KT), b"9")
    _set(case, _record_value(case, "vbench.run.start", KT), b"7")
    res = _recover(case)
    rc, _, err = _compare(case)
    assert rc == 2 and KT in err and err.count("\n") == 1 and "Traceback" not in err
    assert res.get("run_constants", "").startswith("unknown") and KT in res["run_constants"]


def test_a_missing_metadata_yaml_is_rebuilt(tmp_path, reference) -> None:
    """Defect 3: a crash between closing the MCAP and writing the YAML."""
    from rosbags.highlevel import AnyReader

    case = _copy(tmp_path)
    original = yaml.safe_load((case / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    (case / "metadata.yaml").unlink()
    res = _recover(case)
    assert res["metadata_rebuilt"] and not res["intact"] and not res["damaged_copy"]
    info = yaml.safe_load((case / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    for key in (
        "message_count",
        "starting_time",
        "duration",
        "custom_data",
        "relative_file_paths",
        "storage_identifier",
    ):
        assert info[key] == original[key], key
    by_topic = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    for t in original["topics_with_message_count"]:
        got = by_topic[t["topic_metadata"]["name"]]
        assert got["message_count"] == t["message_count"]
        assert (
            got["topic_metadata"]["offered_qos_profiles"]
            == (t["topic_metadata"]["offered_qos_profiles"])
        )
    with AnyReader([case]) as reader:
        assert sum(1 for _ in reader.messages()) == sum(reference["counts"].values())


def test_lost_counts_what_the_bag_said_it_had(tmp_path, reference) -> None:
    """Defect 4: a 49 % truncation loses what metadata.yaml listed, not only a torn chunk."""
    case = _copy(tmp_path)
    data = (case / MCAP).read_bytes()
    (case / MCAP).write_bytes(data[: int(len(data) * 0.51)])
    res = _recover(case)
    kept = sum(res["messages"].values())
    assert sum(res["lost"].values()) == sum(reference["counts"].values()) - kept > 0
    for topic, n in reference["counts"].items():
        assert res["messages"].get(topic, 0) + res["lost"].get(topic, 0) == n, topic


def test_a_flipped_chunk_crc_field_keeps_its_messages(tmp_path, reference) -> None:
    """Defect 5: the CRC field alone is hit; the data and the index agree."""
    case = _copy(tmp_path)
    with open(case / MCAP, "rb") as fh:
        chunks = sorted(
            make_reader(fh).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset
        )
    crc_at = chunks[len(chunks) // 2].chunk_start_offset + 9 + 24
    data = bytearray((case / MCAP).read_bytes())
    data[crc_at + 1] ^= 0x40
    (case / MCAP).write_bytes(bytes(data))
    res = _recover(case)
    assert not res["intact"] and sum(res["lost"].values()) == 0
    assert _nonzero(res["messages"]) == reference["counts"]
    assert any("CRC field is damaged" in p for p in res["problems"])
    assert res["run_constants"].startswith("proven")
    assert _compare(case)[0] == 0


@pytest.mark.parametrize("where", [3, 8 + 9 + 4 + 1], ids=["magic", "profile"])
def test_a_damaged_header_is_scanned_past(tmp_path, reference, where) -> None:
    """Defect 6: a one-byte flip in the leading magic or the profile."""
    case = _copy(tmp_path)
    data = bytearray((case / MCAP).read_bytes())
    data[where] ^= 0x04
    (case / MCAP).write_bytes(bytes(data))
    rc, _, err = _compare(case)
    assert rc == 2 and "recover" in err
    res = _recover(case)
    assert _nonzero(res["messages"]) == reference["counts"] and sum(res["lost"].values()) == 0
    assert any("magic" in p or "profile" in p for p in res["problems"])
    rc, got, _ = _compare(case)
    assert rc == 0 and got["runs"][0]["rms_accel"] == reference["run"]["rms_accel"]


def test_metadata_yaml_is_kept_beside_the_new_one(tmp_path) -> None:
    """Defect 7: nothing the user had is lost."""
    case = _copy(tmp_path)
    before = (case / "metadata.yaml").read_bytes()
    data = (case / MCAP).read_bytes()
    (case / MCAP).write_bytes(data[: len(data) // 2])
    _recover(case)
    assert (case / "metadata.yaml.damaged").read_bytes() == before
    assert (case / "metadata.yaml").read_bytes() != before


def test_compare_view_and_report_say_a_bag_was_recovered(tmp_path) -> None:
    """Defect 8: one warning line, with the lost count, in compare, view and the report."""
    case = _copy(tmp_path)
    data = (case / MCAP).read_bytes()
    (case / MCAP).write_bytes(data[: int(len(data) * 0.8)])
    lost = sum(_recover(case)["lost"].values())
    assert lost > 0
    out = vbench_inprocess("compare", str(case), "--report", str(tmp_path / "report"))
    assert out.returncode == 0, out.stderr
    # the recovery's note, once (compare may also warn of a short window: not counted here)
    note = [ln for ln in out.stderr.splitlines() if "lost" in ln]
    assert len(note) == 1 and note[0].startswith("warning:") and f"{lost} messages lost" in note[0]
    assert f"{lost} messages lost" in (tmp_path / "report" / "report.md").read_text()
    view = vbench_inprocess("view", str(case), "--rrd", str(tmp_path / "v.rrd"))
    assert view.returncode == 0, view.stderr
    assert sum(f"{lost} messages lost" in ln for ln in view.stderr.splitlines()) == 1
