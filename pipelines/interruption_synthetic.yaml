mspipe: 1
description: >-
  The view interrupted (issue 25): the synthetic endoscope with one interruption over
  [interruption_start_s, interruption_end_s) (the endoscope withdrawn along its port and reinserted, a lens
  blackout, smoke, an instrument right in front of the lens, dropped frames, or the frame rate cut), SLAM with
  the arm's kinematics, scored on the final trajectory (ate: metric se3, with what happened after the view came
  back: .posed_after_return, .frames_to_pose_after_return) and on the poses as tracked (ate_online).
  interruption=none is the same sequence uninterrupted, the reference of the ATE.
args:
  interruption: {default: blackout, help: "none, withdrawal, blackout, smoke, occlusion, dropped_frames, low_rate or elsewhere (blind while re-aimed, back at another place, then turned back in view)"}
  interruption_start_s: {default: 4.0, help: "when the view is lost (s)"}
  interruption_end_s: {default: 6.0, help: "when the view is back (s)"}
  low_rate_hz: {default: 1.5, help: "low_rate: the frame rate during the interruption"}
  realism: {default: realistic, help: "the scene's look: realistic (docs/synthetic_scene.md) or ideal"}
  frames: {default: 300, help: number of frames (30 per second)}
  seed: {default: 101, help: scene seed}
  instruments: {default: 0, help: moving instruments in the view (besides an occluding one)}
  mode: {default: monocular, help: "slam.orb mode: monocular (kinematic scale), stereo (needs stereo=true, lens_distortion=false) or rgbd"}
  stereo: {default: false, help: "render the right image too (mode stereo)"}
  lens_distortion: {default: true, help: "the lens's distortion (false: a rectified pair, which mode stereo needs)"}
nodes:
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: "${realism}", frames: "${frames}", seed: "${seed}", instruments: "${instruments}",
             stereo: "${stereo}", lens_distortion: "${lens_distortion}", breathing: false, tof: false, gt_points: 0,
             interruption: "${interruption}", interruption_start_s: "${interruption_start_s}",
             interruption_end_s: "${interruption_end_s}", low_rate_hz: "${low_rate_hz}"}
  slam: {type: slam.orb, params: {mode: "${mode}", parallel: false, use_frame_mask: false}}
  ate: {type: eval.trajectory, params: {alignment: se3, view_returns_at_s: "${interruption_end_s}"}}
  ate_online:
    type: eval.trajectory
    params: {alignment: se3, view_returns_at_s: "${interruption_end_s}", aligned_file: aligned_online.tum,
             plot_file: trajectory_online.png}
edges:
  - scene.frames -> slam.frames
  - scene.kinematics -> slam.kinematics
  - slam.trajectory -> ate.estimate
  - scene.groundtruth -> ate.groundtruth_poses
  - slam.poses -> ate_online.poses
  - scene.groundtruth -> ate_online.groundtruth_poses
