"""Run MCAPs copied record for record with mcap's public API, as another writer makes them.

For tests of runs that this evlog did not write: runs of older evlogs (a channel they
declared), of other writers (their own definition texts), or with a metadata record
that does not match the grids.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml
from mcap.reader import make_reader
from mcap.writer import Writer

__all__ = ["copy_run"]


def copy_run(
    run: Path,
    target: Path,
    *,
    schema_tail: bytes = b"",
    config: Callable[[dict[str, Any]], dict[str, Any]] | None = None,
    also: Callable[[Any], None] | None = None,
    version: str | None = None,
    drop_metadata: tuple[str, ...] = (),
) -> Path:
    """``run`` copied to ``target``: every schema, channel, metadata record and message.

    ``schema_tail`` is appended to every message definition (a comment: the types
    decode alike, but the texts are not this evlog's); ``config`` rewrites the
    effective config of the ``evlog`` metadata record (the grids stay the run's);
    ``also`` is called with mcap's writer once the run's channels are declared (to
    declare more); ``version`` replaces the evlog version the metadata names (a run of
    another evlog); ``drop_metadata``: keys left out of the ``evlog`` metadata record (a
    run of an evlog that did not write them). Returns ``target``.
    """
    with run.open("rb") as source, target.open("wb") as sink:
        reader = make_reader(source)
        summary = reader.get_summary()
        assert summary is not None
        header = reader.get_header()
        writer: Any = Writer(sink)  # mcap's finish() is untyped
        writer.start(profile=header.profile, library=header.library)
        schemas = {
            sid: writer.register_schema(s.name, s.encoding, s.data + schema_tail)
            for sid, s in summary.schemas.items()
        }
        channels = {
            cid: writer.register_channel(
                c.topic, c.message_encoding, schemas[c.schema_id], c.metadata
            )
            for cid, c in summary.channels.items()
        }
        if also is not None:
            also(writer)
        for record in reader.iter_metadata():
            data = dict(record.metadata)
            if config is not None and record.name == "evlog":
                data["config"] = yaml.safe_dump(config(yaml.safe_load(data["config"])))
            if version is not None and record.name == "evlog":
                data["version"] = version
            if record.name == "evlog":
                data = {k: v for k, v in data.items() if k not in drop_metadata}
            writer.add_metadata(record.name, data)
        for _, channel, message in reader.iter_messages(log_time_order=False):
            writer.add_message(
                channels[channel.id], message.log_time, message.data, message.publish_time,
                message.sequence,
            )  # fmt: skip
        writer.finish()
    return target
