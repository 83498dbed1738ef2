"""What both reading recordings and writing runs need of ROS: types, maps, digests.

:mod:`evlog.recording` (which reads messages) and :mod:`evlog.output` (which writes
and reads back runs) both sit on this package, and it imports neither:

- :mod:`~evlog.ros.typestore`: rosbags type stores with evlog's shipped ``.msg``
  definitions, and the schema texts written into MCAP files;
- :mod:`~evlog.ros.occupancy_grid`: a ``nav_msgs/OccupancyGrid`` as a
  :class:`~evlog.measurements.StaticMap`;
- :mod:`~evlog.ros.message_types`: the types of messages and their fields
  (:data:`RosMessage`, :data:`RosField`: rosbags' classes built at run time) and
  protocols of the small parts evlog reads;
- :mod:`~evlog.ros.digest`: the SHA-256 by which a run names its recordings (of a
  file, or of a ROS 2 bag folder).
"""

from evlog.ros.digest import file_digest
from evlog.ros.message_types import Quaternion, RosField, RosMessage, Time, Vector3
from evlog.ros.occupancy_grid import OCCUPIED_VALUE, occupancy_grid_map
from evlog.ros.typestore import (
    evlog_typesdict,
    ros1_msgdef,
    ros1_typestore,
    ros2_msgdef,
    ros2_typestore,
    schema_dir,
    schema_typenames,
    types_from_definition,
    typestore_with,
)

__all__ = [
    "OCCUPIED_VALUE",
    "Quaternion",
    "RosField",
    "RosMessage",
    "Time",
    "Vector3",
    "evlog_typesdict",
    "file_digest",
    "occupancy_grid_map",
    "ros1_msgdef",
    "ros1_typestore",
    "ros2_msgdef",
    "ros2_typestore",
    "schema_dir",
    "schema_typenames",
    "types_from_definition",
    "typestore_with",
]
