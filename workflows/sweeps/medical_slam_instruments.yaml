# docs/medical-slam.md "Over seeds and instrument counts" (was scripts/medical_slam_table.sh):
# the synthetic scene (300 frames, monocular with kinematic scale, network labels) over instrument
# counts and filter configurations. Seeds 3-14 are TUNING seeds (the filters' defaults were chosen on
# them, docs/evaluation.md); a reporting table is a copy of this file with seeds 101-120 and another name.
#   snakemake -s workflows/Snakefile --cores 2 --config sweep=workflows/sweeps/medical_slam_instruments.yaml
sweep: 1
name: medical_slam_instruments
description: >-
  pipelines/medical_slam_synthetic.yaml, 300 frames, monocular with kinematic scale and the network's labels;
  instruments (count, spread -1: the shafts cross the view) and dynamic-feature filters. Tuning seeds.
pipeline: pipelines/medical_slam_synthetic.yaml
configurations:
  i0_none: {set: {instruments: 0, filters: none}}
  i2_none: {set: {instruments: 2, filters: none}}
  i2_semantic: {set: {instruments: 2, filters: semantic}}
  i2_epipolar: {set: {instruments: 2, filters: epipolar}}
  i2_epipolar+semantic: {set: {instruments: 2, filters: "epipolar,semantic"}}
  i4_none: {set: {instruments: 4, filters: none}}
  i4_semantic: {set: {instruments: 4, filters: semantic}}
  i4_epipolar: {set: {instruments: 4, filters: epipolar}}
  i4_epipolar+semantic: {set: {instruments: 4, filters: "epipolar,semantic"}}
  i3x-1_none: {set: {instruments: 3, instrument_spread: -1, filters: none}}
  i3x-1_semantic: {set: {instruments: 3, instrument_spread: -1, filters: semantic}}
  i3x-1_epipolar: {set: {instruments: 3, instrument_spread: -1, filters: epipolar}}
  i3x-1_epipolar+semantic: {set: {instruments: 3, instrument_spread: -1, filters: "epipolar,semantic"}}
set: {max_ate_m: 1}
seeds: 3-14
metrics:
  - {key: ate.ate_rmse_m, label: "ATE RMSE (mm)", scale: 1000, digits: 3}
  - {key: ate.ate_percent_of_length, label: "ATE / path length (%)"}
  - {key: slam.tracked_fraction_all, label: "tracked, of all frames", digits: 3, better: higher}
  - {key: slam.frames_before_initialization, label: "frames before initialisation", digits: 0}
  - {key: scene.instrument_fraction_mean, label: "view covered by instruments (mean)", digits: 3}
