mspipe: 1
description: Writes a short synthetic endoscopic sequence (stereo, depth, labels, masks, ground truth) to disk
args:
  frames: {default: 60, help: number of frames}
  seed: {default: 1, help: scene seed}
  realism: {default: ideal, help: "ideal or realistic (docs/synthetic_scene.md)"}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: "${realism}", frames: "${frames}", seed: "${seed}", stereo: true, instruments: 2, breathing: true}
  record: {type: sensors.record, params: {folder: synthetic}}
edges:
  - scene.frames -> record.frames
  - scene.groundtruth -> record.poses
