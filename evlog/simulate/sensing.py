"""What the simulated sensors measure at one frame, noise included."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from evlog.measurements import DepthScan, Pose2D
from evlog.sensors.inverse_sensor_model import sees
from evlog.simulate.raycast import Disc, cast_rays, elementwise
from evlog.simulate.scenario import (
    DepthCameraSpec,
    DetectorSpec,
    LaserSpec,
    PointCloudSpec,
    Scenario,
    SoundSpec,
)
from evlog.simulate.world import AgentState, agent_state, mount_pose, robot_pose

__all__ = ["Detection", "FrameReadings", "SensorSimulator", "SoundSource"]

FloatArray = NDArray[np.float64]

_MOUTH = 0.93
"""Height of a person's mouth as a fraction of the person's height."""


@dataclass(frozen=True, slots=True)
class Detection:
    """One person detection, in the depth sensor's frame (x forward, y left, z up)."""

    x: float
    y: float
    z: float
    width: float
    height: float
    score: float


@dataclass(frozen=True, slots=True)
class SoundSource:
    """One localized direction: a unit vector in the array's frame and its energy."""

    x: float
    y: float
    z: float
    energy: float


@dataclass(frozen=True, slots=True)
class FrameReadings:
    """Everything measured at one frame."""

    index: int
    t: float
    """Seconds from frame 0 (the true time of the measurements)."""
    body: Pose2D
    """The robot's body pose in the map frame."""
    agents: tuple[AgentState, ...]
    ranges: FloatArray
    """Laser and point cloud: ``(beams,)`` measured ranges (+inf: no return). Depth camera:
    ``(width,)`` depth along the optical axis per column (+inf: no return or too far,
    -inf: too close, NaN: a dropped pixel)."""
    in_view: tuple[bool, ...]
    """Per agent: within the depth sensor's field of view and range, in line of sight."""
    detections: tuple[Detection, ...]
    sound: tuple[SoundSource, ...]


