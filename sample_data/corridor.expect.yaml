# evlog check expectations for corridor.mcap (see corridor.yaml: a robot driving
# east along y = 10 from x = 1.5 to 13.5, then facing north into a lounge; walker
# walks and talks, then stands at (11.5, 12.8) from t = 44; sitter sits behind the
# sofa at (13.6, 13.7); noisy sensors). 10 frames per second: time t is frame 10 t.
#
#   evlog process sample_data/corridor.mcap -o out/corridor.run.mcap
#   evlog check out/corridor.run.mcap --expect sample_data/corridor.expect.yaml
recording: corridor.mcap
expect:
  - name: "t=10: the corridor ahead of the robot is free"
    time: 10
    region: {x: [8.0, 12.0], y: [9.5, 10.5]}
    decision: free
    count: {min: 1500}
  - name: "t=16: the walker passing beside the robot is decided human"
    time: 16
    region: {x: [5.3, 6.3], y: [9.0, 9.6]}
    decision: human
    count: {min: 1}
  - name: "t=16: the walker passing beside the robot is seen mobile"
    time: 16
    region: {x: [5.3, 6.3], y: [9.0, 9.6]}
    label: [Hm, Hm+Om]
    count: {min: 1}
  - name: "t=20: the corridor's south wall ahead is occupied"
    time: 20
    region: {x: [8.0, 10.0], y: [8.3, 8.55]}
    label: [Hs+Hm+Os+Om, Hs+Os]
    count: {min: 5}
  - name: "t=55: the walker standing in the lounge is Hs"
    time: 55
    region: {x: [11.2, 11.8], y: [12.5, 13.1]}
    label: Hs
    count: {min: 1}
  - name: "t=58: the sitter behind the sofa is decided human"
    time: 58
    region: {x: [13.3, 13.9], y: [13.4, 14.0]}
    decision: human
    count: {min: 1}
  # Against the ground truth.
  - name: nearly every cell decided free is free
    metric: precision
    class: free
    min: 0.99
  - name: most free cells the filter decides on are decided free
    metric: recall
    class: free
    cells: decided
    min: 0.7
  - name: people are decided human within 2 frames of coming into view
    metric: detection_delay
    max_frames: 2
  - name: the walker, once standing in view, becomes Hs within 2.5 s
    # (the sitter does not: its detections, 15 % missed and 8 cm noisy on 5 cm
    # cells, keep resetting the staticity counter; it takes about 20 s)
    metric: time_to_static
    agent: walker
    max_seconds: 2.5
