"""Pose messages into the frame tree: TF, odometry and stamped poses.

Frame ids lose a leading ``/`` (ROS 1 tf's ``/map`` is ``map``).
"""

from __future__ import annotations

from evlog.recording._common import InvalidMessageError, stamp_ns
from evlog.recording.transforms import Transform, TransformBuffer
from evlog.ros.message_types import Quaternion, RosMessage, Vector3

__all__ = ["POSE_AUTHORITY", "add_pose", "add_tf", "frame_name", "timed_links"]

POSE_AUTHORITY = 1
"""Authority of odometry and stamped poses over TF (0) in the buffer."""


def frame_name(frame_id: str) -> str:
    """A frame id without ROS 1's leading slash."""
    return frame_id.lstrip("/")


def _transform(translation: Vector3, rotation: Quaternion) -> Transform:
    try:
        return Transform.from_msg(translation, rotation)
    except ValueError as err:
        raise InvalidMessageError("bad transform", str(err)) from err


def add_tf(buffer: TransformBuffer, msg: RosMessage, *, static: bool) -> int:
    """Add the transforms of a TFMessage; the number of unusable ones skipped."""
    bad = 0
    for stamped in msg.transforms:
        try:
            transform = _transform(stamped.transform.translation, stamped.transform.rotation)
        except InvalidMessageError:
            bad += 1
            continue
        buffer.add(
            frame_name(stamped.header.frame_id),
            frame_name(stamped.child_frame_id),
            stamp_ns(stamped.header.stamp),
            transform,
            static=static,
        )
    return bad


def add_pose(buffer: TransformBuffer, msg: RosMessage, typename: str, base_frame: str) -> None:
    """Add an Odometry or PoseStamped message as a link of higher authority.

    ``nav_msgs/Odometry`` is the link ``header.frame_id -> child_frame_id``,
    ``geometry_msgs/PoseStamped`` the link ``header.frame_id -> base_frame`` (the message
    names no child). They are the robot's pose by choice (a configured or the only pose
    topic), so they take precedence over TF for the child frame they feed.

    Raises:
        InvalidMessageError: the pose is not a rigid transform.

    """
    if typename.endswith("/Odometry"):
        pose, child = msg.pose.pose, frame_name(msg.child_frame_id) or base_frame
    else:
        pose, child = msg.pose, base_frame
    buffer.add(
        frame_name(msg.header.frame_id),
        child,
        stamp_ns(msg.header.stamp),
        _transform(pose.position, pose.orientation),
        authority=POSE_AUTHORITY,
    )


def timed_links(msg: RosMessage, typename: str, base_frame: str) -> list[tuple[str, str, int]]:
    """``(parent, child, stamp_ns)`` of each timed link a pose or TF message feeds.

    What the clocks are measured on (:mod:`evlog.recording.clocks`); a zero stamp
    says nothing about a clock and is left out.
    """
    if typename.endswith(("/TFMessage", "/tfMessage")):
        links = [
            (frame_name(t.header.frame_id), frame_name(t.child_frame_id), stamp_ns(t.header.stamp))
            for t in msg.transforms
        ]
    elif typename.endswith("/Odometry"):
        child = frame_name(msg.child_frame_id) or base_frame
        links = [(frame_name(msg.header.frame_id), child, stamp_ns(msg.header.stamp))]
    else:
        links = [(frame_name(msg.header.frame_id), base_frame, stamp_ns(msg.header.stamp))]
    return [link for link in links if link[2] != 0]
