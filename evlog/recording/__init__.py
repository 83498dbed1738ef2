"""Reading recordings: sources, message adapters, poses and frames, out as plain measurements.

How it reads, and how to add a source: docs/architecture.md, "The recording layer".

    with open_recording("run.mcap") as recording:
        stream = frames(recording, RecordingOptions())
        for frame in stream:
            ...
        print(stream.world_frame, stream.stats.lines())
"""

from typing import TYPE_CHECKING

from evlog._lazy import export_lazily

if TYPE_CHECKING:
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

# each name's module is imported at its first use: docs/architecture.md#start-up
export_lazily(
    __name__,
    {
        "_common": ["InvalidMessageError"],
        "frames": ["FrameStream", "frames"],
        "map_input": ["load_map_yaml", "recording_map"],
        "options": ["RecordingOptions"],
        "reader": [
            "RecordedMessage",
            "Recording",
            "RecordingFormat",
            "TopicInfo",
            "open_recording",
        ],
        "reading_stats": ["ReadingStats"],
        "roles": ["Role", "RoleAssignment", "assign_roles", "detect_roles"],
        "summary": ["RecordingSummary", "format_summary", "summarize"],
    },
)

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
