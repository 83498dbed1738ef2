# foxglove_msgs/msg/Grid (ROS 2 layout): a 2D grid of packed cells, row-major
# (y-major), positioned in the x-y plane of `pose` in `frame_id`.
builtin_interfaces/Time timestamp
string frame_id
geometry_msgs/Pose pose
uint32 column_count
foxglove_msgs/Vector2 cell_size
uint32 row_stride
uint32 cell_stride
foxglove_msgs/PackedElementField[] fields
uint8[] data
