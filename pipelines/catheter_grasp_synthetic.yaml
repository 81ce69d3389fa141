mspipe: 1
description: >-
  Catheter approach and grasp (thesis section 4.2, Table 4.1, Figs. 4.5-4.6) on the synthetic scene: a marked
  catheter lies on the tissue; the surgeon's scripted tool grasps it at 4 s and pulls it up 25 mm from 8 s to 10 s.
  Template tracking of the marked segment (thesis Algorithm 1: template cut from the first frame, matching, then
  Shi-Tomasi + Lucas-Kanade) with the frame's depth gives its 3-D position in the camera, the known camera pose
  puts it in the robot's world -> tasks.closed_loop runs procedures/catheter_grasp.yaml on the simulated RCM arm:
  its object observer gives catheter recognised (t2) / pulled up (t3) / lost (r1) and the catheter at the tool (t6),
  its tool observer tool at target (t1, t4) and gripper open / closed (t5, t7). Metrics: task.outcome,
  task.duration_s, task.grasp_error_mm (tip against the generator's catheter axis point when the gripper closed),
  task.grasp_tracking_error_mm, tracking.* (tracked against true position, mm and px). Artifacts: transitions.csv,
  tool_path.csv, track.csv, tracking.csv.
args:
  frames: {default: 330, help: "frames of the scene (30 per second): the pull ends at 10 s"}
  seed: {default: 1, help: "seed of the scene's texture and of the arm's positioning error"}
  occlude_s: {default: -1, help: "the surgeon's tool hovers over the marked segment from then on (>= 0), hiding it"}
  release_s: {default: -1, help: "the surgeon lets the catheter fall back then (>= 10 s; < 0: never)"}
  noise_mm: {default: 1.0, help: "3-D RMS positioning error of the arm (mm)"}
  max_grasp_error_mm: {default: 6, help: "quality gate on the grasp error against the true catheter (mm)"}
  roi: {default: "[348, 272, 28, 70]", help: "the template: [x, y, width, height] of the first frame (the marked segment)"}
nodes:
  # The endoscope is aimed at the catheter and nearly still (1 deg pivot, 1 deg roll, 2 mm insertion).
  scene:
    type: sensors.synthetic_endoscope
    params: {realism: ideal, frames: "${frames}", seed: "${seed}", instruments: 0, tof: false, gt_points: 0, catheter: true,
             rcm: [0.025, -0.05, 0.16], pivot_amplitude_deg: 1, roll_amplitude_deg: 1, insertion_amplitude_m: 0.002,
             surgeon_approach_s: 2.5, surgeon_occlude_s: "${occlude_s}", surgeon_release_s: "${release_s}"}
  # The lifted segment comes 25 % nearer and tilts: a low keep threshold keeps the track through the pull; a hiding
  # tool still loses it (its features fail the forward-backward check).
  template:
    type: segmentation.track_template
    params: {template_roi: "${roi}", method: ccoeff_normed, match_threshold: 0.8, keep_threshold: 0.35}
  catheter: {type: tasks.object_from_metrics, params: {name: catheter, frame: camera}}
  world: {type: tasks.object_to_world}
  tracking: {type: tasks.object_error}
  task:
    type: tasks.closed_loop
    params:
      procedure: ../procedures/catheter_grasp.yaml
      seed: "${seed}"
      position_noise_mm: "${noise_mm}"
      target_state: bladder_neck_incision/grasp_catheter/s8
      expect_outcome: success
      max_grasp_error_mm: "${max_grasp_error_mm}"
      timeout_s: 40
      state_every: 10
edges:
  - scene.frames -> template.frames
  - template.track -> catheter.track
  - catheter.object -> world.object
  - scene.groundtruth -> world.poses
  - world.object -> tracking.object
  - scene.catheter -> tracking.truth
  - world.object -> task.object
  - scene.catheter -> task.object_truth
