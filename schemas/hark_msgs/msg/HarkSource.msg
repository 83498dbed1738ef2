# hark_msgs/msg/HarkSource: the sources localized by HARK in one frame.
std_msgs/Header header
int32 count
int32 exist_src_num
hark_msgs/HarkSourceVal[] src
