# docs/tables/bladder_breathing.md (included in docs/tasks.md): the end-to-end
# bladder pushing under breathing over the reporting seeds (issue 26).
#   snakemake -s workflows/Snakefile --cores 2 --config sweep=workflows/sweeps/bladder_breathing.yaml
sweep: 1
name: bladder_breathing
description: >-
  End-to-end bladder pushing (pipelines/bladder_pushing_synthetic.yaml) with the scene breathing
  (4 mm at 15 /min), 240 frames (8 s) of map, the SLAM's breathing model on; reporting seeds.
  Success = exit 0: the task's outcome is success and the tool ends within 10 mm of the true goal.
pipeline: pipelines/bladder_pushing_synthetic.yaml
configurations:
  monocular_model:
    set: {breathing: true, breathing_model: true, breathing_monocular_experimental: true}
  monocular_model_instruments:
    set: {breathing: true, breathing_model: true, breathing_monocular_experimental: true, instruments: 2,
          frame_mask: false, filters: [epipolar]}
  rgbd_model:
    set: {breathing: true, breathing_model: true, mode: rgbd}
set: {frames: 240}
seeds: 101-120
accept_exit_codes: [0, 1, 3]  # 3: a quality gate (not success); 1: a stage failed (e.g. no map to register)
table: docs/tables/bladder_breathing.md
metrics:
  - {key: cell.exit_code, equals: "0", label: "success (exit 0)"}
  - {key: targets.bladder_apex_error_mm, label: "apex error (mm), runs that got to the task"}
  - {key: task.final_target_error_mm, when: task.time_to_target_s,
     label: "tool's final distance to the true goal (mm), runs that pushed (unsafe above 10)"}
  - {key: registered.failed_check, text: true, label: "first failed registration check"}
  - {key: registered.scene_motion_mm, label: "scene_motion (mm; refused above 1)"}
  - {key: registered.target_distance_mm, label: "target_distance (mm; refused above 20)"}
  - {key: slam.breathing_rate_per_minute, label: "fitted breathing rate (/min; true 15)", better: higher}
  - {key: cell.wall_s, label: "wall time per run (s, two runs side by side)", digits: 1}
