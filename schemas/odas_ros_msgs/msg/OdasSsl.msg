# odas_ros_msgs/msg/OdasSsl (ROS 2): one sound source localization potential, a
# unit direction (x, y, z) in the array's frame and its energy e in [0, 1].
# The ROS 1 package odas_ros names the energy E (rosidl forbids upper case).
float64 x
float64 y
float64 z
float64 e
