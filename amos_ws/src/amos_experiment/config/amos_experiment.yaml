# Parameters of recorder_node (the experiment's recorder).
/**/recorder_node:
  ros__parameters:
    out_dir: ""             # where timeseries.csv and run.mcap go; empty = do not write
