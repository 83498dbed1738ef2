"""What both reading recordings and writing runs need of ROS: types, maps, digests.

:mod:`evlog.recording` and :mod:`evlog.output` both sit on this package, and it imports
neither (docs/architecture.md#layout).
"""

from typing import TYPE_CHECKING

from evlog._lazy import export_lazily

if TYPE_CHECKING:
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

# each name's module is imported at its first use: docs/architecture.md#start-up
export_lazily(
    __name__,
    {
        "digest": ["file_digest"],
        "message_types": ["Quaternion", "RosField", "RosMessage", "Time", "Vector3"],
        "occupancy_grid": ["OCCUPIED_VALUE", "occupancy_grid_map"],
        "typestore": [
            "evlog_typesdict",
            "ros1_msgdef",
            "ros1_typestore",
            "ros2_msgdef",
            "ros2_typestore",
            "schema_dir",
            "schema_typenames",
            "types_from_definition",
            "typestore_with",
        ],
    },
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
