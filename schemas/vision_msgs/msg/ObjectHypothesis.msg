# vision_msgs/msg/ObjectHypothesis (vision_msgs 4, ROS 2): a class and its score.
string class_id
float64 score
