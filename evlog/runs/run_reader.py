"""Reading a run MCAP back: its metadata, grid geometry and per-frame layers, in log order.

The inverse of :mod:`evlog.output.run_writer`, for ``replay``, ``export`` and ``check``.
"""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Collection, Generator, Iterator, Sequence
from dataclasses import dataclass, field
from functools import cache
from io import BufferedReader
from pathlib import Path
from typing import Any, Final

import numpy as np
import yaml
from mcap.exceptions import InvalidMagic, McapError
from mcap.reader import McapReader, make_reader
from numpy.typing import NDArray
from rosbags.interfaces.typing import Typesdict
from rosbags.serde import SerdeError
from rosbags.typesys import TypesysError
from rosbags.typesys.store import Typestore

from evlog.errors import RecordingError
from evlog.evidence import FILTER_SETS, PERCEPTION_SETS, PerceptionGrid
from evlog.measurements import GridGeometry, Pose2D, StaticMap
from evlog.output._pack import unpack_planes
from evlog.output.grid_every import EVERY_METADATA_KEY, GridEvery
from evlog.output.grid_layout import GridLayout, grid_layout, layout_of
from evlog.output.run_messages import PERCEPTION_CELL
from evlog.output.run_writer import METADATA_NAME, READINGS_METADATA_NAME, TOPICS
from evlog.output.scene import polygon_points, sensor_pose, static_map_of
from evlog.output.windows import (
    GRID_METADATA_KEY,
    VACUOUS_DECISION,
    VACUOUS_LABEL,
    VACUOUS_OCCUPANCY,
    Window,
)
from evlog.ros.digest import file_digest
from evlog.ros.message_types import RosMessage
from evlog.ros.typestore import (
    ros2_msgdef,
    ros2_typestore,
    types_from_definition,
    typestore_with,
)

__all__ = [
    "RunFrame",
    "RunInfo",
    "chunk_figures",
    "find_run_input",
    "read_run_info",
    "run_frames",
    "run_static_map",
]

_LAYERS: Final = {topic: layer for layer, topic in TOPICS.items()}

_SMALLEST_MCAP: Final = 8 + 9 + 29 + 8
"""Magic, the shortest header record, a footer record, magic: an MCAP file has more."""


@dataclass(frozen=True, slots=True)
class RunInfo:
    """What a run file says about itself."""

    path: Path
    version: str
    config: dict[str, Any]  # pyyaml's safe_load gives untyped data; read by key
    """The effective configuration of the run, as nested plain data (as its metadata
    record holds it, not checked: ``evlog replay`` checks it as a base config)."""
    inputs: list[dict[str, str]]
    """``[{"name", "sha256", "path", "absolute"}]`` of the recordings processed
    (runs made before evlog stored the paths hold the name and digest only)."""
    geometry: GridGeometry
    frame_id: str
    frames: int
    """Messages on ``/evlog/perception`` (every frame the filter saw)."""
    grids: int
    """Messages on ``/evlog/grid`` (frames written, ``output.every``)."""
    messages: dict[str, int] = field(default_factory=dict)
    """Topic -> messages in the run."""
    same_layouts: bool = False
    """Whether every message definition in the run is this evlog's own, so that its
    messages can be copied into a new run as they are (:attr:`RunFrame.perception_cdr`)."""
    roles: dict[str, Any] = field(default_factory=dict)
    """The run's ``roles`` metadata: each role's topic and how it was found, the world
    frame and why, the grid and its source (empty for runs made before it existed)."""
    every: GridEvery | None = None
    """The frames whose grid the run wrote, as it recorded them (its ``every``
    metadata); None for runs made before it existed (every ``output.every``-th)."""
    span_ns: tuple[int, int] | None = None
    """The log times of the run's first and last message (its summary's)."""
    readings: dict[str, Any] = field(default_factory=dict)
    """What the run's readings showed (the ``evlog.readings`` record, parsed from
    JSON by key): ``depth``, per depth topic, the no-return readings and the dropouts
    ``video.inf_is`` found; ``clouds``, per cloud topic, its level frame and bins.
    Empty for runs made before the record existed."""

    @property
    def grid_every(self) -> int:
        """Every how many frames the run wrote a grid (and the last frame's: :attr:`every`)."""
        if self.every is not None:
            return self.every.every
        output = self.config.get("output")
        setting = output.get("every") if isinstance(output, dict) else None
        return setting if isinstance(setting, int) and setting >= 1 else 1

    def wrote_grid(self, index: int) -> bool:
        """Whether the run wrote frame ``index``'s grid.

        Every :attr:`grid_every`-th, and the last in runs that record :attr:`every`.
        """
        last = self.every is not None and index == self.frames - 1
        return index % self.grid_every == 0 or last

    @property
    def rate_hz(self) -> float | None:
        """The run's frames per second: as its ``every`` record says, else its span's."""
        if self.every is not None and self.every.rate_hz:
            return self.every.rate_hz
        if self.span_ns is None or self.frames < 2 or self.span_ns[1] <= self.span_ns[0]:
            return None
        return (self.frames - 1) / ((self.span_ns[1] - self.span_ns[0]) * 1e-9)

    @property
    def grid(self) -> GridLayout:
        """How the run's ``/evlog/grid`` holds its masses: its ``output.grid_masses``.

        float32 for runs made before the setting existed. :func:`run_frames` decodes
        each grid by its own fields; this says, for comparisons, how exact the masses
        it gives are.
        """
        output = self.config.get("output")
        masses = output.get("grid_masses") if isinstance(output, dict) else None
        return grid_layout("uint16" if masses == "uint16" else "float32")


