mspipe: 1
description: >-
  Records the realistic synthetic scene (the default of sensors.synthetic_endoscope: real tissue texture when
  ../shared/data is found, tip light, camera effects, depth and kinematic noise, realistic instruments) with its
  ground truth; the kinematic error shows the drifting bias (docs/synthetic_scene.md)
args:
  frames: {default: 90, help: number of frames}
  seed: {default: 1, help: scene seed}
  stereo: {default: true, help: render the right image too}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {frames: "${frames}", seed: "${seed}", stereo: "${stereo}"}
  kinematics_error: {type: eval.trajectory, params: {alignment: none}}
  record: {type: sensors.record, params: {folder: synthetic}}
edges:
  - scene.kinematics -> kinematics_error.poses
  - scene.groundtruth -> kinematics_error.groundtruth_poses
  - scene.frames -> record.frames
  - scene.groundtruth -> record.poses
