mspipe: 1
description: Dot-grid stereo calibration and hand-eye (every AX=XB method) of a tracked laparoscope, against the shipped results
args:
  session: {default: ../../shared/data/calib/laparoscope_dotgrid/10_54_44, help: session folder}
  primary: {default: tsai, help: hand-eye method written as handeye_left}
nodes:
  dots:
    type: calibration.dotgrid
    params:
      left: "${session}/calib.left.images.*.png"
      right: "${session}/calib.right.images.*.png"
      rows: 18
      cols: 25
      spacing: 5.0
      fiducials: [133, 141, 308, 316]
      reference_left: "${session}/viking.calib.left.intrinsics.txt"
      reference_right: "${session}/viking.calib.right.intrinsics.txt"
      max_rms_px: 4.0
      calibration_file: cameras.yaml
  handeye:
    type: calibration.handeye
    params:
      hand_files: "${session}/calib.tracking.[0-9]*.txt"
      base_files: "${session}/calib.tracking.model.*.txt"
      primary: "${primary}"
      # SciKit-Surgery's handeye maps laparoscope-marker coordinates to camera coordinates (T_camera_marker,
      # "hand2eye"); X is T_marker_camera, so the reference is inverted before comparing (docs/calibration.md).
      reference: "${session}/calib.left.handeye.txt"
      reference_convention: camera_hand
      reference_right: "${session}/calib.right.handeye.txt"
      reference_l2r: "${session}/calib.l2r.txt"
      transform_name: handeye_left
      calibration_file: calibration.yaml
edges:
  - dots.board_poses -> handeye.target_poses
  - dots.calibration -> handeye.calibration
