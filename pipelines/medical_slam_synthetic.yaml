mspipe: 1
description: >-
  Medical SLAM on the synthetic pelvis (thesis chapter 7): monocular SLAM with kinematic scale on a scene with
  moving instruments and optionally breathing, with dynamic-feature filters chosen by name. The frames' labels
  come from the shipped segmentation network (segmentation.semantic), never from the generator, and the
  generator's instrument mask is not given to the SLAM (use_frame_mask: false), so 'none' is an honest
  unfiltered baseline. Ends in eval.trajectory nodes 'ate' (se3, metric) and 'ate_sim3' on the final
  trajectory, and 'ate_online' (se3) on the poses as they were tracked, frame by frame (what a robot acting
  during the run gets: before the end-of-run corrections).
args:
  realism: {default: ideal, help: "the scene: ideal (the tuned figures of docs/medical-slam.md) or realistic (docs/synthetic_scene.md)"}
  init_max_motions: {default: 3, help: "monocular initialisation: rigid motions separated between the two views (1: one H/F RANSAC)"}
  frames: {default: 300, help: number of frames (30 per second)}
  seed: {default: 3, help: scene seed}
  instruments: {default: 2, help: moving instruments in the view}
  instrument_spread: {default: 1.0, help: "scales the tips' distance from the view's midline (below 1: nearer its centre)"}
  instrument_clearance_m: {default: 0.008, help: "lowest mean height of the instrument tips above the tissue (m): higher covers more of the view"}
  breathing: {default: false, help: "breathing deformation (eq. 7.1, breathing_amplitude_m at breathing_rate_hz)"}
  breathing_rate_hz: {default: 0.25, help: "breathing rate (Hz): 0.25 is 15 breaths per minute"}
  breathing_amplitude_m: {default: 0.004, help: "breathing amplitude a (m), in the abdomen (less towards the walls)"}
  breathing_model: {default: false, help: "fit the breathing-motion model while tracking and track/map with it (monocular: fitted to rays from the arm's poses)"}
  breathing_monocular_experimental: {default: false, help: "slam.orb runs breathing_model in monocular mode only with this (docs/medical-slam.md: it can diverge)"}
  mode: {default: monocular, help: "slam.orb mode: monocular (kinematic scale), stereo (needs stereo=true) or rgbd (the scene's rendered depth)"}
  stereo: {default: false, help: "render the right image too (mode stereo; with realism realistic also set lens_distortion=false)"}
  lens_distortion: {default: true, help: "realistic scene: the lens's distortion (false: a rectified pair, which mode stereo needs)"}
  filters: {default: "epipolar,semantic", help: "dynamic-feature filters: a comma-separated list (epipolar, reprojection, appearance, semantic, flow), or none"}
  combination: {default: union, help: "union, intersection (DS-SLAM) or prior"}
  filter_params: {default: "[semantic.use_mask=false]", help: "FILTER.PARAM=VALUE list"}
  max_ate_m: {default: 0.00027, help: "quality gate on the metric ATE (m): 1.5 x the static scene's 0.18 mm (docs/medical-slam.md)"}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: "${realism}", frames: "${frames}", seed: "${seed}", instruments: "${instruments}",
             instrument_clearance_m: "${instrument_clearance_m}", instrument_spread: "${instrument_spread}", breathing: "${breathing}", stereo: "${stereo}", lens_distortion: "${lens_distortion}",
             breathing_rate_hz: "${breathing_rate_hz}", breathing_amplitude_m: "${breathing_amplitude_m}",
             tof: false, gt_points: 0}
  segment:
    type: segmentation.semantic
    params: {model: "${MSPIPE_DATA}/models/surgical_unet.onnx",
             label_table: "${MSPIPE_DATA}/models/surgical_labels.txt"}
  slam:
    type: slam.orb
    params: {mode: "${mode}", parallel: false, use_frame_mask: false, filters: ["${filters}"],
             init_max_motions: "${init_max_motions}",
             breathing_model: "${breathing_model}", breathing_monocular_experimental: "${breathing_monocular_experimental}",
             filter_combination: "${combination}", filter_params: "${filter_params}"}
  ate: {type: eval.trajectory, params: {alignment: se3, fail_above: "${max_ate_m}"}}
  ate_sim3: {type: eval.trajectory, params: {alignment: sim3, aligned_file: aligned_sim3.tum, plot_file: trajectory_sim3.png}}
  ate_online: {type: eval.trajectory, params: {alignment: se3, aligned_file: aligned_online.tum, plot_file: trajectory_online.png}}
edges:
  - scene.frames -> segment.frames
  - segment.frames -> slam.frames
  - scene.kinematics -> slam.kinematics
  - slam.trajectory -> ate.estimate
  - scene.groundtruth -> ate.groundtruth_poses
  - slam.trajectory -> ate_sim3.estimate
  - scene.groundtruth -> ate_sim3.groundtruth_poses
  - slam.poses -> ate_online.poses
  - scene.groundtruth -> ate_online.groundtruth_poses
