"""Reading recordings: readers, message adapters, poses and frames.

Everything that knows about ROS messages, TF and time lives here; what leaves the
package are the plain records of :mod:`evlog.measurements`. The type stores and
message definitions it reads with are :mod:`evlog.ros`'s, shared with the output.

Typical use::

    with open_recording("run.mcap") as recording:
        stream = frames(recording, RecordingOptions())
        for frame in stream:
            ...
        print(stream.world_frame, stream.stats.lines())

A message adapter (``depth``, ``detections``, ``people``, ``sound``, ``point_cloud``)
refuses a message it cannot use with :class:`InvalidMessageError`, whose ``reason``
the reading statistics count it under.
"""

from evlog.recording._common import InvalidMessageError
from evlog.recording.frames import FrameStream, frames
from evlog.recording.map_input import load_map_yaml, recording_map
from evlog.recording.options import RecordingOptions
from evlog.recording.reader import (
    RecordedMessage,
    Recording,
    RecordingFormat,
    TopicInfo,
    open_recording,
)
from evlog.recording.reading_stats import ReadingStats
from evlog.recording.roles import Role, RoleAssignment, assign_roles, detect_roles
from evlog.recording.summary import RecordingSummary, format_summary, summarize

__all__ = [
    "FrameStream",
    "InvalidMessageError",
    "ReadingStats",
    "RecordedMessage",
    "Recording",
    "RecordingFormat",
    "RecordingOptions",
    "RecordingSummary",
    "Role",
    "RoleAssignment",
    "TopicInfo",
    "assign_roles",
    "detect_roles",
    "format_summary",
    "frames",
    "load_map_yaml",
    "open_recording",
    "recording_map",
    "summarize",
]
