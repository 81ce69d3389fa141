# docs/tables/bladder_pushing.md (docs/tasks.md; was scripts/bladder_pushing_table.sh): the end-to-end
# bladder pushing, static, with instruments and breathing (no breathing model), reporting seeds.
#   snakemake -s workflows/Snakefile --cores 2 --config sweep=workflows/sweeps/bladder_pushing.yaml
sweep: 1
name: bladder_pushing
description: >-
  End-to-end bladder pushing (pipelines/bladder_pushing_synthetic.yaml), monocular SLAM with kinematic scale,
  150 frames (5 s) of map; reporting seeds. Success = exit 0: the task's outcome is success and the tool ends
  within 10 mm of the true goal.
pipeline: pipelines/bladder_pushing_synthetic.yaml
configurations:
  static: {}
  instruments_epipolar:
    set: {instruments: 2, frame_mask: false, filters: [epipolar]}
  breathing_no_model:
    set: {breathing: true}
set: {frames: 150}
seeds: 101-120
accept_exit_codes: [0, 1, 3]  # 3: a quality gate (not success); 1: a stage failed (e.g. no map to register)
table: docs/tables/bladder_pushing.md
metrics:
  - {key: cell.exit_code, equals: "0", label: "success (exit 0)"}
  - {key: targets.bladder_apex_error_mm, label: "apex error (mm), runs that got to the task"}
  - {key: task.final_target_error_mm, when: task.time_to_target_s,
     label: "tool's final distance to the true goal (mm), runs that pushed (unsafe above 10)"}
  - {key: registered.failed_check, text: true, label: "first failed registration check"}
  - {key: registered.scene_motion_mm, label: "scene_motion (mm; refused above 1)"}
  - {key: cell.wall_s, label: "wall time per run (s, two runs side by side)", digits: 1}
