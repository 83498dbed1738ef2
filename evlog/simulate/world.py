"""The simulated world at any instant: where the robot and the agents are."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from evlog.measurements import GridGeometry, Pose2D, wrap_angle
from evlog.simulate.scenario import AgentSpec, Mount, Pose2DKey, Rect, RobotSpec, Waypoint

__all__ = [
    "AgentState",
    "agent_position",
    "agent_state",
    "is_static",
    "mount_pose",
    "rasterize",
    "robot_pose",
]


def _segment(times: Sequence[float], t: float) -> tuple[int, float]:
    """The index ``i`` of the key before ``t`` and the fraction of the way to ``i + 1``."""
    if t <= times[0]:
        return 0, 0.0
    if t >= times[-1]:
        return len(times) - 1, 0.0
    index = int(np.searchsorted(np.asarray(times), t, side="right")) - 1
    return index, (t - times[index]) / (times[index + 1] - times[index])


def robot_pose(robot: RobotSpec, t: float) -> Pose2D:
    """The robot's body pose in the map frame at time ``t``."""
    return _interpolate_pose(robot.poses, t)


def _interpolate_pose(poses: Sequence[Pose2DKey], t: float) -> Pose2D:
    index, fraction = _segment([pose.t for pose in poses], t)
    start = poses[index]
    if fraction == 0.0:
        return Pose2D(start.x, start.y, wrap_angle(start.yaw))
    end = poses[index + 1]
    turn = wrap_angle(end.yaw - start.yaw)
    return Pose2D(
        start.x + fraction * (end.x - start.x),
        start.y + fraction * (end.y - start.y),
        wrap_angle(start.yaw + fraction * turn),
    )


def mount_pose(body: Pose2D, mount: Mount) -> Pose2D:
    """A sensor's planar pose in the map frame, given the body's."""
    return body.compose(Pose2D(mount.x, mount.y, mount.yaw))


def agent_position(path: Sequence[Waypoint], t: float) -> tuple[float, float]:
    """Where an agent following ``path`` is at time ``t``.

    Paths are piecewise linear in time between their key points and held before the first
    and after the last.
    """
    index, fraction = _segment([point.t for point in path], t)
    start = path[index]
    if fraction == 0.0:
        return start.x, start.y
    end = path[index + 1]
    return start.x + fraction * (end.x - start.x), start.y + fraction * (end.y - start.y)


def is_static(path: Sequence[Waypoint], t: float, window: float, tolerance: float) -> bool:
    """Whether the agent stayed within ``tolerance`` of its place at ``t`` for ``window`` s.

    A path is linear between waypoints, so the farthest it went from there is at the
    window's start or at a waypoint inside the window.
    """
    x, y = agent_position(path, t)
    probes = [t - window] + [point.t for point in path if t - window < point.t < t]
    for probe in probes:
        px, py = agent_position(path, probe)
        if math.hypot(px - x, py - y) > tolerance:
            return False
    return True


@dataclass(frozen=True, slots=True)
class AgentState:
    """One agent at one instant."""

    spec: AgentSpec
    x: float
    y: float
    static: bool
    talking: bool


def agent_state(agent: AgentSpec, t: float, static_after: float, tolerance: float) -> AgentState:
    """Where ``agent`` is at ``t``, whether it counts as static and whether it talks."""
    x, y = agent_position(agent.path, t)
    return AgentState(
        spec=agent,
        x=x,
        y=y,
        static=is_static(agent.path, t, static_after, tolerance),
        talking=agent.talks_at(t),
    )


def rasterize(geometry: GridGeometry, rects: Sequence[Rect]) -> NDArray[np.bool_]:
    """``(rows, cols)`` True where a cell's centre lies in one of ``rects`` (edges included)."""
    xs, ys = geometry.cell_centres()
    occupied = np.zeros(geometry.shape, dtype=np.bool_)
    # A hair of slack so that a rectangle drawn on cell edges takes exactly its cells.
    eps = 1e-9 * max(1.0, geometry.resolution)
    for rect in rects:
        in_x = (xs >= rect.x_min - eps) & (xs <= rect.x_max + eps)
        in_y = (ys >= rect.y_min - eps) & (ys <= rect.y_max + eps)
        occupied |= in_y[:, np.newaxis] & in_x[np.newaxis, :]
    return occupied
