"""The static map: a ``nav_msgs/OccupancyGrid`` topic or a map_server ``map.yaml`` + image."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import yaml
from numpy.typing import NDArray

from evlog.errors import RecordingError
from evlog.measurements import GridGeometry, StaticMap
from evlog.ros.occupancy_grid import occupancy_grid_map

if TYPE_CHECKING:
    from evlog.recording.reader import Recording
    from evlog.recording.roles import RoleAssignment

__all__ = [
    "load_map_yaml",
    "read_pgm",
    "recording_map",
]


def _pgm_tokens(data: bytes, count: int) -> tuple[list[int], int]:
    """The first ``count`` header integers of a PGM and the offset after them."""
    tokens: list[int] = []
    pos = 2
    while len(tokens) < count:
        while pos < len(data) and data[pos : pos + 1].isspace():
            pos += 1
        if data[pos : pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        start = pos
        while pos < len(data) and not data[pos : pos + 1].isspace():
            pos += 1
        tokens.append(int(data[start:pos]))
    return tokens, pos + 1


def read_pgm(path: Path) -> NDArray[np.uint16]:
    """A PGM image (P2 ASCII or P5 binary) as ``(height, width)`` values, top row first.

    Raises:
        RecordingError: not a readable PGM image.

    """
    try:
        data = path.read_bytes()
    except OSError as err:
        raise RecordingError(f"{path}: cannot read the map image ({err.strerror})") from err
    try:
        magic = data[:2]
        if magic not in {b"P2", b"P5"}:
            raise RecordingError(
                f"{path}: not a PGM image (magic {magic!r}); evlog reads map images in "
                "PGM only: convert others, e.g. `convert map.png map.pgm`"
            )
        (width, height, maxval), offset = _pgm_tokens(data, 3)
        if magic == b"P5":
            dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
            values = np.frombuffer(data, dtype=dtype, count=width * height, offset=offset)
        else:
            values = np.array(data[offset:].split()[: width * height], dtype=np.int64)
        return values.reshape(height, width).astype(np.uint16)
    except (ValueError, IndexError) as err:
        raise RecordingError(f"{path}: damaged PGM image: {err}") from err


def load_map_yaml(path: str | Path) -> StaticMap:
    """The static map of a map_server ``map.yaml`` and its PGM image.

    map_server's rules (``negate``, ``occupied_thresh``; ``mode`` trinary or scale) on a PGM
    image (P2 or P5), whose first row is the top of the map, so rows are flipped to run
    along +y (the OccupancyGrid convention: row = y, col = x). The grid is axis-aligned with
    its frame.

    Raises:
        RecordingError: a missing key, a rotated origin, an unreadable image.

    """
    path = Path(path)
    try:
        spec = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as err:
        raise RecordingError(f"{path}: not a readable map.yaml: {err}") from err
    if not isinstance(spec, dict):
        raise RecordingError(f"{path}: a map.yaml holds a mapping, got {spec!r}")
    missing = [key for key in ("image", "resolution", "origin") if key not in spec]
    if missing:
        raise RecordingError(f"{path}: map.yaml lacks {', '.join(missing)}")
    origin = spec["origin"]
    if not (
        isinstance(origin, list)
        and len(origin) == 3
        and all(_is_number(v) and math.isfinite(v) for v in origin)
    ):
        raise RecordingError(f"{path}: origin must be [x, y, yaw] numbers, got {origin!r}")
    if abs(float(origin[2])) > 1e-6:
        raise RecordingError(f"{path}: map origin is rotated by {origin[2]!r} rad; evlog needs 0")
    resolution, negate, threshold = (
        spec["resolution"],
        spec.get("negate", 0),
        spec.get("occupied_thresh", 0.65),
    )
    if not (_is_number(resolution) and math.isfinite(resolution) and resolution > 0):
        raise RecordingError(f"{path}: resolution must be a number > 0, got {resolution!r}")
    if negate not in {0, 1}:
        raise RecordingError(f"{path}: negate must be 0 or 1, got {negate!r}")
    if not (_is_number(threshold) and 0 <= threshold <= 1):
        raise RecordingError(f"{path}: occupied_thresh must be in [0, 1], got {threshold!r}")
    pixels = read_pgm(path.parent / str(spec["image"])).astype(np.float64)
    maxval = 65535.0 if pixels.max(initial=0) > 255 else 255.0
    occupancy = pixels / maxval if negate else (maxval - pixels) / maxval
    occupied = occupancy > float(threshold)
    rows, cols = occupied.shape
    geometry = GridGeometry(rows, cols, float(resolution), float(origin[0]), float(origin[1]))
    return StaticMap(geometry, occupied[::-1].copy())


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def recording_map(recording: Recording, roles: RoleAssignment) -> StaticMap | None:
    """The static map of the recording's map topic (its first message), or None.

    Raises:
        RecordingError: the map message is unusable.

    """
    if roles.map is None:
        return None
    first = recording.first_message(roles.map)
    if first is None:
        return None
    return occupancy_grid_map(first.message, f"{recording.path}: topic {roles.map!r}")
