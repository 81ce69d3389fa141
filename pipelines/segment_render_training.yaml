mspipe: 1
description: Renders labelled synthetic frames at the semantic network's input size, for tools/train_segmentation.py
args:
  frames: {default: 120, help: number of frames}
  seed: {default: 11, help: scene seed (training and held-out sets use different seeds)}
  width: {default: 160, help: image width (the network's input width)}
  height: {default: 120, help: image height (the network's input height)}
  rate_hz: {default: 3, help: frame rate; a low rate spreads the frames over more of the endoscope's motion}
  realism: {default: ideal, help: "ideal (the scene surgical_unet.onnx was trained on) or realistic"}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: "${realism}", frames: "${frames}", seed: "${seed}", width: "${width}", height: "${height}", rate_hz: "${rate_hz}",
             instruments: 3, breathing: true, tof: false, gt_points: 0}
  record: {type: sensors.record, params: {folder: frames}}
edges:
  - scene.frames -> record.frames
