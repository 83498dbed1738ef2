# evlog check expectations for ../shared/real/corridor_odom_hokuyo.bag: a robot
# driving through a building with nobody annotated. The CSV holds no person on the
# grid, at the run's first and last stamps: the span is the whole run and no cell is
# kept away from a person, so static_mobile measures the walls the scans show.
people:
  csv: corridor_odom_hokuyo.no_people.csv   # t,x,y in odom (the run's frame)
expect:
  - metric: static_mobile
    max: 0.6
