mspipe: 1
description: >-
  Registers the synthetic scene's labelled pre-operative model onto a partial, noisy view of the same scene (a depth
  frame back-projected, instruments masked out, Gaussian noise added) without an initial guess: ISS + FPFH +
  label-aware matching + RANSAC + SVD, then point-to-plane ICP; measures rotation, translation and target
  registration errors against the scene's ground-truth camera pose; writes transform.txt and registered.ply
args:
  frames: {default: "1", help: "frames rendered; each one's view is registered (metrics: the last one)"}
  seed: {default: "1", help: "seed of the scene (instruments) and of the view's noise"}
  noise_mm: {default: "1", help: "Gaussian noise added to the view, mm per coordinate"}
  voxel_mm: {default: "3", help: "voxel size of both clouds (mm); the feature and ICP radii scale with it"}
  normal_mm: {default: "9", help: "normal estimation radius (mm), 3 x voxel"}
  smoothing_mm: {default: "6", help: "MLS smoothing radius of the noisy view (mm), 2 x voxel; 0: none"}
  icp_mm: {default: "6", help: "ICP maximum correspondence distance (mm), 2 x voxel"}
  use_labels: {default: "true", help: "label-aware matching: correspondences only within the same structure"}
  fail_above_mm: {default: "2", help: "quality gate on the TRE (mm)"}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: ideal, frames: "${frames}", seed: "${seed}", tof: false, gt_points: 0}
  view:
    type: registration.depth_to_cloud
    params: {stride: 2, noise_mm: "${noise_mm}", seed: "${seed}", use_mask: true, output_unit: mm, pose_unit: m}
  model_pre:
    type: registration.preprocess
    params: {voxel_mm: "${voxel_mm}", normal_radius_mm: "${normal_mm}", viewpoint_mm: [0, 0, 1000]}
  view_pre:
    type: registration.preprocess
    params: {voxel_mm: "${voxel_mm}", normal_radius_mm: "${normal_mm}", viewpoint_mm: [0, 0, 0],
             smoothing_mm: "${smoothing_mm}"}
  coarse:
    type: registration.global
    params: {voxel_mm: "${voxel_mm}", use_labels: "${use_labels}", require_convergence: true}
  fine:
    type: registration.icp
    params: {method: point_to_plane, max_correspondence_mm: "${icp_mm}", partial_target: true}
  apply:
    type: registration.apply
    params: {transform_file: transform.txt, ply_file: registered.ply}
  accuracy:
    type: eval.registration
    params: {unit: mm, fail_above: "${fail_above_mm}"}
edges:
  - scene.frames -> view.frame
  - scene.groundtruth -> view.pose
  - scene.mesh -> model_pre.mesh
  - view.cloud -> view_pre.cloud
  - model_pre.cloud -> coarse.source
  - view_pre.cloud -> coarse.target
  - model_pre.cloud -> fine.source
  - view_pre.cloud -> fine.target
  - coarse.transform -> fine.init
  - fine.transform -> apply.transform
  - scene.mesh -> apply.mesh
  - fine.transform -> accuracy.transform
  - view.groundtruth -> accuracy.groundtruth
  - scene.mesh -> accuracy.model
