# The scenario of section 5 of Labourey et al., "An evidential filter for indoor
# navigation of a mobile robot in dynamic environment": a robot standing still in
# the centre of a 50 x 50 grid of 20 cm cells, facing north, a wall partly in view,
# one person who talks, walks into view and in front of the wall, falls silent and
# stops. One frame per second (t = frame index), 26 frames (t = 0 .. 25).
#
# Geometry (map frame, metres): the robot stands at (0, 0), the centre of cell
# (row 25, col 25); cell (row, col) has its centre at (-5.0 + 0.2 col, -5.0 + 0.2 row).
# The field of view is 45 degrees about north (|bearing| <= 22.5 deg), the audio
# cone evlog draws around a bearing is 20 degrees (audio.cone, not part of the
# recording). The wall is a thin (10 cm) rectangle in the middle of row 40
# (y = 3.0) from x = -0.6 to x = 3.8: its part with x <= 1.24 is in view, the rest
# lies outside the field of view. It sits in the middle of its cells so that the
# laser's hits land within half a cell of the wall cells' centres (the spec's
# |r - z| <= res/2 test), and a person is a 5 cm disc: "one cell at a time".
#
# The person walks east along row 36 (y = 2.2) at one cell per second, standing on
# a cell centre at every whole second: at t = k it is at x = -1.8 + 0.2 k (col 16 + k)
# until t = 12, then it stands at x = 0.6 (row 36, col 28). It talks for t < 13.5
# (frames 0 .. 13) and is silent from frame 14 on.
#
# What each of the paper's instants shows, with the paper's parameters (gamma 0.4,
# delta_t 6, delta 0.5) and the spec's sensor model (video 0.9, audio 0.6):
#   t = 0  person at (-1.8, 2.2), bearing 39.3 deg left of north: outside the field
#          of view (22.5), talking. Its audio cone (29.3 .. 49.3 deg left) lies
#          entirely outside the view: {Hs,Hm}. The wall cells in view: {H,O} ->
#          {Hs,Hm,Os,Om}; free in the rest of the view; Theta elsewhere.
#   t = 5  person at (-0.8, 2.2), bearing 20.0 deg left: it entered the view at
#          t = 5 (at t = 4, x = -1.0 is at 24.4 deg, outside) and is still talking.
#          Its cell was seen free at t = 0..4, so it is Hm. Cells of the earlier
#          cones outside the view still hold {Hs,Hm} (discounting).
#   t = 9  person at (0.0, 2.2), straight ahead, in front of the wall, talking. The
#          cone (bearings -10 .. 10 deg) covers the wall for x in [-0.53, 0.53]
#          (cols 22 .. 27 of row 40) and the zone behind the wall: {Hs,Hm} behind
#          it; on the wall, occupied since t = 0 (more than 6 frames), {Hs}. The
#          rest of the wall in view is {Hs,Os} (staticity since t = 6).
#   t = 12 the person arrives at (0.6, 2.2), bearing 15.3 deg right, and stands
#          there (cell row 36, col 28) until the end.
#   t = 14 silent since frame 14, standing since t = 12: its cell has been occupied
#          3 frames, not enough for staticity ({Hs,Hm} by now, not Hs). The wall
#          cells that the cone covered in the last frames (x from about 0 to 1.1)
#          still hold {Hs}: the obstacle is not yet {H,O}-like all along.
#   t = 18 the person's cell reaches its 7th occupied frame: Hs from here on.
#   t = 25 the person's cell is Hs; the wall in view is {Hs,Os} again, except where
#          the person hides it: the cells behind the person (shadow towards
#          (0.8, 3.0)) have decayed to Theta since t = 12, "a zone of ignorance
#          behind the human".
# tests/simulate/test_paper_design.py checks these labels with evlog's sensor
# models and filter fed straight from the simulation; tests/test_golden_paper.py
# checks them through `evlog process` on paper.mcap.
# Ground truth: static_after 6 s, so the person is a static human from t = 18 on
# (the filter's Hs at the 7th consecutive occupied frame falls on the same frame).
name: paper
description: >-
  Labourey et al. section 5: robot still at the centre facing north, a wall partly
  in view, one person talking outside the view, walking into it and in front of
  the wall, falling silent, stopping and standing still.
seed: 5
time:
  rate: 1.0
  frames: 26
  start: 1700000000.0
  stamp_jitter: 0.002
map:
  frame: map
  rows: 50
  cols: 50
  resolution: 0.2
  origin: [-5.1, -5.1]
  obstacles:
    - rect: [-0.7, 2.95, 3.9, 3.05]
robot:
  frame: base_link
  tf_rate: 10.0
  poses:
    - {t: 0.0, x: 0.0, y: 0.0, yaw_deg: 90.0}
humans:
  - name: talker
    radius: 0.05
    height: 1.75
    path:
      # Walking already when the recording starts (else it would count as standing).
      - {t: -1.0, x: -2.0, y: 2.2}
      - {t: 12.0, x: 0.6, y: 2.2}
    talking: [[0.0, 13.5]]
sensors:
  depth:
    type: laser_scan
    topic: /scan
    frame: laser
    mount: {x: 0.0, y: 0.0, z: 0.3}
    fov_deg: 45.0
    beams: 181
    range_min: 0.05
    range_max: 8.0
  detector:
    type: detection3d
    topic: /humans
  sound:
    topic: /odas/ssl
    frame: odas
    mount: {x: 0.0, y: 0.0, z: 0.5}
    candidates: 1
    energy: [0.6, 0.9]
ground_truth:
  static_after: 6.0
