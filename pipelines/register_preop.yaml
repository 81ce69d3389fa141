mspipe: 1
description: >-
  Registers a pre-operative model (file or folder of structures) onto an intra-operative cloud or mesh without an
  initial guess (ISS + FPFH + RANSAC + SVD, then point-to-plane ICP); writes transform.txt and registered.ply
args:
  model: {default: ../../shared/data/clouds/bun0.pcd, help: "model file (PLY, PCD, OBJ, STL, VTK) or folder"}
  target: {default: ../../shared/data/clouds/bun4.pcd, help: intra-operative cloud or mesh}
  model_unit: {default: m, help: "unit of the model file: mm or m"}
  target_unit: {default: m, help: "unit of the target file: mm or m"}
  voxel_mm: {default: "6", help: "voxel size (mm); the feature radii scale with it"}
  smoothing_mm: {default: "0", help: "MLS smoothing radius of the target (mm), 2 x voxel for noisy clouds; 0: none"}
  outlier_neighbours: {default: "0", help: "k of the statistical outlier removal (20 for SLAM maps); 0: off"}
  model_normals: {default: estimate, help: "estimate, or keep the model file's own (outward) normals"}
  model_viewpoint_mm: {default: "[0, 0, 1000]", help: "estimated model normals face this point (model frame, mm)"}
  target_viewpoint_mm: {default: "[0, 0, 1000]", help: "target normals face this point: its camera (target frame, mm)"}
  groundtruth: {default: "", help: "optional 4x4 ground-truth T_target_model (mm) for rot/trans/TRE errors"}
  init: {default: "", help: "optional 4x4 initial guess T_target_model (mm): skips feature matching"}
nodes:
  model:
    type: registration.load_model
    params: {model: "${model}", unit: "${model_unit}", output_unit: mm, frame: model}
  target:
    type: registration.load_model
    params: {model: "${target}", unit: "${target_unit}", output_unit: mm, frame: target}
  model_pre:
    type: registration.preprocess
    params: {voxel_mm: "${voxel_mm}", viewpoint_mm: "${model_viewpoint_mm}", normals: "${model_normals}",
             outlier_neighbours: "${outlier_neighbours}"}
  target_pre:
    type: registration.preprocess
    params: {voxel_mm: "${voxel_mm}", viewpoint_mm: "${target_viewpoint_mm}",
             outlier_neighbours: "${outlier_neighbours}", smoothing_mm: "${smoothing_mm}"}
  coarse:
    type: registration.global
    params: {voxel_mm: "${voxel_mm}", init_file: "${init}"}
  fine:
    type: registration.icp
    # Not converged (nothing to register, or no fit): exit 3, so an untrusted transform.txt is not taken for one.
    params: {method: point_to_plane, max_correspondence_mm: 12, partial_target: false, require_convergence: true}
  apply:
    type: registration.apply
    params: {transform_file: transform.txt, ply_file: registered.ply}
  accuracy:
    type: eval.registration
    params: {groundtruth_file: "${groundtruth}", unit: mm}
edges:
  - model.cloud -> model_pre.cloud
  - target.cloud -> target_pre.cloud
  - model_pre.cloud -> coarse.source
  - target_pre.cloud -> coarse.target
  - model_pre.cloud -> fine.source
  - target_pre.cloud -> fine.target
  - coarse.transform -> fine.init
  - fine.transform -> apply.transform
  - model.mesh -> apply.mesh
  - fine.transform -> accuracy.transform
  - model.mesh -> accuracy.model
