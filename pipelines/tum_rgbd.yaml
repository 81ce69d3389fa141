mspipe: 1
description: >-
  RGB-D SLAM on a TUM RGB-D sequence (rgb.txt, depth.txt), scored against its ground truth with a rigid
  alignment; the camera defaults are TUM fr1's (ORB-SLAM2's TUM1.yaml, without its distortion)
args:
  dataset: {default: ../../shared/data/tum/rgbd_dataset_freiburg1_xyz, help: TUM RGB-D sequence folder}
  groundtruth: {default: ../../shared/data/trajectories/freiburg1_xyz-groundtruth.txt, help: ground truth (TUM format)}
  fx: {default: 517.306408, help: focal length (px)}
  fy: {default: 516.469215, help: focal length (px)}
  cx: {default: 318.643040, help: principal point (px)}
  cy: {default: 255.313989, help: principal point (px)}
  depth_scale: {default: 5000, help: 16-bit depth units per metre}
  parallel: {default: false, help: "local mapping in its own thread (true) or inline, deterministic (false)"}
  filters: {default: none, help: "dynamic-feature filters: a comma-separated list (epipolar, reprojection, appearance, semantic, flow), or none. none by default: on a real office recording with people walking every geometric filter ended worse than none (issue 23)"}
  filter_params: {default: "[]", help: "FILTER.PARAM=VALUE list, e.g. [semantic.classes=person] with a network that labels people"}
  network: {default: "", help: "ONNX segmentation model run on each frame before the SLAM (its labels feed the semantic filter); empty: none"}
  network_labels: {default: "", help: "the network's label table (required with a network)"}
  network_width: {default: 320, help: "the network's input width (px)"}
  network_height: {default: 192, help: "the network's input height (px)"}
nodes:
  tum:
    type: sensors.tum_rgbd
    params: {path: "${dataset}", depth_scale: "${depth_scale}", fx: "${fx}", fy: "${fy}", cx: "${cx}", cy: "${cy}"}
  segment:
    type: segmentation.semantic
    params: {model: "${network}", label_table: "${network_labels}", input_width: "${network_width}",
             input_height: "${network_height}", overlay_file: ""}
  slam: {type: slam.orb, params: {mode: rgbd, parallel: "${parallel}", filters: ["${filters}"], filter_params: "${filter_params}"}}
  ate: {type: eval.trajectory, params: {alignment: se3, groundtruth_file: "${groundtruth}"}}
edges:
  - tum.frames -> segment.frames
  - segment.frames -> slam.frames
  - slam.trajectory -> ate.estimate
