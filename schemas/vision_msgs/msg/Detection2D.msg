# vision_msgs/msg/Detection2D (vision_msgs 4, ROS 2): one detection in an image.
std_msgs/Header header
vision_msgs/ObjectHypothesisWithPose[] results
vision_msgs/BoundingBox2D bbox
string id
