# Occlusion, sound from behind a wall, a person passing close to the robot, and a
# robot turning on the spot. 100 x 100 cells of 10 cm (origin (-5, -5)), 5 frames
# per second, 200 frames (40 s).
#
# The robot stands at (0, 0) and turns counter-clockwise at 9 deg/s (one full turn
# in 40 s, yaw 0 at t = 0); its 60 deg camera-like field of view sweeps the room.
# A wall stands east of it, x in [1.5, 1.65], y in [-2, 2].
#   hidden  stands behind the wall at (3.0, 0.5) and talks for t in [5, 35): it is
#           never in view (the wall hides it), but heard: the audio cone crosses
#           the wall (H on cells the camera cannot contradict).
#   passer  walks east along y = 0.6 from (-3.5, 0.6) at t = 0 to (1.2, 0.6) at
#           t = 12, passing 0.6 m from the robot (in view at close range around
#           t = 8.5 .. 9.8), stands in front of the wall until t = 20 (static from
#           t = 14: static_after 2 s), then walks north to (1.2, 4.0) by t = 26.
#           Silent.
#   watcher stands still at (0.0, 3.0) all along, silent. It is in the field of
#           view for t in about [6.7, 13.3], except while
#           the passer walks between it and the robot, t in about [8.4, 9.4]: the
#           ground truth's in_view flags show the occlusion.
#   vacuum  a robot vacuum (a moving object, radius 0.17 m, 0.1 m high) parked at
#           (-1.0, -3.2) since before the recording (a static object), drives
#           east from t = 30 to (2.2, -3.2) at t = 36 (a mobile object) and parks
#           again (static from t = 38). The turning robot keeps it in view for t
#           in about [25, 37]: a static object that starts to move.
name: occlusion
description: >-
  Turning robot; a talking person hidden behind a wall; a silent person passing
  close to the robot and stopping in front of the wall; a silent bystander; a
  parked robot vacuum that starts to move.
seed: 3
time:
  rate: 5.0
  frames: 200
  stamp_jitter: 0.01
map:
  rows: 100
  cols: 100
  resolution: 0.1
  origin: [-5.0, -5.0]
  obstacles:
    - rect: [1.5, -2.0, 1.65, 2.0]
    - rect: [-5.0, -5.0, 5.0, -4.85]
    - rect: [-5.0, 4.85, 5.0, 5.0]
    - rect: [-5.0, -4.85, -4.85, 4.85]
    - rect: [4.85, -4.85, 5.0, 4.85]
robot:
  tf_rate: 20.0
  poses:
    - {t: 0.0, x: 0.0, y: 0.0, yaw_deg: 0.0}
    - {t: 10.0, x: 0.0, y: 0.0, yaw_deg: 90.0}
    - {t: 20.0, x: 0.0, y: 0.0, yaw_deg: 180.0}
    - {t: 30.0, x: 0.0, y: 0.0, yaw_deg: 270.0}
    - {t: 40.0, x: 0.0, y: 0.0, yaw_deg: 360.0}
humans:
  - name: hidden
    radius: 0.2
    path:
      - {t: 0.0, x: 3.0, y: 0.5}
    talking: [[5.0, 35.0]]
  - name: passer
    radius: 0.2
    path:
      - {t: 0.0, x: -3.5, y: 0.6}
      - {t: 12.0, x: 1.2, y: 0.6}
      - {t: 20.0, x: 1.2, y: 0.6}
      - {t: 26.0, x: 1.2, y: 4.0}
  - name: watcher
    radius: 0.2
    path:
      - {t: 0.0, x: 0.0, y: 3.0}
objects:
  - name: vacuum
    radius: 0.17
    height: 0.1
    path:
      - {t: 30.0, x: -1.0, y: -3.2}
      - {t: 36.0, x: 2.2, y: -3.2}
sensors:
  depth:
    type: laser_scan
    frame: laser
    mount: {x: 0.1, y: 0.0, z: 0.3}
    fov_deg: 60.0
    beams: 241
    range_min: 0.05
    range_max: 8.0
    range_noise: 0.01
  detector:
    type: detection3d
    miss: 0.05
    position_noise: 0.05
  sound:
    frame: odas
    mount: {x: 0.0, y: 0.0, z: 0.5}
    bearing_noise_deg: 4.0
    candidates: 4
ground_truth:
  static_after: 2.0
