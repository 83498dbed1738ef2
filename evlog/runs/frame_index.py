"""The stamps of a run's frames, from the MCAP file's message indexes alone."""

from __future__ import annotations

from collections import Counter
from collections.abc import Collection
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import MessageIndex
from mcap.stream_reader import StreamReader

__all__ = ["frame_stamps"]


def frame_stamps(path: Path, topics: Collection[str]) -> list[int] | None:
    """The log time of each frame of the run at ``path``, in order; None without an index.

    ``topics``: the run's per-frame topics (any message on one of them is part of a
    frame). None when the file has no summary, no chunk index or no message indexes
    (a run written without them, or damaged): read it through then.

    A run MCAP keeps, after each chunk, a message index per channel (the log time and offset
    of each message): reading those records, and not the chunks, gives every frame's log
    time without decompressing a grid, so that an export of frame 550 reads the chunks of
    frame 550 only. A layer written twice at one stamp (duplicated frames) makes two frames,
    as when reading the run through.
    """
    try:
        with path.open("rb") as stream:
            reader = make_reader(stream)
            summary = reader.get_summary()
            if summary is None or not summary.chunk_indexes:
                return None
            wanted = {cid for cid, channel in summary.channels.items() if channel.topic in topics}
            per_channel: dict[int, Counter[int]] = {cid: Counter() for cid in wanted}
            for chunk in summary.chunk_indexes:
                offsets = {c: o for c, o in chunk.message_index_offsets.items() if c in wanted}
                if not offsets and chunk.message_index_length == 0:
                    return None  # written without message indexes
                for channel_id, offset in offsets.items():
                    stream.seek(offset)
                    record = next(iter(StreamReader(stream, skip_magic=True).records), None)
                    if not isinstance(record, MessageIndex) or record.channel_id != channel_id:
                        return None
                    per_channel[channel_id].update(time for time, _ in record.records)
    except (McapError, OSError, ValueError, EOFError):
        return None
    frames: Counter[int] = Counter()
    for counts in per_channel.values():
        for time, count in counts.items():
            frames[time] = max(frames[time], count)
    return sorted(frames.elements())
