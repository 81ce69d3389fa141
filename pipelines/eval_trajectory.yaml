mspipe: 1
description: Trajectory accuracy (ATE/RPE, TUM conventions) of a TUM-format estimate against ground truth
args:
  estimate: {default: ../../shared/data/trajectories/freiburg1_xyz-rgbdslam.txt, help: estimated trajectory (TUM format)}
  groundtruth: {default: ../../shared/data/trajectories/freiburg1_xyz-groundtruth.txt, help: ground truth (TUM format)}
  alignment: {default: se3, help: "none, se3 (stereo, RGB-D) or sim3 (monocular)"}
nodes:
  ate:
    type: eval.trajectory
    params: {estimate_file: "${estimate}", groundtruth_file: "${groundtruth}", alignment: "${alignment}"}
edges: []
