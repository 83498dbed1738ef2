# The benchmark recording: a robot driving down a corridor and turning to look
# into a lounge, with two people and noisy sensors. 400 x 400 cells of 5 cm
# (20 m x 20 m, origin at (0, 0)), 10 frames per second, 600 frames (60 s).
#
# Layout (map frame, metres): a corridor along x for y in [8.5, 11.5], walls 15 cm
# thick; a door in the south wall (x in [6, 7]); the north wall opens on a lounge
# for x in [10, 16]; a sofa in the lounge at x in [11.8, 13.2], y in [13.0, 13.4].
#
# Robot (odom chain map -> odom -> base_link, odom offset by a small fixed
# correction): drives east along y = 10 from x = 1.5 (t = 0) to x = 13.5 (t = 45),
# then turns on the spot to face north (t = 50) and looks into the lounge.
#
# People:
#   sitter  sits silently at (13.6, 13.7), behind the sofa's east end, the whole
#           time: a static human from frame 0 (it has sat there since before the
#           recording). The sofa hides it from the west part of the corridor; it
#           comes into view when the robot is east of x ~ 11.5 and the line of
#           sight passes the sofa's end.
#   walker  walks west along y = 9.3 from x = 18.5 (t = 0), passing 0.7 m beside
#           the robot at t ~ 16 (x ~ 5.8), to the corridor's west end (t = 21.6),
#           waits 4 s, comes back east along y = 10.7 (passing the robot from
#           behind), enters the lounge and stands at (11.5, 12.8) from t = 44.
#           It talks (on the phone) for t in [0, 30) and [38, 55).
# Noise: laser 2 cm, 1 % dropouts; detector misses 15 %, 0.1 false alarms per
# frame, 8 cm position noise; sound 8 deg bearing noise, 20 % misses, 0.05 loud
# false directions per frame, 4 candidates per message; 5 ms stamp jitter.
# Ground truth: static after 2 s without moving.
name: corridor
description: >-
  Moving robot in a corridor, one person sitting silently behind a sofa, one
  walking and talking past the robot; noisy sensors; 400 x 400 cells at 5 cm,
  10 Hz, 600 frames.
seed: 11
time:
  rate: 10.0
  frames: 600
  stamp_jitter: 0.005
map:
  rows: 400
  cols: 400
  resolution: 0.05
  origin: [0.0, 0.0]
  obstacles:
    - rect: [0.0, 8.35, 6.0, 8.5]       # south wall, west of the door
    - rect: [7.0, 8.35, 20.0, 8.5]      # south wall, east of the door
    - rect: [0.0, 11.5, 10.0, 11.65]    # north wall, west of the lounge
    - rect: [16.0, 11.5, 20.0, 11.65]   # north wall, east of the lounge
    - rect: [0.0, 8.5, 0.15, 11.5]      # west end
    - rect: [19.85, 8.5, 20.0, 11.5]    # east end
    - rect: [9.85, 11.65, 10.0, 20.0]   # lounge, west wall
    - rect: [16.0, 11.65, 16.15, 20.0]  # lounge, east wall
    - rect: [10.0, 19.85, 16.0, 20.0]   # lounge, north wall
    - rect: [3.0, 0.0, 3.15, 8.35]      # rooms south of the corridor
    - rect: [10.0, 0.0, 10.15, 8.35]
    - rect: [11.8, 13.0, 13.2, 13.4]    # the sofa
    - rect: [15.2, 17.0, 15.9, 19.0]    # a bookcase
robot:
  frame: base_link
  odom_frame: odom
  odom_offset: {x: 0.12, y: -0.05, yaw_deg: 1.5}
  tf_rate: 20.0
  poses:
    - {t: 0.0, x: 1.5, y: 10.0, yaw_deg: 0.0}
    - {t: 45.0, x: 13.5, y: 10.0, yaw_deg: 0.0}
    - {t: 50.0, x: 13.5, y: 10.0, yaw_deg: 90.0}
humans:
  - name: sitter
    radius: 0.25
    height: 1.3
    path:
      - {t: 0.0, x: 13.6, y: 13.7}
  - name: walker
    radius: 0.25
    height: 1.75
    path:
      - {t: -1.0, x: 19.3, y: 9.3}  # already walking when the recording starts
      - {t: 0.0, x: 18.5, y: 9.3}
      - {t: 21.6, x: 1.2, y: 9.3}
      - {t: 25.6, x: 1.2, y: 9.3}
      - {t: 27.6, x: 1.2, y: 10.7}
      - {t: 40.0, x: 11.0, y: 10.7}
      - {t: 44.0, x: 11.5, y: 12.8}
    talking: [[0.0, 30.0], [38.0, 55.0]]
sensors:
  depth:
    type: laser_scan
    topic: /scan
    frame: base_laser
    mount: {x: 0.2, y: 0.0, z: 0.25}
    fov_deg: 270.0
    beams: 541
    range_min: 0.1
    range_max: 10.0
    range_noise: 0.02
    dropout: 0.01
  detector:
    type: detection3d
    topic: /people/detections
    fov_deg: 90.0
    range_max: 8.0
    miss: 0.15
    false_alarms: 0.1
    position_noise: 0.08
  sound:
    topic: /odas/ssl
    frame: odas
    mount: {x: 0.0, y: 0.0, z: 0.6}
    bearing_noise_deg: 8.0
    miss: 0.2
    false_alarms: 0.05
    candidates: 4
ground_truth:
  static_after: 2.0
