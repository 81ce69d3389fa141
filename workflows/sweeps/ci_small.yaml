# The sweep CI runs end to end (ctest sweep_ci_small): 2 configurations x 2 seeds
# of the rigid synthetic scene, short, monocular against RGB-D.
sweep: 1
name: ci_small
description: Rigid synthetic scene, 90 frames, monocular (kinematic scale) against RGB-D.
configurations:
  monocular: {pipeline: pipelines/synthetic_slam.yaml}
  rgbd: {pipeline: pipelines/synthetic_slam_rgbd.yaml}
set: {frames: 90}
seeds: [101, 102]
metrics:
  - {key: ate.ate_rmse_m, label: ATE RMSE (mm), scale: 1000, digits: 3}
  - {key: ate.tracked_fraction, label: frames tracked, digits: 3, better: higher}
  - {key: slam.keyframes, label: keyframes, digits: 0}
