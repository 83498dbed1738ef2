"""Reading recordings: type stores, readers, message adapters, poses and frames.

Everything that knows about ROS messages, TF and time lives here; what leaves the
package are the plain records of :mod:`evlog.measurements`.
"""

from evlog.recording.typestore import (
    ros1_msgdef,
    ros1_typestore,
    ros2_msgdef,
    ros2_typestore,
    schema_dir,
    schema_typenames,
)

__all__ = [
    "ros1_msgdef",
    "ros1_typestore",
    "ros2_msgdef",
    "ros2_typestore",
    "schema_dir",
    "schema_typenames",
]
