mspipe: 1
description: >-
  RGB-D SLAM on the synthetic endoscope with its rendered depth (rigid: no breathing, no instruments),
  scored against ground truth with a rigid alignment
args:
  frames: {default: 300, help: number of frames (30 per second)}
  seed: {default: 3, help: scene seed (runs are reproducible)}
  parallel: {default: false, help: "local mapping in its own thread (true) or inline, deterministic (false)"}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: ideal, frames: "${frames}", seed: "${seed}", instruments: 0, breathing: false, tof: false, gt_points: 0}
  slam: {type: slam.orb, params: {mode: rgbd, parallel: "${parallel}"}}
  ate: {type: eval.trajectory, params: {alignment: se3}}
edges:
  - scene.frames -> slam.frames
  - slam.trajectory -> ate.estimate
  - scene.groundtruth -> ate.groundtruth_poses
