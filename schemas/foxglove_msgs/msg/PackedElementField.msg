# foxglove_msgs/msg/PackedElementField (ROS 2 layout): one field of each packed
# element; little-endian numbers.
string name
uint32 offset

uint8 UNKNOWN=0
uint8 UINT8=1
uint8 INT8=2
uint8 UINT16=3
uint8 INT16=4
uint8 UINT32=5
uint8 INT32=6
uint8 FLOAT32=7
uint8 FLOAT64=8

uint8 type