@dataclass(frozen=True, slots=True)
class RunFrame:
    """One frame of a run: what was written at its stamp."""

    stamp_ns: int
    perception: PerceptionGrid | None
    masses: NDArray[np.float32] | None
    """``(8, rows, cols)`` planes in FILTER_SETS order, or None (not written)."""
    label: NDArray[np.uint8] | None
    decision: NDArray[np.uint8] | None
    occupancy: NDArray[np.int8] | None
    timeline: RosMessage | None
    """The decoded ``evlog_msgs/msg/Timeline`` of the frame, if any."""
    stats: RosMessage | None
    """The decoded ``evlog_msgs/msg/FrameStats`` of the frame, if any."""
    sensor: Pose2D | None = None
    """The depth sensor's pose in the grid's frame (``/evlog/robot``), if written."""
    field_of_view: NDArray[np.float64] | None = None
    """``(k, 2)`` corners of the depth sensor's field of view in metres, if written."""
    perception_cdr: bytes | None = None
    """The ``/evlog/perception`` message as stored (CDR), when :attr:`perception` is."""


def _open(path: Path) -> BufferedReader:
    try:
        return path.open("rb")
    except OSError as err:
        raise RecordingError(f"{path}: cannot open the run ({err.strerror})") from err


def chunk_figures(path: Path) -> str:
    """``14 chunks (zstd), 265.6 KiB of messages in 52.4 KiB (19.7 %), 157 messages``.

    From the summary section of the MCAP at ``path``, for ``-v``: how the run's
    messages were chunked and how well they compressed.
    """
    with _open(path) as stream:
        try:
            summary = make_reader(stream).get_summary()
        except McapError as err:
            raise RecordingError(f"{path}: cannot read the run's summary ({err})") from err
    if summary is None:
        return "no summary section"
    chunks = summary.chunk_indexes
    packed = sum(c.compressed_size for c in chunks)
    raw = sum(c.uncompressed_size for c in chunks)
    kinds = ", ".join(sorted({c.compression or "none" for c in chunks})) or "none"
    share = f" ({100 * packed / raw:.1f} %)" if raw else ""
    messages = summary.statistics.message_count if summary.statistics else "?"
    return (
        f"{len(chunks)} chunks ({kinds}), {_kib(raw)} of messages in {_kib(packed)}{share}, "
        f"{messages} messages"
    )


def _kib(size: int) -> str:
    return f"{size / 1024:.1f} KiB" if size < 1 << 20 else f"{size / (1 << 20):.1f} MiB"


