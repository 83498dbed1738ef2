"""Rigid transforms and a TF-like buffer: chains of frames, interpolated in time."""

from __future__ import annotations

import bisect
import enum
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from evlog.measurements import Pose2D, wrap_angle
from evlog.ros.message_types import Quaternion, Vector3

__all__ = ["PoseAvailability", "Transform", "TransformBuffer"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Transform:
    """A rigid transform: ``translation`` (x, y, z) and unit quaternion (x, y, z, w)."""

    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    @classmethod
    def from_msg(cls, translation: Vector3, rotation: Quaternion) -> Transform:
        """From ``geometry_msgs`` Vector3/Point and Quaternion fields (normalised)."""
        x, y, z = float(translation.x), float(translation.y), float(translation.z)
        qx, qy, qz, qw = float(rotation.x), float(rotation.y), float(rotation.z), float(rotation.w)
        norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        isfinite = math.isfinite
        if not (norm >= 1e-9 and isfinite(norm) and isfinite(x) and isfinite(y) and isfinite(z)):
            raise ValueError(
                f"not a rigid transform: translation {(x, y, z)!r}, rotation {(qx, qy, qz, qw)!r}"
            )
        return cls((x, y, z), (qx / norm, qy / norm, qz / norm, qw / norm))

    def matrix(self) -> FloatArray:
        """The rotation as a ``(3, 3)`` matrix."""
        x, y, z, w = self.rotation
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )

    def compose(self, child: Transform) -> Transform:
        """``self * child``: ``child`` (given in this transform's child frame) in its parent."""
        ax, ay, az, aw = self.rotation
        bx, by, bz, bw = child.rotation
        rotation = (
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        )
        moved = self.matrix() @ np.array(child.translation) + np.array(self.translation)
        return Transform((float(moved[0]), float(moved[1]), float(moved[2])), rotation)

    def inverse(self) -> Transform:
        """The parent's pose in the child frame."""
        x, y, z, w = self.rotation
        inverse = Transform((0.0, 0.0, 0.0), (-x, -y, -z, w))
        back = -(inverse.matrix() @ np.array(self.translation))
        return Transform((float(back[0]), float(back[1]), float(back[2])), inverse.rotation)

    def apply(self, points: FloatArray) -> FloatArray:
        """Points ``(k, 3)`` given in the child frame, expressed in the parent frame."""
        moved: FloatArray = np.asarray(points, dtype=np.float64) @ self.matrix().T + np.array(
            self.translation
        )
        return moved

    def planar(self, *, optical: bool = False) -> Pose2D:
        """The planar pose of the child frame in the parent's plane.

        Its origin's (x, y) and the heading of its forward axis (``x``; ``z`` for a
        camera optical frame) projected on the plane.
        """
        forward = self.matrix()[:, 2 if optical else 0]
        yaw = math.atan2(forward[1], forward[0])
        return Pose2D(self.translation[0], self.translation[1], wrap_angle(yaw))


def interpolate(a: Transform, b: Transform, fraction: float) -> Transform:
    """The transform ``fraction`` of the way from ``a`` to ``b`` (lerp and slerp)."""
    translation = tuple(
        ta + (tb - ta) * fraction for ta, tb in zip(a.translation, b.translation, strict=True)
    )
    qa = np.array(a.rotation)
    qb = np.array(b.rotation)
    dot = float(qa @ qb)
    if dot < 0.0:
        qb, dot = -qb, -dot
    if dot > 0.9995:
        q = qa + (qb - qa) * fraction
    else:
        theta = math.acos(min(dot, 1.0))
        q = (math.sin((1 - fraction) * theta) * qa + math.sin(fraction * theta) * qb) / math.sin(
            theta
        )
    q = q / np.linalg.norm(q)
    return Transform(
        (translation[0], translation[1], translation[2]),
        (float(q[0]), float(q[1]), float(q[2]), float(q[3])),
    )


class PoseAvailability(enum.Enum):
    """Whether a pose can be had at a time, and why not (yet)."""

    READY = "ready"
    WAIT = "no pose sample at or after the stamp yet"
    BEFORE = "before the pose's time range"
    AFTER = "after the pose's time range"
    UNCONNECTED = "frames not connected by TF"


