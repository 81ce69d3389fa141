mspipe: 1
description: slam.orb with the out-of-tree specular filter beside a built-in one
nodes:
  scene: {type: sensors.synthetic_endoscope, params: {frames: 30, tof: false}}
  slam:
    type: slam.orb
    params: {filters: {specular: {min_grey: 245}, epipolar: {}}}
edges:
  - scene.frames -> slam.frames
