"""Bags as a user names them: a bag folder, one ``.mcap`` file, or a campaign folder that
stands for its bags, in the order its ``campaign.json`` ran them."""

from __future__ import annotations

import json
from pathlib import Path

from vbench_bag.errors import BagReadError


def expand(paths: list[Path]) -> list[Path]:
    """Bags as given; a folder of bag folders (a campaign) stands for its bags, in the order
    its ``campaign.json`` ran them (the campaign's suspension order: Table 9's air spring,
    original, optimised), then any other bag in it by name."""
    out: list[Path] = []
    for p in paths:
        subs = (
            sorted(d for d in p.iterdir() if (d / "metadata.yaml").exists())
            if (p.is_dir() and not any(p.glob("*.mcap")))
            else []
        )
        out.extend(_campaign_order(p, subs) if subs else [p])
    return out


def _campaign_order(folder: Path, bags: list[Path]) -> list[Path]:
    """``bags`` (sorted) in the run order of ``folder/campaign.json``, if there is one."""
    f = folder / "campaign.json"
    if not f.exists():
        return bags
    try:
        ran = [Path(str(r["bag"])).name for r in json.loads(f.read_text())["runs"]]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise BagReadError(f"'{f}' is not a campaign record: {exc}") from None
    rank = {name: i for i, name in enumerate(ran)}
    return sorted(bags, key=lambda b: (rank.get(b.name, len(rank)), b.name))
