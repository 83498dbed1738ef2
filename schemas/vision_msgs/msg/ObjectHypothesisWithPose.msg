# vision_msgs/msg/ObjectHypothesisWithPose (vision_msgs 4, ROS 2).
vision_msgs/ObjectHypothesis hypothesis
geometry_msgs/PoseWithCovariance pose
