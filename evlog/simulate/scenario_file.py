"""Reading a scenario YAML file into a checked :class:`~evlog.simulate.scenario.Scenario`.

The file's layout, every key with its unit and default: sample_data/README.md.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Final, Literal, cast

from evlog.errors import ConfigError
from evlog.measurements import GridGeometry
from evlog.settings import ValueType, problem
from evlog.simulate.fields import Fields
from evlog.simulate.scenario import (
    AgentSpec,
    DepthCameraSpec,
    DepthSpec,
    DetectorSpec,
    GroundTruthSpec,
    Interval,
    LaserSpec,
    MapSpec,
    Mount,
    PointCloudSpec,
    Pose2DKey,
    Rect,
    RobotSpec,
    Scenario,
    SoundSpec,
    TimingSpec,
    Waypoint,
)
from evlog.yaml_file import load_yaml_file

__all__ = ["load_scenario", "parse_scenario"]

_CELL: Final = ValueType("tuple", item=ValueType("integer"), length=2)

_DEFAULT_START = 1_700_000_000.0
"""Frame 0's time when the file gives none: 2023-11-14T22:13:20Z."""


def load_scenario(path: Path | str, *, seed: int | None = None) -> Scenario:
    """The scenario in the YAML file at ``path``; ``seed`` overrides the file's."""
    path = Path(path)
    document = load_yaml_file(path, "scenario")
    try:
        return parse_scenario(document, seed=seed, default_name=path.stem)
    except ConfigError as err:
        raise ConfigError(f"{path}: {err}") from err


def parse_scenario(
    document: object, *, seed: int | None = None, default_name: str = "scenario"
) -> Scenario:
    """The scenario held by a parsed YAML document (a mapping)."""
    root = Fields(document, "")
    name = root.text("name", default_name)
    description = str(root.raw("description", ""))
    file_seed = root.integer("seed", 0, low=0, high=2**63 - 1)
    timing = _timing(root.section("time", required=True))
    map_spec = _map(root.section("map", required=True))
    robot = _robot(root.section("robot", required=True))
    agents = tuple(_agent(item, "human") for item in root.sections("humans")) + tuple(
        _agent(item, "object") for item in root.sections("objects")
    )
    names = [agent.name for agent in agents]
    for agent_name in names:
        if names.count(agent_name) > 1:
            raise ConfigError(f"agent names must be unique, {agent_name!r} is used twice")
    sensors = root.section("sensors", required=True)
    depth = _depth(sensors.section("depth", required=True))
    detector = _detector(sensors.section("detector"), depth) if sensors.has("detector") else None
    sensors.raw("detector", None)
    sound = _sound(sensors.section("sound")) if sensors.has("sound") else None
    sensors.raw("sound", None)
    sensors.finish()
    ground_truth = _ground_truth(root.section("ground_truth"))
    root.finish()
    if seed is not None and not 0 <= seed < 2**63:
        raise ConfigError(f"the seed must be in [0, 2**63), got {seed!r}")
    return Scenario(
        name=name,
        description=description,
        seed=file_seed if seed is None else seed,
        timing=timing,
        map=map_spec,
        robot=robot,
        agents=agents,
        depth=depth,
        detector=detector,
        sound=sound,
        ground_truth=ground_truth,
    )


def _timing(fields: Fields) -> TimingSpec:
    rate = fields.number("rate", low=0.0, high=1000.0, open_low=True)
    frames = fields.integer("frames", low=1, high=1_000_000)
    start = fields.number("start", _DEFAULT_START, low=1.0, high=4e9)
    jitter = fields.number("stamp_jitter", 0.0, low=0.0, high=0.25 / rate)
    fields.finish()
    return TimingSpec(rate, frames, round(start * 1e9), jitter)


