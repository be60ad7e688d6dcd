# Parameters of preprocess_node (ros2 run amos_preprocess preprocess_node --ros-args --params-file THIS).
# The hysteresis network weights (weights.*) default to the designed values documented in the
# README; set them here to experiment.
/**/preprocess_node:
  ros__parameters:
    aw.raw_min: 0.0   # raw AW reading mapped onto 0
    aw.raw_max: 1.0   # raw AW reading mapped onto 1
    ir7.raw_min: 0.0
    ir7.raw_max: 1.0
