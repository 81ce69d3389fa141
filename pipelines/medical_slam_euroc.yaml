mspipe: 1
description: >-
  Medical-SLAM filters on a real recording in EuRoC/ASL layout (rectified with its own calibration), which has no
  labels: the geometric filters (epipolar, reprojection) and the appearance filter run alone, chosen by name.
  Stereo by default (a monocular map may not initialise on a sequence whose camera hardly moves, such as the
  shipped micro sequence); --set mode=monocular opens cam0 only, so it also runs on a cam0-only recording (give
  --set alignment=sim3 with it: the monocular scale is arbitrary). --set network=MODEL.onnx runs a segmentation
  network first (none by default), whose labels the semantic filter reads. Ends in the eval.trajectory node 'ate'
  against the recording's ground truth.
args:
  dataset: {default: ../../shared/data/euroc_v101_micro, help: EuRoC/ASL sequence folder}
  filters: {default: "epipolar", help: "dynamic-feature filters: a comma-separated list of epipolar, reprojection, appearance, flow (or a plugin's), or none"}
  combination: {default: union, help: "union or intersection (DS-SLAM) or prior"}
  filter_params: {default: "[]", help: "FILTER.PARAM=VALUE list, e.g. [epipolar.threshold_px=1.5]"}
  mode: {default: stereo, help: "stereo (cam0 and cam1) or monocular (cam0 only): the SLAM's mode and the cameras opened"}
  alignment: {default: se3, help: "ATE alignment: se3 (stereo) or sim3 (monocular, whose scale is arbitrary)"}
  parallel: {default: false, help: "local mapping in its own thread (true) or inline, deterministic (false)"}
  network: {default: "", help: "ONNX segmentation model run on the left frames before the SLAM, for the semantic filter on real frames (e.g. --set network=plugins/segmentation/models/endoscapes_unet.onnx from the repository root: trained on real surgery; with --set filters=semantic,epipolar); empty: none"}
  network_labels: {default: "${MSPIPE_DATA}/models/endoscapes_unet_labels.txt", help: "the network's label table"}
  network_width: {default: 320, help: "the network's input width (px)"}
  network_height: {default: 192, help: "the network's input height (px)"}
nodes:
  euroc: {type: sensors.euroc, params: {path: "${dataset}", cameras: [cam0, cam1], mode: "${mode}", undistort: true}}
  segment:
    type: segmentation.semantic
    params: {model: "${network}", label_table: "${network_labels}", input_width: "${network_width}",
             input_height: "${network_height}", overlay_file: ""}
  slam:
    type: slam.orb
    params: {mode: "${mode}", parallel: "${parallel}", filters: ["${filters}"], filter_combination: "${combination}",
             filter_params: "${filter_params}"}
  ate: {type: eval.trajectory, params: {alignment: "${alignment}"}}
edges:
  - euroc.frames -> segment.frames
  - segment.frames -> slam.frames
  - slam.trajectory -> ate.estimate
  - euroc.groundtruth -> ate.groundtruth
