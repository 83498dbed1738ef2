# vision_msgs/msg/BoundingBox2D (vision_msgs 4, ROS 2): a box in pixels, centre and size.
vision_msgs/Pose2D center
float64 size_x
float64 size_y