def _map(fields: Fields) -> MapSpec:
    rows = fields.integer("rows", low=1, high=20_000)
    cols = fields.integer("cols", low=1, high=20_000)
    resolution = fields.number("resolution", low=0.0, high=100.0, open_low=True)
    origin_x, origin_y = fields.numbers("origin", 2, [0.0, 0.0])
    geometry = GridGeometry(rows, cols, resolution, origin_x, origin_y)
    obstacles: list[Rect] = []
    for item in fields.sections("obstacles"):
        obstacles.extend(_obstacle(item, geometry))
    spec = MapSpec(
        geometry=geometry,
        frame_id=fields.text("frame", "map"),
        topic=fields.text("topic", "/map"),
        obstacles=tuple(obstacles),
    )
    fields.finish()
    return spec


def _obstacle(fields: Fields, geometry: GridGeometry) -> list[Rect]:
    if fields.has("rect") == fields.has("cells"):
        raise ConfigError(f"{fields.key('')[:-1]} needs exactly one of 'rect' or 'cells'")
    if fields.has("rect"):
        x0, y0, x1, y1 = fields.numbers("rect", 4)
        if x1 <= x0 or y1 <= y0:
            raise ConfigError(
                f"{fields.key('rect')} must be [x_min, y_min, x_max, y_max] with "
                f"x_min < x_max and y_min < y_max, got {[x0, y0, x1, y1]!r}"
            )
        fields.raw("cells", None)
        fields.finish()
        return [Rect(x0, y0, x1, y1)]
    cells = fields.raw("cells")
    fields.raw("rect", None)
    fields.finish()
    if not isinstance(cells, list) or not cells:
        raise ConfigError(f"{fields.key('cells')} must be a list of [row, col], got {cells!r}")
    rects = []
    res = geometry.resolution
    for index, cell in enumerate(cells):
        key = f"{fields.key('cells')}[{index}]"
        wrong = problem(key, cell, _CELL)
        if wrong is not None:
            raise ConfigError(f"{wrong} ([row, col])")
        row, col = cell
        if not (0 <= row < geometry.rows and 0 <= col < geometry.cols):
            raise ConfigError(
                f"{key} must lie in the {geometry.rows} x {geometry.cols} grid, got {cell!r}"
            )
        x0 = geometry.origin_x + col * res
        y0 = geometry.origin_y + row * res
        rects.append(Rect(x0, y0, x0 + res, y0 + res))
    return rects


def _pose_key(fields: Fields, *, timed: bool) -> Pose2DKey:
    pose = Pose2DKey(
        t=fields.number("t", low=-1e6, high=1e7) if timed else 0.0,
        x=fields.number("x"),
        y=fields.number("y"),
        yaw=math.radians(fields.number("yaw_deg", 0.0)),
    )
    fields.finish()
    return pose


def _robot(fields: Fields) -> RobotSpec:
    poses = tuple(_pose_key(item, timed=True) for item in fields.sections("poses", required=True))
    if not poses:
        raise ConfigError(f"{fields.key('poses')} needs at least one pose")
    _check_increasing(fields.key("poses"), [pose.t for pose in poses])
    odom = fields.raw("odom_frame", None)
    if odom is not None and (not isinstance(odom, str) or not odom):
        raise ConfigError(f"{fields.key('odom_frame')} must be a frame name or null, got {odom!r}")
    offset = (
        _pose_key(fields.section("odom_offset"), timed=False)
        if fields.has("odom_offset")
        else Pose2DKey(0.0, 0.0, 0.0, 0.0)
    )
    fields.raw("odom_offset", None)
    spec = RobotSpec(
        frame_id=fields.text("frame", "base_link"),
        odom_frame_id=odom,
        odom_offset=offset,
        poses=poses,
        tf_rate=fields.number("tf_rate", 20.0, low=0.0, high=1000.0, open_low=True),
    )
    fields.finish()
    return spec


def _check_increasing(key: str, times: list[float]) -> None:
    for index in range(1, len(times)):
        if times[index] <= times[index - 1]:
            raise ConfigError(
                f"{key}[{index}].t must be later than the one before, "
                f"got {times[index]!r} after {times[index - 1]!r}"
            )


