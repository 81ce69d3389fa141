mspipe: 1
description: >-
  Template recognition and tracking (thesis Algorithm 1) of a tissue patch cut from the first synthetic frame while
  the endoscope moves, with its 3-D position from depth
args:
  frames: {default: 90, help: number of frames}
  seed: {default: 2, help: scene seed}
  roi: {default: "[300, 200, 48, 48]", help: "template: [x, y, width, height] of the first frame"}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: ideal, frames: "${frames}", seed: "${seed}", instruments: 0, tof: false, gt_points: 0, pivot_amplitude_deg: 12,
             motion_period_s: 4}
  template: {type: segmentation.track_template, params: {template_roi: "${roi}", method: ccoeff_normed,
                                                          match_threshold: 0.8, keep_threshold: 0.6}}
edges:
  - scene.frames -> template.frames
