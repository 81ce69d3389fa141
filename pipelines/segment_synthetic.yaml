mspipe: 1
description: >-
  Instrument masks by colour purity (thesis eq. 4.11) and anatomy labels from the shipped network on the synthetic
  scene, both scored against its ground truth; dynamic-class masks for SLAM; instrument feature tracking
args:
  frames: {default: 30, help: number of frames}
  seed: {default: 5, help: scene seed (the network was trained on seeds 11-16)}
  model: {default: "${MSPIPE_DATA}/models/surgical_unet.onnx", help: ONNX model}
  label_table: {default: "${MSPIPE_DATA}/models/surgical_labels.txt", help: the model's label table}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: ideal, frames: "${frames}", seed: "${seed}", rate_hz: 10, instruments: 3, breathing: true, tof: false,
             gt_points: 0}
  colour: {type: segmentation.instruments, params: {evaluate: true, overlay_file: instruments_overlay.png}}
  semantic:
    type: segmentation.semantic
    params: {model: "${model}", label_table: "${label_table}", evaluate: true, overlay_frame: 15}
  dynamic:
    type: segmentation.labels_to_mask
    params: {classes: [instrument, saras_instrument, bladder], dilate_px: 5}
  track: {type: segmentation.track_instrument}
edges:
  - scene.frames -> colour.frames
  - scene.frames -> semantic.frames
  - semantic.frames -> dynamic.frames
  - semantic.labels -> dynamic.labels
  - colour.frames -> track.frames
