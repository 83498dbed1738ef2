# vision_msgs/msg/Detection2DArray (vision_msgs 4, ROS 2).
std_msgs/Header header
vision_msgs/Detection2D[] detections
