"""Bags written as rosbag2 writes them by default, made here without vbench's writer.

rosbag2's MCAP storage leaves chunk CRCs at 0 ("not computed", by MCAP's definition) and, by
default, does not compress chunks; a bag may be split into several files, and a writer may
leave the message indexes out. Each case is written with the ``mcap`` package's own writer
from the messages of a committed reference bag, with a hand-written ``metadata.yaml`` whose
custom data carries the run (as ``ros2 bag record --custom-data`` does) and no ``vbench.run``
record. ``compare``, ``view``, ``replay`` and ``bag recover`` must read every one of them,
keep every message and give the reference's figures.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap.writer import CompressionType, IndexType, Writer

from tests.conftest import REPO, vbench_inprocess
from vbench_bag.window import default_topics, load_window

REF = REPO / "bags" / "reference" / "hp_original"
CASES = {
    "none-nocrc": (CompressionType.NONE, False, IndexType.ALL, 1),
    "zstd-nocrc": (CompressionType.ZSTD, False, IndexType.ALL, 1),
    "lz4-crc": (CompressionType.LZ4, True, IndexType.ALL, 1),
    "none-nocrc-split": (CompressionType.NONE, False, IndexType.ALL, 2),
    "none-nocrc-noindex": (CompressionType.NONE, False, IndexType.ALL & ~IndexType.MESSAGE, 1),
}


def _reference_messages() -> tuple[list, dict[str, str]]:
    """(schema, channel, message) of the reference bag in file order, and its run record."""
    with open(next(REF.glob("*.mcap")), "rb") as fh:
        reader = make_reader(fh)
        run = next(dict(m.metadata) for m in reader.iter_metadata() if m.name == "vbench.run")
        fh.seek(0)
        msgs = list(make_reader(fh).iter_messages(log_time_order=False))
    return msgs, run


def _write(folder: Path, case: str) -> dict[str, int]:
    """Write the case's bag as rosbag2 would; returns messages per topic."""
    compression, crcs, index, n_files = CASES[case]
    msgs, run = _reference_messages()
    folder.mkdir(parents=True)
    names = [f"{folder.name}_{k}.mcap" for k in range(n_files)]
    per = -(-len(msgs) // n_files)
    counts: dict[str, int] = {}
    files = []
    for k, name in enumerate(names):
        part = msgs[k * per : (k + 1) * per]
        with open(folder / name, "wb") as fh:
            w = Writer(
                fh,
                chunk_size=768 * 1024,
                compression=compression,
                index_types=index,
                enable_crcs=crcs,
            )
            w.start(profile="ros2", library="rosbag2 (a test's imitation)")
            w.add_metadata("rosbag2", {"serialized_metadata": ""})  # at open, as rosbag2 does
            sids: dict[int, int] = {}
            cids: dict[int, int] = {}
            for schema, ch, _ in msgs:  # every file registers every channel, as a split does
                if schema.id not in sids:
                    sids[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
                if ch.id not in cids:
                    meta = dict(ch.metadata)
                    cids[ch.id] = w.register_channel(ch.topic, "cdr", sids[schema.id], meta)
            for _, ch, m in part:
                w.add_message(cids[ch.id], m.log_time, m.data, m.publish_time, 0)
                counts[ch.topic] = counts.get(ch.topic, 0) + 1
            w.finish()
        times = [m.log_time for _, _, m in part]
        files.append(
            {
                "path": name,
                "starting_time": {"nanoseconds_since_epoch": min(times)},
                "duration": {"nanoseconds": max(times) - min(times)},
                "message_count": len(part),
            }
        )
    topics = {}
    for _, ch, _ in msgs:
        topics.setdefault(ch.topic, ch)
    start = min(f["starting_time"]["nanoseconds_since_epoch"] for f in files)
    end = max(
        f["starting_time"]["nanoseconds_since_epoch"] + f["duration"]["nanoseconds"] for f in files
    )
    info = {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": end - start},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": len(msgs),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t,
                    "type": "",
                    "serialization_format": "cdr",
                    "offered_qos_profiles": yaml.safe_load(
                        ch.metadata.get("offered_qos_profiles", "[]")
                    ),
                    "type_description_hash": ch.metadata.get("topic_type_hash", ""),
                },
                "message_count": counts.get(t, 0),
            }
            for t, ch in topics.items()
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": names,
        "files": files,
        "custom_data": run,
        "ros_distro": "jazzy",
    }
    (folder / "metadata.yaml").write_text(
        yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False)
    )
    return counts


@pytest.fixture(scope="module")
def reference() -> dict:
    out = vbench_inprocess("compare", str(REF), "--json")
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)["runs"][0]


@pytest.mark.parametrize("case", sorted(CASES))
def test_compare_view_replay_and_recover_read_it(tmp_path, reference, case) -> None:
    bag = tmp_path / "hp_original"
    counts = _write(bag, case)
    meta_before = (bag / "metadata.yaml").read_bytes()

    out = vbench_inprocess("compare", str(bag), "--json")
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)["runs"][0]
    for key, value in reference.items():
        if key != "bag":
            assert got[key] == value, key

    rec = vbench_inprocess("bag", "recover", str(bag), "--json")
    assert rec.returncode == 0, rec.stderr
    res = json.loads(rec.stdout)
    assert res["intact"] and not res["lost"] and not res["problems"], res
    assert {t: n for t, n in res["messages"].items() if n} == counts
    assert (bag / "metadata.yaml").read_bytes() == meta_before  # left alone
    assert sorted(p.name for p in bag.iterdir()) == sorted(
        ["metadata.yaml", *(f"hp_original_{k}.mcap" for k in range(CASES[case][3]))]
    )

    view = vbench_inprocess("view", str(bag), "--rrd", str(tmp_path / "v.rrd"))
    assert view.returncode == 0, view.stderr

    window = load_window(bag, None)
    chosen = default_topics(list(counts))
    assert len(window.data) == sum(counts[t] for t in chosen)


def test_a_damaged_rosbag2_default_bag_is_recovered_without_crcs(tmp_path) -> None:
    """CRC 0 chunks: a truncated file keeps its whole chunks and counts the rest as lost."""
    bag = tmp_path / "hp_original"
    counts = _write(bag, "none-nocrc")
    f = bag / "hp_original_0.mcap"
    data = f.read_bytes()
    f.write_bytes(data[: int(len(data) * 0.6)])
    rec = vbench_inprocess("bag", "recover", str(bag), "--json")
    assert rec.returncode == 0, rec.stderr
    res = json.loads(rec.stdout)
    assert res["truncated"] and sum(res["messages"].values()) > 0
    for topic, n in counts.items():
        assert res["messages"].get(topic, 0) + res["lost"].get(topic, 0) == n
    shutil.rmtree(tmp_path / "hp_original")
