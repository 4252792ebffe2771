"""A bag's event log (``contract.EVENTS``) read back as :class:`vbench_core.events.Event` s.

Pure Python (mcap and :func:`vbench_bag.cdr.decode_log`; no rclpy). Only the chunks that hold
the event channel are decompressed (the summary's chunk indexes say which), so reading the
log of a long recording costs little beside its streams. A bag recorded before the event log
existed has no such channel: its log is empty.
"""

from __future__ import annotations

from pathlib import Path

from vbench_bag import cdr
from vbench_bag.errors import BagReadError
from vbench_bag.reader import mcap_paths
from vbench_core import contract
from vbench_core.events import Event

TOPIC = contract.EVENTS.name


def read_events(path: str | Path) -> list[Event]:
    """Every event of a bag (folder or ``.mcap``; every file of a split bag), in stamp order
    (stable: equal stamps keep their log-time order).

    Args:
        path: the bag folder or file.

    Returns:
        The events: stamp (ns, the message's own), level, who (the Log's ``name``) and what
        (its ``msg``); empty when the bag has no event channel.

    Raises:
        BagReadError: not found, not MCAP, damaged (suggesting ``vbench bag recover``), an
            event channel of another type, or an event that does not decode.
    """
    from mcap.reader import make_reader

    events: list[tuple[int, int, Event]] = []  # (log time, file order, event)
    for f in mcap_paths(Path(path)):
        try:
            with open(f, "rb") as fh:
                for schema, channel, msg in make_reader(fh).iter_messages(
                    topics=[TOPIC], log_time_order=False
                ):
                    if schema is None or schema.name != contract.EVENTS.msg_type:
                        kind = schema.name if schema is not None else "no schema"
                        raise BagReadError(
                            f"'{f}': channel {channel.topic} is {kind}, not "
                            f"{contract.EVENTS.msg_type}"
                        )
                    log = cdr.decode_log(msg.data)
                    event = Event(log.stamp_ns, log.level, log.name, log.msg)
                    events.append((msg.log_time, len(events), event))
        except cdr.CdrError as exc:
            raise BagReadError(f"'{f}': an event on {TOPIC} does not decode ({exc})") from None
        except BagReadError:
            raise
        except Exception as exc:  # any decode error (McapError, zstd, struct, EOF): damage
            raise BagReadError(
                f"'{f}' is corrupted or truncated ({type(exc).__name__}); run 'vbench bag recover'"
            ) from None
    events.sort(key=lambda e: e[:2])
    return sorted((e for *_, e in events), key=lambda e: e.stamp_ns)
