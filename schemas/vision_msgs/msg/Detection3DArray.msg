# vision_msgs/msg/Detection3DArray (vision_msgs 4, ROS 2).
std_msgs/Header header
vision_msgs/Detection3D[] detections
