# evlog check expectations for ../shared/real/leg_benchmark_moving.bag (Leigh et al.'s
# leg-tracker benchmark, a robot moving among walking people, hand-annotated people
# on /ground_truth_people_tracks). The bounds hold for spec 1.1's model on a run made
# as docs/export_check.md, "Checks against annotated people", shows; they are floors
# and ceilings a few points off the measured figures, not targets.
people:
  topic: /ground_truth_people_tracks   # leg_tracker/msg/Person: no header; taken to be
                                       # in the laser's frame (left_laser), at log time
  radius: 0.3                          # metres around each annotated position
expect:
  - metric: people_mobile
    min: 0.75
  - metric: control_mobile
    max: 0.25
  - metric: static_mobile
    max: 0.85
