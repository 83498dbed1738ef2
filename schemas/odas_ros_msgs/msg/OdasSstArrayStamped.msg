# odas_ros_msgs/msg/OdasSstArrayStamped: the tracked sources of one frame.
std_msgs/Header header
odas_ros_msgs/OdasSst[] sources
