"""A bag folder as rosbag2 lays it out: ``metadata.yaml`` and its MCAP files (``<name>_0.mcap``,
``_1`` ...), found as rosbag2 finds them. No rclpy."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from vbench_bag.errors import RecordingError


def mcap_name(folder: Path) -> Path:
    """The MCAP file a new bag gets: ``<folder>/<folder name>_0.mcap``."""
    return folder / f"{folder.name}_0.mcap"


def bag_files(folder: Path) -> list[Path]:
    """A bag folder's MCAP files, as rosbag2 finds them: ``metadata.yaml``'s
    ``relative_file_paths``; a folder without ``metadata.yaml`` (a recorder that died) holds
    exactly one ``*.mcap``."""
    meta = folder / "metadata.yaml"
    if meta.exists():
        try:
            info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
            rel = [str(p) for p in info["relative_file_paths"]]
        except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
            raise RecordingError(f"'{meta}' does not parse as rosbag2 metadata ({exc})") from None
        files = [folder / r for r in rel]
        missing = [f for f in files if not f.exists()]
        if missing:
            raise RecordingError(f"'{missing[0]}' listed in '{meta}' does not exist")
        if not files:
            raise RecordingError(f"'{meta}' lists no file")
        return files
    files = sorted(folder.glob("*.mcap"))
    if not files:
        raise RecordingError(f"'{folder}' holds no .mcap file")
    if len(files) > 1:
        raise RecordingError(f"'{folder}' holds {len(files)} .mcap files and no metadata.yaml")
    return files


def mcap_file(path: Path) -> Path:
    """The MCAP file of a bag folder (see :func:`bag_files`; one-file bags only), or the file
    itself."""
    if path.is_dir():
        files = bag_files(path)
        if len(files) > 1:
            raise RecordingError(f"'{path}' is split into {len(files)} files: not supported")
        return files[0]
    if not path.exists():
        raise RecordingError(f"bag '{path}' not found")
    return path


META = "metadata.yaml"


@dataclass
class BagFiles:
    """A bag folder's MCAP files and what its ``metadata.yaml`` says (``info`` None when it
    is missing or does not parse; ``meta_state`` says which)."""

    folder: Path
    files: list[Path]
    meta_state: str  # "ok", "missing" or "unparseable"
    info: dict[str, Any] | None = None

    def claimed(self) -> dict[str, int]:
        """Messages per topic that ``metadata.yaml`` says the bag holds."""
        out: dict[str, int] = {}
        for t in (self.info or {}).get("topics_with_message_count") or []:
            with contextlib.suppress(KeyError, TypeError, ValueError):
                out[str(t["topic_metadata"]["name"])] = int(t["message_count"])
        return out

    def custom_data(self) -> dict[str, str]:
        """``metadata.yaml``'s custom data (the run info a vbench bag carries there too)."""
        cd = (self.info or {}).get("custom_data") or {}
        return {str(k): str(v) for k, v in cd.items()} if isinstance(cd, dict) else {}


def locate(bag: Path) -> BagFiles:
    """The MCAP files of a bag folder (or a single ``.mcap``) and its ``metadata.yaml``.

    Raises:
        RecordingError: not found, or no MCAP file.
    """
    if not bag.exists():
        raise RecordingError(f"bag '{bag}' not found")
    if bag.is_file():
        return BagFiles(bag.parent, [bag], "ok" if (bag.parent / META).exists() else "missing")
    meta = bag / META
    info: dict[str, Any] | None = None
    state = "missing"
    if meta.exists():
        try:
            info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
            rel = [str(p) for p in info["relative_file_paths"]]
            state = "ok"
        except (OSError, yaml.YAMLError, KeyError, TypeError):
            state, info, rel = "unparseable", None, []
        if state == "ok":
            files = [bag / r for r in rel]
            missing = [f for f in files if not f.exists()]
            if missing:
                raise RecordingError(f"'{missing[0]}' listed in '{meta}' does not exist")
            if files:
                return BagFiles(bag, files, state, info)
    files = sorted(bag.glob("*.mcap"), key=_split_index)
    if not files:
        raise RecordingError(f"'{bag}' holds no .mcap file")
    return BagFiles(bag, files, state, info)


def _split_index(p: Path) -> tuple[int, str]:
    """rosbag2's split files ``<name>_<k>.mcap`` in the order of k."""
    stem = p.stem.rsplit("_", 1)
    return (int(stem[1]), p.name) if len(stem) == 2 and stem[1].isdigit() else (1 << 30, p.name)
