# vision_msgs/msg/Pose2D (vision_msgs 4, ROS 2): a pixel position and a rotation
# in radians, counter-clockwise.
vision_msgs/Point2D position
float64 theta
