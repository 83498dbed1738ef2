# evlog_msgs/msg/FrameStats: what one frame of an evlog run did, summed over cells.
# `evlog process` writes one on /evlog/frame_stats per frame (the same figures as
# frames.csv); `evlog replay` reads the sensor-side ones back.

# stamp: the frame's stamp; frame_id: the grid's frame.
std_msgs/Header header

# Index of the frame in the run, from 0.
uint32 frame

# Conflict mass moved onto F by the perception rule, eq (2) (audio H, video F).
float64 conflict_eq2
# Believed free, now seen occupied: moved to the mobile part of the perception, eq (13).
float64 conflict_eq13
# Believed occupied, now seen free: moved to F, eq (14).
float64 conflict_eq14
# Mean of m(Theta) over the grid after the step.
float64 mean_ignorance

# What the sensor models made of the frame's readings.
uint32 depth_beams
uint32 invalid_ranges
uint32 no_return_ranges
uint32 detections_placed
uint32 detections_ignored
uint32 sound_sources_kept
uint32 sound_sources_ignored

# What reading the recording found wrong around the frame (evlog.measurements.FrameIssues):
# detections and sound sources of the frame's messages left out (non-finite, no pose,
# no depth), depth messages skipped since the previous frame, and 1 when more than
# sync.max_gap seconds passed since the previous frame / the depth sensor moved faster
# than sync.max_speed. Runs written before these fields existed read back as 0.
uint32 detections_dropped
uint32 sound_sources_dropped
uint32 skipped_before
uint32 time_gap
uint32 pose_jump
