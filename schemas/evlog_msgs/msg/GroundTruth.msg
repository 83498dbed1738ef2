# evlog_msgs/msg/GroundTruth: the true class of every cell of a simulated scene at
# one frame. Written by `evlog simulate` (topic /evlog/ground_truth by default), one
# message per frame.
#
# Time: header.stamp is the frame's true time, when every simulated sensor measured.
# The sensors' own header stamps scatter around it by the scenario's stamp jitter
# and are logged later by their latency. `frame` is the frame's index from 0, the
# same as the index of the depth message that opens the frame.
#
# Grid: `rows` x `cols` cells of `resolution` metres in header.frame_id (the map
# frame; the same grid as the recording's /map), in the nav_msgs/OccupancyGrid
# convention: cell (row, col) covers x in origin_x + [col, col + 1) * resolution and
# y in origin_y + [row, row + 1) * resolution; axis-aligned, row-major.
#
# Classes, one element of the filter's frame Theta per cell (the constants below):
# the static map's obstacles are STATIC_OBJECT; a person or moving object takes the
# cells whose centre lies in its disc (radius in `agents`), and always the cell of
# its centre; where a person and an object share a cell, the cell is human.
# Static or mobile: an agent is static when it has stayed within `motion_tolerance`
# metres of its current position during the last `static_after` seconds (an agent
# standing at its first waypoint has stood there since before the recording began),
# otherwise mobile. The filter's staticity check is comparable when static_after
# equals filter.delta_t frames (or seconds, with decay: per_second).
#
# Encoding: the runs of equal non-free class in row-major order (a run may go on
# across the end of a row). Run i covers the flat indices run_starts[i] ..
# run_starts[i] + run_lengths[i] - 1 (flat index = row * cols + col) and holds class
# run_classes[i]; starts strictly increase and runs never overlap; a cell in no run
# is FREE. Decoding:
#   flat = zeros(rows * cols, uint8); flat[s : s + n] = c for each run (s, n, c);
#   classes = flat.reshape(rows, cols)

uint8 FREE=0
uint8 STATIC_HUMAN=1
uint8 MOBILE_HUMAN=2
uint8 STATIC_OBJECT=3
uint8 MOBILE_OBJECT=4

std_msgs/Header header
uint32 frame
uint32 rows
uint32 cols
float64 resolution
float64 origin_x
float64 origin_y
float64 static_after
float64 motion_tolerance
uint32[] run_starts
uint32[] run_lengths
uint8[] run_classes
evlog_msgs/GroundTruthAgent[] agents
