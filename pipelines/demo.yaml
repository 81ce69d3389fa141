mspipe: 1
description: >-
  Demo on the built-in synthetic endoscopic scene: a stereo endoscope pivoting about its remote centre of
  motion over breathing tissue with two instruments; the ToF depth is coloured from both cameras
  (occlusion-aware), the robot's kinematic camera poses are scored against ground truth, and the
  sequence is recorded to disk
args:
  frames: {default: 150, help: number of frames (30 per second)}
  seed: {default: 7, help: scene seed (runs are reproducible)}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params:
      realism: ideal  # the scene of before issue 21: figures and bounds rely on it
      frames: "${frames}"
      seed: "${seed}"
      stereo: true
      instruments: 2
      breathing: true
      kinematic_translation_std_m: 0.001
  fusion: {type: sensors.tof_stereo_fusion}
  kinematics_error: {type: eval.trajectory, params: {alignment: none, plot_file: kinematics_vs_groundtruth.png}}
  record: {type: sensors.record, params: {folder: synthetic}}
edges:
  - scene.tof -> fusion.tof
  - scene.frames -> fusion.stereo
  - scene.kinematics -> kinematics_error.poses
  - scene.groundtruth -> kinematics_error.groundtruth_poses
  - scene.frames -> record.frames
  - scene.groundtruth -> record.poses
