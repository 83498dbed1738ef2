# vision_msgs/msg/BoundingBox3D (vision_msgs 4, ROS 2): a box in metres, centre pose and size.
geometry_msgs/Pose center
geometry_msgs/Vector3 size