@dataclass(slots=True)
class _Link:
    parent: str
    authority: int
    static: Transform | None = None
    stamps: list[int] = field(default_factory=list)
    samples: list[Transform] = field(default_factory=list)
    first_ns: int | None = None
    """The oldest stamp the link ever had (kept when its samples are forgotten)."""
    last_ns: int | None = None
    """The newest stamp the link ever had."""


class TransformBuffer:
    """The frame tree with the history of every timed link.

    Fed by ``/tf_static`` (constant links), ``/tf``, odometry and stamped poses (timed
    links), it answers where frame ``source`` is in frame ``target`` at time ``t`` by
    composing the links of the chain between them, each timed link interpolated (linear in
    translation, slerp in rotation) between the samples around ``t``. There is no
    extrapolation: a time outside a link's samples is an answer of its own
    (:class:`PoseAvailability`). Memory is bounded by :meth:`forget_before`, which the
    placer calls as the synchronizer's horizon moves on.
    """

    def __init__(self) -> None:
        self._links: dict[str, _Link] = {}
        self.ignored = 0
        """Samples dropped because a more authoritative source feeds their child frame."""

    def frames(self) -> set[str]:
        """Every frame the buffer has heard of."""
        return set(self._links) | {link.parent for link in self._links.values()}

    def add(
        self,
        parent: str,
        child: str,
        stamp_ns: int,
        transform: Transform,
        *,
        static: bool = False,
        authority: int = 0,
    ) -> None:
        """Record the pose of ``child`` in ``parent`` at ``stamp_ns``.

        A child has one parent: a sample of higher ``authority`` (a configured pose
        topic over TF) replaces the link, one of lower authority is ignored, and one
        of equal authority naming a new parent starts the link anew (TF re-parenting).
        """
        link = self._links.get(child)
        if link is not None and authority < link.authority:
            self.ignored += 1
            return
        if link is None or authority > link.authority or link.parent != parent:
            link = _Link(parent, authority)
            self._links[child] = link
        if static:
            link.static = transform
            link.stamps.clear()
            link.samples.clear()
            return
        link.static = None
        link.first_ns = stamp_ns if link.first_ns is None else min(link.first_ns, stamp_ns)
        link.last_ns = stamp_ns if link.last_ns is None else max(link.last_ns, stamp_ns)
        if not link.stamps or stamp_ns > link.stamps[-1]:  # the usual case: the newest
            link.stamps.append(stamp_ns)
            link.samples.append(transform)
            return
        index = bisect.bisect_right(link.stamps, stamp_ns)
        if index > 0 and link.stamps[index - 1] == stamp_ns:
            link.samples[index - 1] = transform  # a repeated stamp: the latest wins
            return
        link.stamps.insert(index, stamp_ns)
        link.samples.insert(index, transform)

    def forget_before(self, stamp_ns: int) -> None:
        """Drop timed samples older than ``stamp_ns``, keeping one before it per link."""
        for link in self._links.values():
            index = bisect.bisect_left(link.stamps, stamp_ns) - 1
            if index > 0:
                del link.stamps[:index]
                del link.samples[:index]

    def forget_older_than(self, span_ns: int) -> None:
        """Drop timed samples more than ``span_ns`` older than their link's newest.

        One sample before that is kept per link, as by :meth:`forget_before`: the cap
        on every link's history whatever the frames' stamps (before the first frame, or
        for a link far ahead of them).
        """
        for link in self._links.values():
            if not link.stamps:
                continue
            index = bisect.bisect_left(link.stamps, link.stamps[-1] - span_ns) - 1
            if index > 0:
                del link.stamps[:index]
                del link.samples[:index]

    def keep_newest(self, child: str) -> None:
        """Keep only the newest sample of ``child``'s link.

        For a link that cannot be interpolated at the frames' stamps, such as one on
        another clock: its place in the tree stays known, its history does not pile up.
        """
        link = self._links.get(child)
        if link is not None and len(link.stamps) > 1:
            del link.stamps[:-1]
            del link.samples[:-1]

    def sample_count(self) -> int:
        """Timed samples held over all links (memory stays bounded by :meth:`forget_before`)."""
        return sum(len(link.stamps) for link in self._links.values())

    def _chain(self, frame: str) -> list[str]:
        """``frame`` and its ancestors up to the root."""
        chain = [frame]
        while (link := self._links.get(chain[-1])) is not None:
            if link.parent in chain:
                break  # a cycle: stop rather than loop
            chain.append(link.parent)
        return chain

    def ancestors(self, frame: str) -> list[str]:
        """``frame``'s parent, its parent's parent, ... up to the root of its tree."""
        return self._chain(frame)[1:]

    def root_of(self, frame: str) -> str:
        """The root of the tree holding ``frame`` (``frame`` itself if unknown)."""
        return self._chain(frame)[-1]

    def _path(self, target: str, source: str) -> tuple[list[str], list[str]] | None:
        """The child frames from ``source`` and from ``target`` up to their common ancestor.

        None when the two frames are not connected.
        """
        up_source = self._chain(source)
        up_target = self._chain(target)
        common = next((frame for frame in up_source if frame in set(up_target)), None)
        if common is None:
            return None
        return up_source[: up_source.index(common)], up_target[: up_target.index(common)]

    def links_between(
        self, target: str, source: str
    ) -> tuple[list[tuple[str, str, bool]], list[tuple[str, str, bool]]] | None:
        """``(parent, child, timed)`` of the links up to the frames' common ancestor.

        From ``source`` and from ``target``, lowest first; None when not connected.
        """
        path = self._path(target, source)
        if path is None:
            return None
        return tuple(  # type: ignore[return-value]
            [(self._links[c].parent, c, self._links[c].static is None) for c in side]
            for side in path
        )

    def failing_link(
        self, target: str, source: str, stamp_ns: int
    ) -> tuple[str, str, int, int] | None:
        """The first timed link between the frames whose samples miss ``stamp_ns``.

        ``(parent, child, first stamp, last stamp)`` of all it ever had; None if none.
        """
        path = self._path(target, source)
        for child in [] if path is None else path[0] + path[1]:
            link = self._links[child]
            if link.static is not None or link.first_ns is None or link.last_ns is None:
                continue
            if not link.stamps[0] <= stamp_ns <= link.stamps[-1]:
                return link.parent, child, link.first_ns, link.last_ns
        return None

    def status(self, target: str, source: str, stamp_ns: int) -> PoseAvailability:
        """Whether ``source`` can be placed in ``target`` at ``stamp_ns`` now."""
        path = self._path(target, source)
        if path is None:
            return PoseAvailability.UNCONNECTED
        waiting = False
        for child in path[0] + path[1]:
            link = self._links[child]
            if link.static is not None:
                continue
            if stamp_ns < link.stamps[0]:
                return PoseAvailability.BEFORE
            if stamp_ns > link.stamps[-1]:
                waiting = True
        return PoseAvailability.WAIT if waiting else PoseAvailability.READY

    def _at(self, child: str, stamp_ns: int) -> Transform:
        link = self._links[child]
        if link.static is not None:
            return link.static
        index = bisect.bisect_left(link.stamps, stamp_ns)
        if link.stamps[index] == stamp_ns:
            return link.samples[index]
        t0, t1 = link.stamps[index - 1], link.stamps[index]
        return interpolate(
            link.samples[index - 1], link.samples[index], (stamp_ns - t0) / (t1 - t0)
        )

    def lookup(self, target: str, source: str, stamp_ns: int) -> Transform | PoseAvailability:
        """``T_target_source`` at ``stamp_ns``, or why it cannot be had.

        ``WAIT`` becomes ``AFTER``: the caller asks once no later sample can come.
        """
        status = self.status(target, source, stamp_ns)
        if status is not PoseAvailability.READY:
            return PoseAvailability.AFTER if status is PoseAvailability.WAIT else status
        path = self._path(target, source)
        assert path is not None
        up_source, up_target = path
        # T_common_source = T_common_a * T_a_b * ... * T_y_source
        common_source = Transform()
        for child in reversed(up_source):
            common_source = common_source.compose(self._at(child, stamp_ns))
        common_target = Transform()
        for child in reversed(up_target):
            common_target = common_target.compose(self._at(child, stamp_ns))
        return common_target.inverse().compose(common_source)
