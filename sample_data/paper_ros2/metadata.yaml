rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 26101540718
  files:
  - duration:
      nanoseconds: 26101540718
    message_count: 359
    path: paper_ros2.db3
    starting_time:
      nanoseconds_since_epoch: 1699999999000000000
  message_count: 359
  relative_file_paths:
  - paper_ros2.db3
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1699999999000000000
  storage_identifier: sqlite3
  topics_with_message_count:
  - message_count: 1
    topic_metadata:
      name: /tf_static
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: 
        RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  - message_count: 1
    topic_metadata:
      name: /map
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: nav_msgs/msg/OccupancyGrid
      type_description_hash: 
        RIHS01_8d348150c12913a31ee0ec170fbf25089e4745d17035792a1ba94d6f0bc0cfc7
  - message_count: 253
    topic_metadata:
      name: /tf
      offered_qos_profiles: []
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: 
        RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  - message_count: 26
    topic_metadata:
      name: /scan
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/LaserScan
      type_description_hash: 
        RIHS01_64c191398013af96509d518dac71d5164f9382553fce5c1f8cca5be7924bd828
  - message_count: 26
    topic_metadata:
      name: /humans
      offered_qos_profiles: []
      serialization_format: cdr
      type: vision_msgs/msg/Detection3DArray
      type_description_hash: 
        RIHS01_793f5eab9595ac1c0da07873cc859db42eae51f0ee76056db8562515d830e018
  - message_count: 26
    topic_metadata:
      name: /odas/ssl
      offered_qos_profiles: []
      serialization_format: cdr
      type: odas_ros_msgs/msg/OdasSslArrayStamped
      type_description_hash: 
        RIHS01_a9df436ba26dcfed3ea7eb4fdfacd09062443ee01700789754233444cac3c92e
  - message_count: 26
    topic_metadata:
      name: /evlog/ground_truth
      offered_qos_profiles: []
      serialization_format: cdr
      type: evlog_msgs/msg/GroundTruth
      type_description_hash: 
        RIHS01_14f3bb57fcd0b8a7de271efa682ad82a7cf74d450af2a3c0c395e34c2866fa9f
  version: 9
