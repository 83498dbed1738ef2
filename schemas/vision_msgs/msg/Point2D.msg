# vision_msgs/msg/Point2D (vision_msgs 4, ROS 2): a point in pixels,
# x to the right and y down as in sensor_msgs/Image.
float64 x
float64 y
