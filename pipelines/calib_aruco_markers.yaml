mspipe: 1
description: ArUco marker poses on a real photo (OpenCV's single-markers sample) with its camera parameters
args:
  images: {default: ../../shared/data/calib/aruco/singlemarkersoriginal.jpg, help: image file or glob}
  camera: {default: ../../shared/data/calib/aruco/tutorial_camera_params.yml, help: camera parameter file}
nodes:
  photos: {type: sensors.images, params: {images: "${images}"}}
  markers:
    type: calibration.aruco
    params: {dictionary: DICT_6X6_250, board: marker, marker_length: 0.05, camera_file: "${camera}"}
edges:
  - photos.frames -> markers.images
