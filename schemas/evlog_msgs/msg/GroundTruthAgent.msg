# evlog_msgs/msg/GroundTruthAgent: one person or moving object of a simulated scene
# at one frame (see GroundTruth.msg for the frame, the time and "static").

uint8 HUMAN=0
uint8 OBJECT=1

string name
uint8 kind
# The class the agent gives its cells: a GroundTruth class constant.
uint8 cell_class
# Centre in the map frame (metres) and the radius of its disc.
float64 x
float64 y
float64 radius
bool talking
# True when the centre is within the depth sensor's field of view and range and the
# depth sensor's line of sight to it meets this agent first.
bool in_view
