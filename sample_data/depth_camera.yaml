# A depth camera instead of a laser: sensor_msgs/Image (16UC1, millimetres) with
# CameraInfo, and person detections as vision_msgs/Detection2DArray boxes in the
# camera's pixels, so that those adapters get exercised. 80 x 80 cells of 10 cm
# (origin (-4, -4)), 10 frames per second, 100 frames (10 s).
#
# The robot drives north from (0, -2) to (0, 0) over 10 s with an RGB-D camera
# (86 deg horizontal opening, 160 x 120 pixels, 0.3 .. 6 m) mounted 0.15 m ahead
# at 0.8 m height; images are stamped in camera_depth_optical_frame, a child of
# camera_link on /tf_static. A table stands at x in [-1.0, 0.0], y in [1.5, 2.0];
# a wall closes the room to the north at y = 3.
#   crosser walks west to east along y = 1.0 from (-2.5, 1.0) to (2.5, 1.0) over
#           t = 0 .. 10, talking for t in [2, 8); in view until t ~ 7.5, when it
#           leaves the image on the right.
name: depth_camera
description: >-
  Depth Image + CameraInfo and Detection2DArray instead of LaserScan and
  Detection3DArray: a robot driving towards a table while a person crosses.
seed: 2
time:
  rate: 10.0
  frames: 100
  stamp_jitter: 0.003
map:
  rows: 80
  cols: 80
  resolution: 0.1
  origin: [-4.0, -4.0]
  obstacles:
    - rect: [-1.0, 1.5, 0.0, 2.0]
    - rect: [-4.0, 3.0, 4.0, 3.15]
robot:
  poses:
    - {t: 0.0, x: 0.0, y: -2.0, yaw_deg: 90.0}
    - {t: 10.0, x: 0.0, y: 0.0, yaw_deg: 90.0}
humans:
  - name: crosser
    radius: 0.2
    path:
      - {t: 0.0, x: -2.5, y: 1.0}
      - {t: 10.0, x: 2.5, y: 1.0}
    talking: [[2.0, 8.0]]
sensors:
  depth:
    type: depth_image
    topic: /camera/depth/image_rect_raw
    info_topic: /camera/depth/camera_info
    frame: camera_link
    optical_frame: camera_depth_optical_frame
    mount: {x: 0.15, y: 0.0, z: 0.8}
    fov_deg: 86.0
    width: 160
    height: 120
    encoding: 16UC1
    range_min: 0.3
    range_max: 6.0
    range_noise: 0.01
  detector:
    type: detection2d
    topic: /camera/color/detections
    miss: 0.05
    position_noise: 0.03
  sound:
    frame: odas
    mount: {x: 0.0, y: 0.0, z: 0.5}
    bearing_noise_deg: 5.0
    candidates: 2
ground_truth:
  static_after: 1.0