def _agent(fields: Fields, kind: Literal["human", "object"]) -> AgentSpec:
    path = []
    for item in fields.sections("path", required=True):
        path.append(
            Waypoint(item.number("t", low=-1e6, high=1e7), item.number("x"), item.number("y"))
        )
        item.finish()
    if not path:
        raise ConfigError(f"{fields.key('path')} needs at least one waypoint")
    _check_increasing(fields.key("path"), [point.t for point in path])
    talking: list[Interval] = []
    if kind == "human":
        spans = fields.raw("talking", [])
        if not isinstance(spans, list):
            raise ConfigError(
                f"{fields.key('talking')} must be a list of [start, end], got {spans!r}"
            )
        for index, span in enumerate(spans):
            key = f"{fields.key('talking')}[{index}]"
            low, high = Fields.check_numbers(key, span, 2)
            if high <= low:
                raise ConfigError(f"{key} must be [start, end] with start < end, got {span!r}")
            talking.append(Interval(low, high))
    default_radius = 0.25 if kind == "human" else 0.3
    agent = AgentSpec(
        name=fields.text("name"),
        kind=kind,
        radius=fields.number("radius", default_radius, low=0.0, high=10.0, open_low=True),
        height=fields.number("height", 1.7 if kind == "human" else 1.0, low=0.0, open_low=True),
        path=tuple(path),
        talking=tuple(talking),
    )
    fields.finish()
    return agent


def _mount(fields: Fields) -> Mount:
    mount = Mount(
        x=fields.number("x", 0.0),
        y=fields.number("y", 0.0),
        z=fields.number("z", 0.0),
        yaw=math.radians(fields.number("yaw_deg", 0.0)),
    )
    fields.finish()
    return mount


def _latency(fields: Fields, default: tuple[float, float]) -> Interval:
    low, high = fields.numbers("latency", 2, list(default))
    if not 0.0 <= low <= high <= 10.0:
        raise ConfigError(
            f"{fields.key('latency')} must be [low, high] with 0 <= low <= high <= 10 s, "
            f"got {[low, high]!r}"
        )
    return Interval(low, high)


_DEPTH_DEFAULTS = {
    "laser_scan": ("/scan", "laser"),
    "depth_image": ("/camera/depth/image_rect_raw", "camera_link"),
    "point_cloud": ("/points", "lidar"),
}
"""Depth sensor type -> default topic and frame."""


def _depth(fields: Fields) -> DepthSpec:
    kind = fields.text("type", "laser_scan", choices=tuple(_DEPTH_DEFAULTS))
    laser = kind != "depth_image"
    default_topic, default_frame = _DEPTH_DEFAULTS[kind]
    topic = fields.text("topic", default_topic)
    frame_id = fields.text("frame", default_frame)
    mount = _mount(fields.section("mount"))
    widest = 360.0 if laser else 170.0
    fov = math.radians(fields.number("fov_deg", low=0.0, high=widest, open_low=True))
    range_min = fields.number("range_min", 0.05, low=0.0)
    range_max = fields.number("range_max", low=range_min, open_low=True)
    range_noise = fields.number("range_noise", 0.0, low=0.0, high=10.0)
    dropout = fields.number("dropout", 0.0, low=0.0, high=1.0)
    latency = _latency(fields, (0.005, 0.015))
    spec: DepthSpec
    if kind == "point_cloud":
        layers = fields.raw("layers", [0.2, 0.6])
        key = fields.key("layers")
        if not isinstance(layers, list) or not layers:
            raise ConfigError(f"{key} must be a non-empty list of heights, got {layers!r}")
        heights = tuple(Fields.check_numbers(key, layers, len(layers)))
        floor = fields.raw("floor", default=True)
        wrong = problem(fields.key("floor"), floor, ValueType("boolean"))
        if wrong is not None:
            raise ConfigError(wrong)
        assert isinstance(floor, bool)
        spec = PointCloudSpec(
            topic=topic,
            frame_id=frame_id,
            mount=mount,
            fov=fov,
            beams=fields.integer("beams", low=2, high=100_000),
            range_min=range_min,
            range_max=range_max,
            range_noise=range_noise,
            dropout=dropout,
            latency=latency,
            layers=heights,
            floor=floor,
        )
    elif laser:
        spec = LaserSpec(
            topic=topic,
            frame_id=frame_id,
            mount=mount,
            fov=fov,
            beams=fields.integer("beams", low=2, high=100_000),
            range_min=range_min,
            range_max=range_max,
            range_noise=range_noise,
            dropout=dropout,
            latency=latency,
        )
    else:
        encoding = fields.text("encoding", "16UC1", choices=("16UC1", "32FC1"))
        spec = DepthCameraSpec(
            topic=topic,
            info_topic=fields.text("info_topic", "/camera/depth/camera_info"),
            frame_id=frame_id,
            optical_frame_id=fields.text("optical_frame", "camera_depth_optical_frame"),
            mount=mount,
            fov=fov,
            width=fields.integer("width", low=2, high=8192),
            height=fields.integer("height", 1, low=1, high=8192),
            encoding=cast("Literal['16UC1', '32FC1']", encoding),
            range_min=range_min,
            range_max=range_max,
            range_noise=range_noise,
            dropout=dropout,
            latency=latency,
        )
    fields.finish()
    return spec


