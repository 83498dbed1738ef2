"""Grid messages serialized in place: a CDR prefix made once, then the cells packed after it.

The bytes are rosbags' serializer's (:class:`CdrLayout`).
"""

from __future__ import annotations

import struct
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.ros.message_types import RosMessage
from evlog.ros.typestore import ros2_typestore

__all__ = ["CdrLayout"]

_STAMP: Final = struct.Struct("<iI")
"""``builtin_interfaces/Time`` (sec int32, nanosec uint32), little-endian CDR."""
_STAMP_AT: Final = 4
"""The stamp's offset: right after the 4-byte CDR encapsulation header."""
_LITTLE_ENDIAN_CDR: Final = b"\x00\x01\x00\x00"
_ALIGN: Final = 64
"""Where the cells start in memory: aligned for the packing step's vector stores."""


class CdrLayout:
    """The CDR of one message type whose last field holds ``size`` bytes of cells.

    ``template``: the message (rosbags' class) with any ``size`` bytes as its last field
    and stamp 0; it fixes every other field.

    ``foxglove_msgs/msg/Grid`` and ``nav_msgs/msg/OccupancyGrid`` end in their cells (a
    ``uint8[]`` / ``int8[]``), and everything before the cells is the same for every frame of a
    run but the stamp, which is the first field of both (``timestamp``; ``header.stamp``). So a
    run serializes each layer's message once with rosbags, keeps the bytes before the cells as a
    prefix, and for every frame allocates one buffer, copies the prefix, writes the stamp at its
    place and lets the packing step write the cells straight into the rest. The writer thread
    then hands the buffer to mcap as it is: no serialization and no copy of the cells on it (the
    grid of a 400 x 400 corridor frame is 5.8 MB). The bytes are those rosbags' serializer
    gives, which the tests check for every layer and several geometries.
    """

    def __init__(self, template: RosMessage, typename: str, size: int) -> None:
        serialized = bytes(ros2_typestore().serialize_cdr(template, typename))
        prefix = serialized[: len(serialized) - size]
        if (
            not serialized.startswith(_LITTLE_ENDIAN_CDR)
            or prefix[-4:] != struct.pack("<I", size)
            or _STAMP.unpack_from(prefix, _STAMP_AT) != (0, 0)
        ):
            raise ValueError(f"{typename} does not end in its {size} bytes of cells")
        self.prefix = prefix
        self.size = size

    @classmethod
    def of_size(cls, empty: RosMessage, typename: str, size: int) -> CdrLayout:
        """The layout of ``empty`` (the message with no cells) holding ``size`` bytes of them.

        Cheaper than serializing a template with its cells, for a window's layout made
        at each frame: the cells are a ``uint8[]`` / ``int8[]`` that ends the message, so
        they add their bytes after the sequence's length and no padding.
        """
        layout = cls(empty, typename, 0)
        layout.prefix = layout.prefix[:-4] + struct.pack("<I", size)
        layout.size = size
        return layout

    def buffer(self, stamp_ns: int) -> tuple[memoryview, NDArray[np.uint8]]:
        """A fresh message stamped ``stamp_ns``, and the view its cells are packed into.

        Returns the whole message's bytes (for the writer) and a ``(size,)`` uint8 view
        of its cells, aligned to 64 bytes in memory.
        """
        head = len(self.prefix)
        block = np.empty(head + self.size + _ALIGN, np.uint8)
        lead = (-(block.ctypes.data + head)) % _ALIGN
        message = block[lead : lead + head + self.size]
        message[:head] = np.frombuffer(self.prefix, np.uint8)
        view = message.data
        _STAMP.pack_into(view, _STAMP_AT, stamp_ns // 10**9, stamp_ns % 10**9)
        return view, message[head:]