def _roles(text: str | None) -> dict[str, Any]:
    """The ``roles`` metadata record as a mapping; empty when absent or unreadable."""
    try:
        parsed = json.loads(text) if text else {}
    except ValueError:
        return {}
    return parsed if isinstance(parsed, dict) else {}


def read_run_info(path: Path) -> RunInfo:
    """The metadata, geometry and message counts of the run MCAP at ``path``."""
    with _open(path) as stream:
        try:
            reader = make_reader(stream)
            metadata = {m.name: m.metadata for m in reader.iter_metadata()}
            summary = reader.get_summary()
        except InvalidMagic as err:
            raise RecordingError(
                f"{path}: not an evlog run: not an MCAP file at all (a run is the .mcap file "
                "that evlog process writes)"
            ) from err
        except (McapError, ValueError, OSError, struct.error) as err:
            size = path.stat().st_size
            why = str(err) or type(err).__name__
            if size < _SMALLEST_MCAP:
                why = f"it has {size} bytes, too few for an MCAP file with a summary"
            raise RecordingError(f"{path}: not a readable MCAP file ({why})") from err
        if METADATA_NAME not in metadata or summary is None or summary.statistics is None:
            raise RecordingError(
                f"{path}: not an evlog run (no {METADATA_NAME!r} metadata record); "
                "make one with evlog process"
            )
        counts = {
            summary.channels[cid].topic: n
            for cid, n in summary.statistics.channel_message_counts.items()
        }
        same_layouts = all(
            schema.encoding == "ros2msg" and bytes(schema.data) == _own_definition(schema.name)
            for schema in summary.schemas.values()
        )
        record = metadata[METADATA_NAME]
        whole = _grid_record(record.get(GRID_METADATA_KEY))
        first = None
        if whole is None:  # runs written before the metadata held the grid: its first message
            first = next(_decoded(path, [TOPICS["perception"], TOPICS["grid"]]), None)
    if whole is None and first is None:
        raise RecordingError(f"{path}: the run holds no grid")
    if whole is not None:
        geometry, frame_id = whole
    else:
        assert first is not None
        grid = first[2]
        rows = len(grid.data) // (grid.cell_stride * grid.column_count)
        geometry = GridGeometry(
            rows,
            int(grid.column_count),
            float(grid.cell_size.x),
            float(grid.pose.position.x),
            float(grid.pose.position.y),
        )
        frame_id = str(grid.frame_id)
    return RunInfo(
        path=path,
        version=record.get("version", "?"),
        config=yaml.safe_load(record.get("config", "{}")) or {},
        inputs=json.loads(record.get("inputs", "[]")),
        roles=_roles(record.get("roles")),
        every=GridEvery.from_record(record.get(EVERY_METADATA_KEY, "")),
        span_ns=(summary.statistics.message_start_time, summary.statistics.message_end_time),
        geometry=geometry,
        frame_id=frame_id,
        frames=counts.get(TOPICS["perception"], 0),
        grids=counts.get(TOPICS["grid"], 0),
        messages=counts,
        same_layouts=same_layouts,
        readings={
            key: json.loads(value)
            for key, value in metadata.get(READINGS_METADATA_NAME, {}).items()
        },
    )


def _grid_record(text: str | None) -> tuple[GridGeometry, str] | None:
    """The run's full grid and frame from its ``grid`` metadata; None when absent."""
    if not text:
        return None
    try:
        grid = json.loads(text)
        origin_x, origin_y = (float(v) for v in grid["origin"])
        geometry = GridGeometry(
            int(grid["rows"]), int(grid["cols"]), float(grid["resolution"]), origin_x, origin_y
        )
        return geometry, str(grid["frame_id"])
    except (ValueError, KeyError, TypeError) as err:
        key = GRID_METADATA_KEY
        raise RecordingError(f"the run's {key!r} metadata is not a grid ({err})") from err


@cache
def _own_definition(typename: str) -> bytes | None:
    """The ``ros2msg`` definition evlog writes for ``typename``; None for a type it lacks."""
    try:
        return ros2_msgdef(typename).encode()
    except RecordingError:
        return None