_DETECTOR_TOPICS = {
    "detection3d": "/humans",
    "detection2d": "/humans",
    "people": "/people",
    "position_measurements": "/people_tracker_measurements",
}
"""Detector type -> default topic (leg_detector's for position measurements)."""

DetectorKind = Literal["detection3d", "detection2d", "people", "position_measurements"]


def _detector(fields: Fields, depth: DepthSpec) -> DetectorSpec:
    camera = depth.kind == "depth_image"
    allowed = tuple(k for k in _DETECTOR_TOPICS if k != "detection2d" or camera)
    kind = fields.text("type", "detection3d", choices=allowed)
    default_fov = math.degrees(depth.fov)
    spec = DetectorSpec(
        kind=cast("DetectorKind", kind),
        topic=fields.text("topic", _DETECTOR_TOPICS[kind]),
        fov=math.radians(
            fields.number("fov_deg", default_fov, low=0.0, high=default_fov, open_low=True)
        ),
        range_max=fields.number("range_max", depth.range_max, low=0.0, open_low=True),
        miss=fields.number("miss", 0.0, low=0.0, high=1.0),
        false_alarms=fields.number("false_alarms", 0.0, low=0.0, high=100.0),
        position_noise=fields.number("position_noise", 0.0, low=0.0, high=10.0),
        latency=_latency(fields, (0.03, 0.08)),
        class_id=fields.text("class_id", "person"),
    )
    fields.finish()
    return spec


def _sound(fields: Fields) -> SoundSpec:
    fields.text("type", "odas_ssl", choices=("odas_ssl",))
    low, high = fields.numbers("energy", 2, [0.5, 0.9])
    if not 0.0 <= low <= high <= 1.0:
        raise ConfigError(
            f"{fields.key('energy')} must be [low, high] with 0 <= low <= high <= 1, "
            f"got {[low, high]!r}"
        )
    spec = SoundSpec(
        topic=fields.text("topic", "/odas/ssl"),
        frame_id=fields.text("frame", "odas"),
        mount=_mount(fields.section("mount")),
        bearing_noise=math.radians(fields.number("bearing_noise_deg", 0.0, low=0.0, high=180.0)),
        miss=fields.number("miss", 0.0, low=0.0, high=1.0),
        energy=Interval(low, high),
        candidates=fields.integer("candidates", 4, low=1, high=64),
        faint_energy=fields.number("faint_energy", 0.05, low=0.0, high=1.0),
        false_alarms=fields.number("false_alarms", 0.0, low=0.0, high=100.0),
        latency=_latency(fields, (0.01, 0.03)),
    )
    fields.finish()
    return spec


def _ground_truth(fields: Fields) -> GroundTruthSpec:
    spec = GroundTruthSpec(
        topic=fields.text("topic", "/evlog/ground_truth"),
        static_after=fields.number("static_after", 6.0, low=0.0, high=1e6),
        motion_tolerance=fields.number("motion_tolerance", 0.01, low=0.0, high=100.0),
    )
    fields.finish()
    return spec
