# evlog_msgs/msg/Timeline: the filter's estimate in the tracked cells at one frame.
# `evlog process` writes one on /evlog/timeline per frame, for the cells chosen
# with --cell ROW,COL / --point X,Y or the config's timeline section.

# stamp: the frame's stamp (its depth message's header stamp);
# frame_id: the grid's frame.
std_msgs/Header header

# Index of the frame in the run, from 0 (every frame the filter saw).
uint32 frame

# Canonical names of the focal sets, in the order of every cell's masses
# (e.g. Hs, Hm, Hs+Hm, Hs+Os, Hm+Om, Hs+Hm+Os+Om, F, Theta).
string[] sets

evlog_msgs/TimelineCell[] cells
