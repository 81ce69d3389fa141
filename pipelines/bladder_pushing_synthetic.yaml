mspipe: 1
description: >-
  End-to-end bladder pushing (thesis 6.2.2, 7.4) on the synthetic pelvis: the scene's labelled pre-operative model
  at a seeded unknown pose (a turn about the vertical and a shift) -> the shipped network's labels per frame ->
  monocular SLAM with kinematic scale (the arm's measured camera poses; the map is metric, in the robot's world)
  and dynamic-feature filters -> the semantic map (outliers removed) -> label-aware ISS + FPFH + RANSAC global
  registration of the model onto the map, point-to-plane ICP -> the
  bladder apex (its highest vertex) and the push target in the robot's world -> target_registered -> the
  bladder-pushing machine (procedures/bladder_pushing.yaml) on the simulated RCM arm, the registered model as its
  collision model. The arm waits at its safe position while the map is built. Metrics: targets.bladder_apex_error_mm
  (the estimated apex against the scene's own apex), task.final_target_error_mm (tool tip against the true goal),
  task.outcome, task.duration_s, task.time_to_target_s (apex reached, from the first frame), accuracy.tre_rmse_mm.
  Artifacts: map.ply (SLAM map), registered.ply (the model in the world), transform.txt, tool_path.csv,
  transitions.csv, trajectory.tum, scene.png (model, map, tool path and apex, top and side views).
args:
  frames: {default: 150, help: "frames of the scene (30 per second) the map is built from (5 s)"}
  seed: {default: 1, help: "seed of the scene (texture, kinematic noise, instruments), the model's pose and the arm's error"}
  breathing: {default: false, help: "breathing deformation of the scene (eq. 7.1, 4 mm at 0.25 Hz)"}
  instruments: {default: 0, help: "moving instruments in the view"}
  filters: {default: "[]", help: "slam.orb dynamic-feature filters, e.g. [epipolar]"}
  mode: {default: monocular, help: "slam.orb mode: monocular (kinematic scale, the thesis's chain) or rgbd (the scene's rendered depth)"}
  breathing_model: {default: false, help: "slam.orb fits the breathing model and tracks with it (monocular: to rays from the arm's poses; first fit after 5 s: use frames >= 200)"}
  breathing_monocular_experimental: {default: false, help: "slam.orb runs breathing_model in monocular mode only with this (docs/medical-slam.md: it can diverge)"}
  use_labels: {default: true, help: "label-aware registration on the semantic map (labels from the network); false: label-blind"}
  frame_mask: {default: true, help: "slam.orb uses the generator's instrument mask (false: only the filters reject instrument features)"}
  max_yaw_deg: {default: 180, help: "the model's unknown turn about the vertical, uniform in +-max"}
  max_shift_mm: {default: 30, help: "the model's unknown shift, length uniform in [0, max]"}
  voxel_mm: {default: "3", help: "voxel size of the model and the map (mm); feature radii scale with it"}
  icp_mm: {default: "6", help: "ICP maximum correspondence distance (mm)"}
  noise_mm: {default: 1.0, help: "3-D RMS positioning error of the arm (mm)"}
  min_fitness: {default: 0.85, help: "target_registered needs this ICP fitness (share of map points within icp_mm of the model)"}
  max_tilt_deg: {default: 10, help: "target_registered needs the model's vertical within this of the world's (the patient lies on the table)"}
  max_target_mm: {default: 20, help: "target_registered needs the apex within this of a map point (the arm goes where the map has seen tissue)"}
  min_coverage: {default: 0.7, help: "target_registered needs this share of the map's footprint where the model's visible surface lies at the map's depth"}
  max_disagreement_mm: {default: 10, help: "target_registered needs the global and the ICP results this close (RMS over the model)"}
  max_scene_motion_mm: {default: 1.0, help: "target_registered needs the SLAM camera path and the arm's measured one to agree this closely once their noise is averaged out (RMS, mm): a rigid-scene map of moving tissue is not trusted"}
  max_error_mm: {default: 10, help: "quality gate on the tool's final error against the true goal (mm)"}
  global_init_file: {default: "", help: "skip the global search and start ICP from this 4x4 T_target_source (mm) file: a deliberately wrong start shows that the checks refuse a wrong registration"}
  expect_outcome: {default: success, help: "quality gate on the task's outcome (incomplete: the registration must be refused)"}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: ideal, frames: "${frames}", seed: "${seed}", breathing: "${breathing}", instruments: "${instruments}",
             tof: false, gt_points: 0}
  # Labels from the shipped network (never the generator's): each map point takes its most frequent label.
  segment:
    type: segmentation.semantic
    params: {model: "${MSPIPE_DATA}/models/surgical_unet.onnx",
             label_table: "${MSPIPE_DATA}/models/surgical_labels.txt"}
  slam:
    type: slam.orb
    params: {mode: "${mode}", parallel: false, seed: "${seed}", filters: "${filters}", use_frame_mask: "${frame_mask}",
             breathing_model: "${breathing_model}", breathing_monocular_experimental: "${breathing_monocular_experimental}"}
  # The pre-operative model: the scene's undeformed labelled mesh at an unknown pose.
  preop:
    type: tasks.displace_model
    params: {seed: "${seed}", max_yaw_deg: "${max_yaw_deg}", max_translation_mm: "${max_shift_mm}", unit: mm}
  model_pre:
    type: registration.preprocess
    params: {voxel_mm: "${voxel_mm}", normals: keep}
  # The map is sparse and carries a few badly triangulated points: a tighter outlier removal than a depth view's.
  map_pre:
    type: registration.preprocess
    params: {voxel_mm: "${voxel_mm}", normal_radius_mm: 9, viewpoint_mm: [0, -50, 160],
             outlier_neighbours: 10, outlier_std_ratio: 1.0}
  coarse:
    type: registration.global
    params: {voxel_mm: "${voxel_mm}", use_labels: "${use_labels}", seed: "${seed}", init_file: "${global_init_file}"}
  fine:
    type: registration.icp
    params: {method: point_to_plane, max_correspondence_mm: "${icp_mm}", partial_target: true}
  apply:
    type: registration.apply
    params: {transform_file: transform.txt, ply_file: registered.ply}
  accuracy:
    type: eval.registration
    params: {unit: mm}
  # The apex estimated on the registered model; its error against the true pose's apex.
  targets:
    type: tasks.targets
    params: {names: [bladder_apex], rules: [highest], labels: [bladder], unit: mm}
  # The scene's own apex in the world (its world-frame mesh, no registration): the ground truth of the arm's goals.
  truth:
    type: tasks.targets
    params: {names: [bladder_apex], rules: [highest], labels: [bladder], unit: m}
  # A registration is trusted only when it passes every plausibility check (plugins/tasks/registration_checks.hpp):
  # fitness, the model's tilt, the apex near a map point, the model's visible surface at the map's depth over the
  # map's footprint (seen from the endoscope's mean position in this scene, [0, -25, 85] mm), global and ICP
  # agreeing. Otherwise no target_registered: the arm stays at its safe position and the run ends incomplete
  # after timeout_s. The apex lies at the map's edge (9-16 mm from the nearest map point when registered right).
  registered:
    type: tasks.observe_registration
    params: {unit: mm, min_fitness: "${min_fitness}", max_tilt_deg: "${max_tilt_deg}",
             max_target_distance_mm: "${max_target_mm}", min_coverage: "${min_coverage}",
             viewpoint_mm: [0, -25, 85], max_disagreement_mm: "${max_disagreement_mm}",
             max_scene_motion_mm: "${max_scene_motion_mm}"}
  task:
    type: tasks.closed_loop
    params:
      procedure: ../procedures/bladder_pushing.yaml
      seed: "${seed}"
      position_noise_mm: "${noise_mm}"
      target_state: bladder_pushing/push_bladder/S1
      expect_outcome: "${expect_outcome}"
      max_final_error_mm: "${max_error_mm}"
      timeout_s: 60
      state_every: 10
  # scene.png: the registered model, the map, the tool's path and the apex (estimated and true), top and side views.
  plot:
    type: tasks.scene_plot
    params: {target: bladder_apex, title: "bladder pushing, seed ${seed}"}
edges:
  - scene.frames -> segment.frames
  - segment.frames -> slam.frames
  - scene.kinematics -> slam.kinematics
  - scene.mesh -> preop.mesh
  - preop.mesh -> model_pre.mesh
  - slam.map -> map_pre.cloud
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
  - fine.transform -> targets.transform
  - preop.mesh -> targets.model
  - preop.groundtruth -> targets.groundtruth
  - scene.mesh -> truth.model
  - fine.transform -> registered.transform
  - coarse.transform -> registered.global
  - targets.targets -> registered.targets
  - map_pre.cloud -> registered.map
  - model_pre.cloud -> registered.model
  - slam.trajectory -> registered.trajectory
  - slam.measured -> registered.measured
  - registered.events -> task.events
  - targets.targets -> task.targets
  - apply.mesh -> task.model
  - truth.targets -> task.groundtruth
  - apply.mesh -> plot.model
  - slam.map -> plot.map
  - task.robot -> plot.robot
  - targets.targets -> plot.targets
  - truth.targets -> plot.groundtruth