def _run_typestore(reader: McapReader, path: Path) -> Typestore:
    """The type store to decode a run with: the definitions it embeds, then evlog's.

    A run written by another evlog version decodes with its own layouts.
    """
    summary = reader.get_summary()
    schemas = tuple(
        sorted(
            (schema.name, bytes(schema.data))
            for schema in (summary.schemas.values() if summary is not None else ())
            if schema.encoding == "ros2msg"
        )
    )
    try:
        return _typestore_of(schemas)
    except (TypesysError, UnicodeDecodeError) as err:
        raise RecordingError(f"{path}: the run's message definitions do not parse: {err}") from err


@cache
def _typestore_of(schemas: tuple[tuple[str, bytes], ...]) -> Typestore:
    definitions: Typesdict = {}
    for name, data in schemas:
        definitions.update(types_from_definition(data.decode(), name))
    return typestore_with(ros2_typestore(), definitions) if definitions else ros2_typestore()


def _decoded(
    path: Path, topics: list[str], start_ns: int | None = None, end_ns: int | None = None
) -> Iterator[tuple[str, int, RosMessage, bytes]]:
    """``(topic, log time, decoded message, CDR bytes)`` of ``topics``, in log order.

    ``start_ns <= log time < end_ns`` only, when given: the file's chunk index finds
    their chunks, the others are not read.
    """
    with _open(path) as stream:
        reader = make_reader(stream)
        try:
            typestore = _run_typestore(reader, path)
            for schema, channel, message in reader.iter_messages(
                topics=topics, starting_at=start_ns, ending_before=end_ns
            ):
                typename = schema.name if schema is not None else ""
                yield (
                    channel.topic,
                    message.log_time,
                    typestore.deserialize_cdr(message.data, typename),
                    message.data,
                )
        except (McapError, ValueError, SerdeError) as err:
            raise RecordingError(f"{path}: damaged run file ({err})") from err


def _cells(grid: RosMessage, dtype: np.dtype[np.void], geometry: GridGeometry) -> Window:
    """Where the Grid message ``grid`` of ``dtype`` cells lies in the run's grid.

    A window of it (:mod:`evlog.output.windows`): its origin is a cell's corner of the
    run's grid, its size what its ``column_count`` and its data say; a full-size grid
    (every run written before windows) is the whole.
    """
    size = len(grid.data)
    cols = int(grid.column_count)
    if grid.cell_stride != dtype.itemsize or cols < 1 or size % (dtype.itemsize * cols):
        raise RecordingError(
            f"a grid of {grid.cell_stride}-byte cells, {cols} to a row and {size} bytes, "
            f"does not match evlog's layout ({dtype.itemsize} bytes a cell)"
        )
    rows = size // (dtype.itemsize * cols)
    res = geometry.resolution
    col = round((float(grid.pose.position.x) - geometry.origin_x) / res)
    row = round((float(grid.pose.position.y) - geometry.origin_y) / res)
    if not (row >= 0 and row + rows <= geometry.rows and col >= 0 and col + cols <= geometry.cols):
        raise RecordingError(
            f"a grid of {rows} x {cols} cells at row {row}, column {col} does not lie "
            f"within the run's {geometry.rows} x {geometry.cols} grid"
        )
    return Window(row, col, rows, cols)


def _perception_of(message: RosMessage, geometry: GridGeometry) -> PerceptionGrid:
    """A ``/evlog/perception`` message as the run's whole grid: its window pasted in.

    The cells outside the message's window are vacuous, m(Omega) = 1.
    """
    window = _cells(message, PERCEPTION_CELL, geometry)
    planes = np.empty((len(PERCEPTION_SETS), *geometry.shape), np.float32)
    data = np.asarray(message.data, dtype=np.uint8)
    floats = data.view(np.float32).reshape(window.cells, len(PERCEPTION_SETS))
    if window == Window.whole(geometry):  # every run written before windows
        unpack_planes(floats, planes.reshape(len(PERCEPTION_SETS), -1))
        return PerceptionGrid(planes)
    planes[:-1] = 0.0
    planes[-1] = 1.0
    rows, cols = _spans(window)
    planes[:, rows, cols] = floats.T.reshape(len(PERCEPTION_SETS), window.rows, window.cols)
    return PerceptionGrid(planes)


