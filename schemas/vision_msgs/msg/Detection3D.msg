# vision_msgs/msg/Detection3D (vision_msgs 4, ROS 2): one detection in space.
std_msgs/Header header
vision_msgs/ObjectHypothesisWithPose[] results
vision_msgs/BoundingBox3D bbox
string id
