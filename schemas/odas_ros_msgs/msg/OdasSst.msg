# odas_ros_msgs/msg/OdasSst: one tracked sound source, its id, a unit direction
# (x, y, z) in the array's frame and its activity in [0, 1].
int64 id
float64 x
float64 y
float64 z
float64 activity