def _estimate_of(
    message: RosMessage, geometry: GridGeometry
) -> tuple[NDArray[np.float32], NDArray[np.uint8], NDArray[np.uint8], NDArray[np.int8]]:
    """A ``/evlog/grid`` message as the run's whole grid: masses and readings.

    float32 or uint16 masses (``output.grid_masses``), as the Grid's fields say; the
    cells outside the message's window are vacuous: m(Theta) = 1, label Theta,
    decision unknown, occupancy -1.
    """
    layout = layout_of(message.fields)
    window = _cells(message, layout.cell, geometry)
    data = np.asarray(message.data, dtype=np.uint8)
    shape = geometry.shape
    masses = np.empty((len(FILTER_SETS), *shape), np.float32)
    label = np.empty(shape, np.uint8)
    decision = np.empty(shape, np.uint8)
    occupancy = np.empty(shape, np.int8)
    if window == Window.whole(geometry):  # every run written before windows
        layout.unpack(
            data,
            masses.reshape(len(FILTER_SETS), -1),
            label.reshape(-1),
            decision.reshape(-1),
            occupancy.reshape(-1),
        )
        return masses, label, decision, occupancy
    masses[:-1] = 0.0
    masses[-1] = 1.0
    label[...] = VACUOUS_LABEL
    decision[...] = VACUOUS_DECISION
    occupancy[...] = VACUOUS_OCCUPANCY
    part = _window_arrays(layout, data, window)
    rows, cols = _spans(window)
    masses[:, rows, cols], label[rows, cols], decision[rows, cols] = part[:3]
    occupancy[rows, cols] = part[3]
    return masses, label, decision, occupancy


def run_frames(
    info: RunInfo,
    skip: Collection[str] = (),
    start_ns: int | None = None,
    end_ns: int | None = None,
) -> Generator[RunFrame, None, None]:
    """The frames of the run ``info`` describes, in stamp order.

    ``skip``: layers not to read (``"perception"``, ``"timeline"``, ...), left None
    in the frames: reading a run is mostly decompressing and decoding its grids.
    ``start_ns``, ``end_ns``: only the frames stamped in ``[start_ns, end_ns)``, found
    through the file's index (:func:`_decoded`).
    """
    geometry = info.geometry
    pending: dict[str, RosMessage] = {}
    current: int | None = None

    def frame() -> RunFrame:
        perception = masses = label = decision = occupancy = None
        perception_cdr = None
        if "perception" in pending:
            perception = _perception_of(pending["perception"], geometry)
            perception_cdr = raw.get("perception")
        if "grid" in pending:
            masses, label, decision, occupancy = _estimate_of(pending["grid"], geometry)
        return RunFrame(
            stamp_ns=current or 0,
            perception=perception,
            masses=masses,
            label=label,
            decision=decision,
            occupancy=occupancy,
            timeline=pending.get("timeline"),
            stats=pending.get("frame_stats"),
            sensor=sensor_pose(pending["robot"]) if "robot" in pending else None,
            field_of_view=polygon_points(pending["field_of_view"])
            if "field_of_view" in pending
            else None,
            perception_cdr=perception_cdr,
        )

    layers = ("perception", "grid", "timeline", "frame_stats", "robot", "field_of_view")
    topics = [TOPICS[layer] for layer in layers if layer not in skip]
    raw: dict[str, bytes] = {}
    for topic, stamp, message, data in _decoded(info.path, topics, start_ns, end_ns):
        layer = _LAYERS[topic]
        # a new stamp, or a layer seen twice at one stamp (duplicated frames), opens a frame
        if current is not None and (stamp != current or layer in pending):
            yield frame()
            pending, raw = {}, {}
        current = stamp
        pending[layer] = message
        if layer == "perception":
            raw[layer] = data
    if pending:
        yield frame()


