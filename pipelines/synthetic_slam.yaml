mspipe: 1
description: >-
  Monocular SLAM with kinematic scale (thesis eq. 6.3, refined with every tracked frame) on the synthetic
  endoscope (rigid: no breathing, no instruments); the trajectory is in the robot's world frame, scored
  against ground truth with a rigid (metric) alignment (ate) and with a similarity one (ate_sim3: its scale
  is the residual scale error)
args:
  frames: {default: 300, help: number of frames (30 per second)}
  seed: {default: 3, help: scene seed (runs are reproducible)}
  parallel: {default: false, help: "local mapping in its own thread (true) or inline, deterministic (false)"}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: ideal, frames: "${frames}", seed: "${seed}", instruments: 0, breathing: false, tof: false, gt_points: 0}
  slam: {type: slam.orb, params: {mode: monocular, parallel: "${parallel}"}}
  ate: {type: eval.trajectory, params: {alignment: se3}}
  ate_sim3: {type: eval.trajectory, params: {alignment: sim3, aligned_file: aligned_sim3.tum, plot_file: trajectory_sim3.png}}
edges:
  - scene.frames -> slam.frames
  - scene.kinematics -> slam.kinematics
  - slam.trajectory -> ate.estimate
  - scene.groundtruth -> ate.groundtruth_poses
  - slam.trajectory -> ate_sim3.estimate
  - scene.groundtruth -> ate_sim3.groundtruth_poses
