mspipe: 1
description: Replays an EuRoC sequence (stereo), undistorted, and records it with its ground truth trajectory
args:
  dataset: {default: ../../shared/data/euroc_v101_micro, help: EuRoC/ASL sequence folder}
nodes:
  euroc: {type: sensors.euroc, params: {path: "${dataset}", cameras: [cam0, cam1], undistort: true}}
  record: {type: sensors.record, params: {folder: euroc_recording}}
edges:
  - euroc.frames -> record.frames