def _spans(window: Window) -> tuple[slice, slice]:
    """The window's rows and columns in the run's grid."""
    return (
        slice(window.row, window.row + window.rows),
        slice(window.col, window.col + window.cols),
    )


def _window_arrays(
    layout: GridLayout, data: NDArray[np.uint8], window: Window
) -> tuple[NDArray[np.float32], NDArray[np.uint8], NDArray[np.uint8], NDArray[np.int8]]:
    """A Grid window's masses ``(8, rows, cols)`` and label, decision, occupancy."""
    n = window.cells
    masses = np.empty((len(FILTER_SETS), n), np.float32)
    label, decision = np.empty(n, np.uint8), np.empty(n, np.uint8)
    occupancy = np.empty(n, np.int8)
    layout.unpack(data, masses, label, decision, occupancy)
    shape = (window.rows, window.cols)
    return (
        masses.reshape(len(FILTER_SETS), *shape),
        label.reshape(shape),
        decision.reshape(shape),
        occupancy.reshape(shape),
    )


def run_static_map(info: RunInfo) -> StaticMap | None:
    """The static map the run stored (``/evlog/map``), or None when it has none."""
    for _, _, message, _ in _decoded(info.path, [TOPICS["map"]]):
        return static_map_of(message, f"{info.path}: {TOPICS['map']}")
    return None


def _modified(path: Path, name: str) -> str:
    """What to add when a recording that is not the run's input has the input's name."""
    if path.name != name:
        return ""
    return f"; {path} has the input's name: it was modified since the run was made from it"


def find_run_input(
    info: RunInfo,
    given: Path | None = None,
    also: Sequence[Path | None] = (),
    *,
    needed_for: str,
    option: str,
) -> tuple[Path, list[str]]:
    """The recording the run was made from, its SHA-256 checked against the metadata.

    ``given`` (the user's path) must be that recording. Without it, ``also``, then the
    input's path as the run's metadata gives it (relative to the current folder),
    its absolute path, and the file beside the run with the input's name are tried
    (runs made before the paths were stored name the file only). Returns the path
    and notes on candidates that were another recording. ``needed_for`` and
    ``option`` (the command-line option that names the recording) go into the error
    message.
    """
    if len(info.inputs) != 1:
        raise RecordingError(f"{info.path}: the run names {len(info.inputs)} inputs, not one")
    expected = info.inputs[0]
    wanted = f"{expected['name']!r} (SHA-256 {expected['sha256'][:12]}...)"
    if given is not None:
        digest = file_digest(given)
        if digest != expected["sha256"]:
            raise RecordingError(
                f"{given}: SHA-256 {digest[:12]}... is not that of the run's input {wanted}: "
                f"not the recording of {info.path}{_modified(given, expected['name'])}"
            )
        return given, []
    notes: list[str] = []
    stored = [Path(expected[key]) for key in ("path", "absolute") if expected.get(key)]
    candidates = (*also, *stored, info.path.parent / expected["name"])
    tried: list[Path] = []
    for candidate in candidates:  # each file once, in order
        if candidate is not None and all(
            os.path.abspath(candidate) != os.path.abspath(p) for p in tried
        ):
            tried.append(candidate)
    others: list[str] = []
    missing: list[str] = []
    for path in tried:
        if not path.is_file():
            missing.append(str(path))
            continue
        digest = file_digest(path)
        if digest == expected["sha256"]:
            return path, notes
        notes.append(f"{path}: another recording than the run's input (SHA-256 differs)")
        others.append(f"{path} (SHA-256 {digest[:12]}...{_modified(path, expected['name'])})")
    if others:  # found, but not the run's: name both
        absent = f"; not found at {', '.join(missing)}" if missing else ""
        raise RecordingError(
            f"{info.path} was made from another recording: {wanted}, not "
            f"{' nor '.join(others)}{absent}; {needed_for} need the run's own recording: "
            f"give it with {option}"
        )
    raise RecordingError(
        f"{info.path}: {needed_for} need the run's recording {wanted}, not found at "
        f"{', '.join(missing)}; give it with {option}"
    )