class SensorSimulator:
    """The sensors of one scenario, frame after frame (call :meth:`frame` in order).

    It casts the depth sensor's beams (or the depth camera's columns) against the static map
    and the agents, runs the person detector and the sound-source localization, and draws
    their noise from seeded random streams, one per sensor, so that changing one sensor's
    noise leaves the others' draws alone. Measurements are taken at the frame's true time;
    the stamps' jitter is :mod:`evlog.simulate.timeline`'s.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        seed = scenario.seed
        self._depth_rng = np.random.default_rng([seed, 1])
        self._detector_rng = np.random.default_rng([seed, 2])
        self._sound_rng = np.random.default_rng([seed, 3])
        depth = scenario.depth
        if isinstance(depth, LaserSpec):
            self.beam_angles: FloatArray = np.linspace(-depth.fov / 2, depth.fov / 2, depth.beams)
        elif isinstance(depth, PointCloudSpec):
            self.beam_angles = np.array(depth.bearings, dtype=np.float64)
        else:
            columns = np.arange(depth.width, dtype=np.float64)
            # Column u looks along optical x = (u - cx) / fx, i.e. at -atan of it (left > 0).
            offsets = (columns - (depth.width - 1) / 2) / depth.focal_length
            self.beam_angles = -elementwise(math.atan, offsets)

    def frame(self, index: int) -> FrameReadings:
        """The readings of frame ``index``."""
        scenario = self.scenario
        t = scenario.timing.frame_time(index)
        truth = scenario.ground_truth
        agents = tuple(
            agent_state(agent, t, truth.static_after, truth.motion_tolerance)
            for agent in scenario.agents
        )
        body = robot_pose(scenario.robot, t)
        sensor = mount_pose(body, scenario.depth.mount)
        discs = [Disc(agent.x, agent.y, agent.spec.radius) for agent in agents]
        hits = cast_rays(
            (sensor.x, sensor.y), sensor.yaw + self.beam_angles, scenario.map.obstacles, discs
        )
        true_ranges = hits.ranges
        if isinstance(scenario.depth, DepthCameraSpec):
            ranges = self._camera(scenario.depth, true_ranges)
        else:
            ranges = self._laser(scenario.depth, true_ranges)
        in_view = self._in_depth_view(sensor, ranges, discs)
        detections: tuple[Detection, ...] = ()
        if scenario.detector is not None:
            detections = self._detect(scenario.detector, sensor, agents, discs)
        sound: tuple[SoundSource, ...] = ()
        if scenario.sound is not None:
            sound = self._localize(scenario.sound, mount_pose(body, scenario.sound.mount), agents)
        return FrameReadings(index, t, body, agents, ranges, in_view, detections, sound)

    def _laser(self, spec: LaserSpec | PointCloudSpec, true_ranges: FloatArray) -> FloatArray:
        noise = self._depth_rng.normal(0.0, 1.0, true_ranges.shape) * spec.range_noise
        dropped = self._depth_rng.random(true_ranges.shape) < spec.dropout
        with np.errstate(invalid="ignore"):
            ranges = np.maximum(true_ranges + noise, 0.0)
        ranges[dropped | (ranges > spec.range_max)] = np.inf
        return ranges

    def _camera(self, spec: DepthCameraSpec, true_ranges: FloatArray) -> FloatArray:
        noise = self._depth_rng.normal(0.0, 1.0, true_ranges.shape) * spec.range_noise
        dropped = self._depth_rng.random(true_ranges.shape) < spec.dropout
        with np.errstate(invalid="ignore"):
            depth = true_ranges * elementwise(math.cos, self.beam_angles) + noise
        depth[depth > spec.range_max] = np.inf
        depth[depth < spec.range_min] = -np.inf
        depth[dropped] = np.nan
        return depth

    def _in_depth_view(
        self, sensor: Pose2D, ranges: FloatArray, discs: list[Disc]
    ) -> tuple[bool, ...]:
        """Per agent: centre in the depth sensor's view and range, in line of sight.

        "In view" is the depth model's own rule for a cell's centre
        (:func:`evlog.sensors.inverse_sensor_model.sees`, spec 1.1: each beam covers
        half an increment on either side), asked of the scan the sensor publishes:
        its beams, from ``-fov/2`` to ``+fov/2`` (a camera's outer pixel edges, a
        cloud's outer shares).
        """
        if not discs:
            return ()
        depth = self.scenario.depth
        order = np.argsort(self.beam_angles)  # a camera's columns turn clockwise
        half = depth.fov / 2
        scan = DepthScan(
            sensor, self.beam_angles[order], ranges[order], 0.0, depth.range_max, -half, half
        )
        xs = np.array([disc.x for disc in discs])
        ys = np.array([disc.y for disc in discs])
        within = sees(scan, depth.range_max, xs, ys)
        return tuple(
            bool(within[agent]) and self._in_sight(sensor, agent, discs)
            for agent in range(len(discs))
        )

    def _visible(
        self, fov: float, range_max: float, sensor: Pose2D, agent: int, discs: list[Disc]
    ) -> tuple[bool, float, float]:
        """Whether agent ``agent`` is seen by the detector, and its centre in the sensor frame.

        The detector's own field of view: ``|bearing| <= fov / 2``, ``range_max``.
        """
        disc = discs[agent]
        local_x, local_y = sensor.inverse().to_parent(np.array([[disc.x, disc.y]]))[0]
        bearing = math.atan2(local_y, local_x)
        distance = math.hypot(local_x, local_y)
        if abs(bearing) > fov / 2 or distance > range_max:
            return False, local_x, local_y
        return self._in_sight(sensor, agent, discs), local_x, local_y

    def _in_sight(self, sensor: Pose2D, agent: int, discs: list[Disc]) -> bool:
        """Whether the ray from the sensor to agent ``agent``'s centre meets it first."""
        disc = discs[agent]
        hits = cast_rays(
            (sensor.x, sensor.y),
            np.array([math.atan2(disc.y - sensor.y, disc.x - sensor.x)]),
            self.scenario.map.obstacles,
            discs,
        )
        return bool(hits.shape[0] == len(self.scenario.map.obstacles) + agent)

    def _detect(
        self, spec: DetectorSpec, sensor: Pose2D, agents: tuple[AgentState, ...], discs: list[Disc]
    ) -> tuple[Detection, ...]:
        rng = self._detector_rng
        mount_z = self.scenario.depth.mount.z
        found: list[Detection] = []
        for index, agent in enumerate(agents):
            if agent.spec.kind != "human":
                continue
            seen, x, y = self._visible(spec.fov, spec.range_max, sensor, index, discs)
            noise_x, noise_y = rng.normal(0.0, 1.0, 2) * spec.position_noise
            missed = rng.random() < spec.miss
            score = float(rng.uniform(0.6, 0.99))
            if seen and not missed:
                height = agent.spec.height
                found.append(
                    Detection(
                        x + noise_x,
                        y + noise_y,
                        height / 2 - mount_z,
                        2 * agent.spec.radius,
                        height,
                        score,
                    )
                )
        for _ in range(int(rng.poisson(spec.false_alarms))):
            bearing = float(rng.uniform(-spec.fov / 2, spec.fov / 2))
            hits = cast_rays(
                (sensor.x, sensor.y),
                np.array([sensor.yaw + bearing]),
                self.scenario.map.obstacles,
                discs,
            )
            distance = float(hits.ranges[0])
            if not distance <= spec.range_max:
                distance = float(rng.uniform(0.5, spec.range_max))
            score = float(rng.uniform(0.3, 0.7))
            found.append(
                Detection(
                    distance * math.cos(bearing),
                    distance * math.sin(bearing),
                    0.85 - mount_z,
                    0.5,
                    1.7,
                    score,
                )
            )
        return tuple(found)

    def _localize(
        self, spec: SoundSpec, array: Pose2D, agents: tuple[AgentState, ...]
    ) -> tuple[SoundSource, ...]:
        rng = self._sound_rng
        sources: list[SoundSource] = []
        to_array = array.inverse()
        for agent in agents:
            if agent.spec.kind != "human":
                continue
            noise = float(rng.normal(0.0, 1.0)) * spec.bearing_noise
            missed = rng.random() < spec.miss
            energy = float(rng.uniform(spec.energy.low, spec.energy.high))
            if not agent.talking or missed:
                continue
            local_x, local_y = to_array.to_parent(np.array([[agent.x, agent.y]]))[0]
            azimuth = math.atan2(local_y, local_x) + noise
            rise = _MOUTH * agent.spec.height - spec.mount.z
            elevation = math.atan2(rise, max(math.hypot(local_x, local_y), 1e-6))
            sources.append(_direction(azimuth, elevation, energy))
        for _ in range(int(rng.poisson(spec.false_alarms))):
            azimuth = float(rng.uniform(-math.pi, math.pi))
            elevation = float(rng.uniform(-0.2, 0.6))
            energy = float(rng.uniform(spec.energy.low, spec.energy.high))
            sources.append(_direction(azimuth, elevation, energy))
        while len(sources) < spec.candidates:
            azimuth = float(rng.uniform(-math.pi, math.pi))
            elevation = float(rng.uniform(-0.2, 0.8))
            energy = float(rng.uniform(0.0, spec.faint_energy))
            sources.append(_direction(azimuth, elevation, energy))
        return tuple(sources[: spec.candidates])


def _direction(azimuth: float, elevation: float, energy: float) -> SoundSource:
    horizontal = math.cos(elevation)
    return SoundSource(
        horizontal * math.cos(azimuth),
        horizontal * math.sin(azimuth),
        math.sin(elevation),
        energy,
    )
