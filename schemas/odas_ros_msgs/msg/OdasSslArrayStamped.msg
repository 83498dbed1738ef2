# odas_ros_msgs/msg/OdasSslArrayStamped: the localization potentials of one frame.
std_msgs/Header header
odas_ros_msgs/OdasSsl[] sources
