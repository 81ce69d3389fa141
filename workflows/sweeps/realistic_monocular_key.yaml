# docs/medical-slam.md "Realistic scene, reporting seeds" widened (issue 23): monocular with kinematic scale on
# the realistic scene, the key filter configurations, over more reporting seeds than the hand-run table
# (scripts/medical_slam_realistic_table.sh, seeds 101-102).
#   snakemake -s workflows/Snakefile --cores 2 --config sweep=workflows/sweeps/realistic_monocular_key.yaml
sweep: 1
name: realistic_monocular_key
description: >-
  pipelines/medical_slam_synthetic.yaml, realism realistic, 300 frames, monocular with the arm's kinematics,
  the network's labels; scenes: static, three crossing instruments in view from the first frame, breathing
  (4 mm, 15 /min), both; filters none, flow, epipolar+semantic. Reporting seeds.
pipeline: pipelines/medical_slam_synthetic.yaml
configurations:
  static_none: {set: {instruments: 0, filters: none}}
  static_flow: {set: {instruments: 0, filters: flow}}
  static_epipolar+semantic: {set: {instruments: 0, filters: "epipolar,semantic"}}
  instruments_none: {set: {instruments: 3, instrument_spread: -1, filters: none}}
  instruments_flow: {set: {instruments: 3, instrument_spread: -1, filters: flow}}
  instruments_epipolar+semantic: {set: {instruments: 3, instrument_spread: -1, filters: "epipolar,semantic"}}
  breathing_none: {set: {instruments: 0, breathing: true, filters: none}}
  breathing_flow: {set: {instruments: 0, breathing: true, filters: flow}}
  breathing_epipolar+semantic: {set: {instruments: 0, breathing: true, filters: "epipolar,semantic"}}
  both_none: {set: {instruments: 3, instrument_spread: -1, breathing: true, filters: none}}
  both_flow: {set: {instruments: 3, instrument_spread: -1, breathing: true, filters: flow}}
  both_epipolar+semantic: {set: {instruments: 3, instrument_spread: -1, breathing: true, filters: "epipolar,semantic"}}
set: {realism: realistic, mode: monocular, max_ate_m: 1}
seeds: 103-110
table: docs/tables/realistic_monocular_key.md
metrics:
  - {key: ate.ate_rmse_m, label: "ATE, final trajectory, se3 (mm)", scale: 1000, digits: 2, ratio_to: static_none}
  - {key: ate.ate_zero_motion_m, label: "ATE of an estimate that never moves (mm)", scale: 1000, digits: 2}
  - {key: slam.posed_fraction, label: "posed in the final trajectory, of all frames", digits: 3, better: higher}
  - {key: slam.tracked_fraction_all, label: "tracked online, of all frames", digits: 3, better: higher}
  - {key: ate_online.ate_rmse_m, label: "ATE as tracked online (mm)", scale: 1000, digits: 2}
  - {key: slam.frames_before_initialization, label: "frames before initialisation", digits: 0}
  - {key: scene.instrument_fraction_mean, label: "view covered by instruments (mean)", digits: 3}
  - {key: cell.wall_s, label: "wall time per run (s, two side by side)", digits: 1}
