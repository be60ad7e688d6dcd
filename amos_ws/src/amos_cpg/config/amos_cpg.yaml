# Parameters of cpg_node. Gait amplitudes and offsets (gait.*, radians) default to the values
# documented in the README; set them here to experiment.
/**/cpg_node:
  ros__parameters:
    profile: escape        # escape (default: the behaviour the paper describes) or paper (as printed)
    i1: .nan               # input overrides; .nan = driven by v through the profile
    i2: .nan
    i3: .nan
    i4: .nan
    i5: .nan
