# foxglove_msgs/msg/Vector2 (ROS 2 layout).
float64 x
float64 y
