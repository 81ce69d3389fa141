mspipe: 1
description: >-
  The semantic map (thesis section 7.3, Fig. 7.8) on the synthetic pelvis: the shipped segmentation network labels
  every frame (segmentation.semantic, never the generator's labels) -> monocular SLAM with kinematic scale and the
  semantic filter on instruments -> each map point takes the label its observations see most often
  (semantic_map.ply in the Table 7.1 colours; the 'map' output carries the labels) -> label-aware ISS + FPFH +
  RANSAC registration of the labelled pre-operative model, at a seeded unknown pose, onto the semantic map, then
  point-to-plane ICP. Metrics: the map's label counts (slam.semantic_map.<label>), the map's labels against the
  scene's labelled mesh (labels.agreement, labels.precision.<label>), the registration error against the model's
  true pose (accuracy.*), and the trajectory's ATE (ate).
args:
  frames: {default: 150, help: "frames (30 per second)"}
  seed: {default: 1, help: "scene seed (texture, instruments, kinematic noise) and the model's unknown pose"}
  instruments: {default: 2, help: moving instruments in the view}
  filters: {default: "semantic", help: "dynamic-feature filters: a comma-separated list, or none"}
  use_labels: {default: true, help: "label-aware registration (correspondences within the same structure)"}
  max_yaw_deg: {default: 180, help: "the model's unknown turn about the vertical, uniform in +-max"}
  max_shift_mm: {default: 30, help: "the model's unknown shift, length uniform in [0, max]"}
  voxel_mm: {default: "3", help: "voxel size of the model and the map (mm)"}
  fail_above_mm: {default: 10, help: "quality gate on the registration's target error (mm)"}
  min_label_agreement: {default: 0.8, help: "quality gate on the map labels' agreement with the scene's labelled mesh"}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: ideal, frames: "${frames}", seed: "${seed}", instruments: "${instruments}", tof: false, gt_points: 0}
  segment:
    type: segmentation.semantic
    params: {model: "${MSPIPE_DATA}/models/surgical_unet.onnx",
             label_table: "${MSPIPE_DATA}/models/surgical_labels.txt"}
  slam:
    type: slam.orb
    params: {mode: monocular, parallel: false, seed: "${seed}", use_frame_mask: false, filters: ["${filters}"],
             filter_params: [semantic.use_mask=false]}
  ate: {type: eval.trajectory, params: {alignment: se3}}
  preop:
    type: tasks.displace_model
    params: {seed: "${seed}", max_yaw_deg: "${max_yaw_deg}", max_translation_mm: "${max_shift_mm}", unit: mm}
  model_pre:
    type: registration.preprocess
    params: {voxel_mm: "${voxel_mm}", normals: keep}
  map_pre:
    type: registration.preprocess
    params: {voxel_mm: "${voxel_mm}", normal_radius_mm: 9, viewpoint_mm: [0, -50, 160],
             outlier_neighbours: 10, outlier_std_ratio: 1.0}
  coarse:
    type: registration.global
    params: {voxel_mm: "${voxel_mm}", use_labels: "${use_labels}", seed: "${seed}"}
  fine:
    type: registration.icp
    params: {method: point_to_plane, max_correspondence_mm: 6, partial_target: true}
  apply:
    type: registration.apply
    params: {transform_file: transform.txt, ply_file: registered.ply}
  # The semantic map's labels against the scene's labelled mesh at the same place (its ground truth).
  labels:
    type: eval.label_agreement
    params: {max_distance_mm: 3, min_agreement: "${min_label_agreement}"}
  accuracy:
    type: eval.registration
    params: {unit: mm, fail_above: "${fail_above_mm}"}
edges:
  - scene.frames -> segment.frames
  - segment.frames -> slam.frames
  - scene.kinematics -> slam.kinematics
  - slam.trajectory -> ate.estimate
  - scene.groundtruth -> ate.groundtruth_poses
  - scene.mesh -> preop.mesh
  - preop.mesh -> model_pre.mesh
  - slam.map -> map_pre.cloud
  - slam.map -> labels.cloud
  - scene.mesh -> labels.model
  - model_pre.cloud -> coarse.source
  - map_pre.cloud -> coarse.target
  - model_pre.cloud -> fine.source
  - map_pre.cloud -> fine.target
  - coarse.transform -> fine.init
  - fine.transform -> apply.transform
  - preop.mesh -> apply.mesh
  - fine.transform -> accuracy.transform
  - preop.groundtruth -> accuracy.groundtruth
  - preop.mesh -> accuracy.model
