# hark_msgs/msg/HarkSourceVal: one localized source; position in the array's
# frame, azimuth and elevation in degrees, power as HARK's MUSIC spectrum value.
int32 id
float32 power
float32 x
float32 y
float32 z
float32 azimuth
float32 elevation
