# tf2_msgs/msg/TFMessage: the ROS 1 noetic typestore of rosbags lacks it; the
# ROS 2 typestores hold the same definition.
geometry_msgs/TransformStamped[] transforms
