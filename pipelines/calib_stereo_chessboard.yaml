mspipe: 1
description: Stereo chessboard calibration of OpenCV's sample (9x6 inner corners), checked against its reference intrinsics
args:
  images: {default: ../../shared/data/calib/opencv_stereo_chessboard, help: folder with left*.jpg and right*.jpg}
  max_rms_left_px: {default: 0.41, help: quality gate on the left RMS}
  max_rms_stereo_px: {default: 0.45, help: quality gate on the stereo RMS}
nodes:
  chess:
    type: calibration.chessboard
    params:
      left: "${images}/left*.jpg"
      right: "${images}/right*.jpg"
      pattern_cols: 9
      pattern_rows: 6
      square_size: 25.0
      reference: "${images}/left_intrinsics.yml"
      max_rms_left_px: "${max_rms_left_px}"
      max_rms_stereo_px: "${max_rms_stereo_px}"
      max_ref_diff_pct: 1.0
edges: []
