"""The output's parameters: config sections ``output`` and ``timeline``.

Each field declares its config setting, range included (:func:`evlog.settings.setting`);
the records check their values when built and raise :class:`~evlog.errors.ConfigError`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Final, Literal

from evlog.errors import ConfigError
from evlog.settings import check_record, setting

__all__ = ["MOST_TRACKED", "Compression", "GridMasses", "OutputParams", "TimelineParams"]

MOST_TRACKED: Final = 10_000
"""The most cells (and points) a run tracks: each is a row of ``timeline.csv`` and an
entry of ``/evlog/timeline`` at every frame. More is refused before the config file
is parsed whole (250,000 cells took minutes of YAML parsing to no use)."""

Compression = Literal["zstd", "lz4", "none"]
GridMasses = Literal["float32", "uint16"]


@dataclass(frozen=True, slots=True)
class OutputParams:
    """What goes into the output MCAP and how it is packed."""

    every: int | Literal["auto"] = field(
        default="auto",
        metadata=setting(
            "output.every",
            "write every Nth frame's grids, and the last's (the filter sees all); auto: "
            "every frame's while grid cells x frame rate stay within 3 M a second",
            low=1,
            what="an integer",
        ),
    )
    """Write the grids of every Nth frame and of the last (the filter still runs on
    every frame, and every frame's perception is written); ``auto``: the smallest N
    that keeps the grid's cells times the depth stream's frame rate within
    :data:`~evlog.output.grid_every.CELLS_PER_SECOND` (:func:`~evlog.output.grid_every.
    grid_every`)."""
    compression: Compression = field(
        default="zstd", metadata=setting("output.compression", "MCAP chunk compression")
    )
    zstd_level: int = field(
        default=1,
        metadata=setting(
            "output.zstd_level",
            "zstd level of the chunks, 1 (fastest) to 22",
            low=1,
            high=22,
            what="an integer",
        ),
    )
    """zstd's level for ``compression: zstd``, 1 (fastest) to 22
    (:mod:`evlog.output.chunk_codec`; what each level costs: bench/README.md)."""
    chunk_size: int = field(
        default=256 * 1024,
        metadata=setting(
            "output.chunk_size", "MCAP chunk size in bytes", low=1024, high=1 << 30, unit="bytes"
        ),
    )
    """Target MCAP chunk size in bytes. Small enough that each grid is a chunk of its
    own (a reader of one topic then decompresses that topic only), and fast to write
    (bench/README.md)."""
    crc: bool = field(
        default=True,
        metadata=setting("output.crc", "CRC-32 of every chunk (costs ~15% of writing)"),
    )
    """Write each chunk's CRC-32, so that readers can detect damage (its cost:
    bench/README.md)."""
    perception: bool = field(
        default=True,
        metadata=setting("output.perception", "write /evlog/perception (replay needs it)"),
    )
    """Write ``/evlog/perception`` (``evlog replay`` re-runs the filter from it)."""
    occupancy: bool = field(
        default=True,
        metadata=setting("output.occupancy", "write /evlog/occupancy for RViz and Nav2"),
    )
    """Write ``/evlog/occupancy`` as ``nav_msgs/OccupancyGrid``."""
    grid_masses: GridMasses = field(
        default="float32",
        metadata=setting(
            "output.grid_masses",
            "/evlog/grid's masses: float32 (exact) or uint16 (lossy, mass = q / 65535)",
        ),
    )
    """The masses' type on ``/evlog/grid`` (:mod:`evlog.output.grid_layout`):
    ``float32``, exact; ``uint16``, opt-in and lossy, 20-byte cells instead of 36, each
    mass rounded to a multiple of 1/65535 (the eight of a cell still summing to 1),
    while ``/evlog/perception`` and the layers stay exact, so that replay re-runs the
    filter exactly."""

    windows: bool = field(
        default=True,
        metadata=setting(
            "output.windows",
            "each grid message covers the window of its cells that are not vacuous "
            "(false: the whole grid)",
        ),
    )
    """Write each ``/evlog/grid``, ``/evlog/occupancy`` and ``/evlog/perception`` as the
    bounding box of its cells that are not exactly vacuous (:mod:`evlog.output.windows`):
    the same grids to every reader that places a Grid by its own pose and size, for
    the bytes of the cells seen. ``false``: every message covers the whole grid."""

    def __post_init__(self) -> None:
        check_record(self, ConfigError)


@dataclass(frozen=True, slots=True)
class TimelineParams:
    """The cells whose masses are recorded at every frame (``/evlog/timeline``, CSV)."""

    cells: tuple[tuple[int, int], ...] = field(
        default=(),
        metadata=setting(
            "timeline.cells",
            "cells [[row, col], ...] to track every frame",
            low=0,
            what="a cell index",
            most=MOST_TRACKED,
        ),
    )
    """``(row, col)`` of grid cells (checked against the grid when it is known)."""
    points: tuple[tuple[float, float], ...] = field(
        default=(),
        metadata=setting(
            "timeline.points",
            "world points [[x, y], ...] to track",
            what="a finite number",
            most=MOST_TRACKED,
        ),
    )
    """World ``(x, y)`` points, each tracked in the cell that holds it."""

    def __post_init__(self) -> None:
        check_record(self, ConfigError)
