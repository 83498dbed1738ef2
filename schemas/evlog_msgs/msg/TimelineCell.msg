# evlog_msgs/msg/TimelineCell: one tracked cell of an evlog_msgs/Timeline.

# The cell: row = y index, col = x index from the grid's origin.
uint32 row
uint32 col

# The cell's centre in the grid's frame, in metres.
float64 x
float64 y

# Mass of each focal set named in Timeline.sets, in that order.
float32[] masses

# Bitmask over Theta (Hs=1, Hm=2, Os=4, Om=8, F=16) of the max-mass focal set.
uint8 label

# How long the cell has been occupied (staticity check, eq 16): frames with
# filter.decay per_frame, seconds with per_second.
float64 staticity_counter
