# docs/tables/interruptions.md (in docs/slam.md): the SLAM after the view is lost and comes back (issue 25),
# every interruption of the synthetic scene in every mode, against the same sequence uninterrupted (none).
#   snakemake -s workflows/Snakefile --cores 2 --config sweep=workflows/sweeps/interruptions.yaml
sweep: 1
name: interruptions
description: >-
  pipelines/interruption_synthetic.yaml: the realistic scene (no instruments besides an occluding one), 300
  frames (10 s), the view lost from 4 s to 6 s, SLAM with the arm's kinematics. "after the return" = the
  ground-truth frames from 6 s on; posed = with a pose in the final trajectory (one world: the ATE is over it).
pipeline: pipelines/interruption_synthetic.yaml
configurations:
  monocular: {set: {mode: monocular}}
  rgbd: {set: {mode: rgbd}}
  stereo: {set: {mode: stereo, stereo: true, lens_distortion: false}}
grid:
  interruption: [none, withdrawal, blackout, smoke, occlusion, dropped_frames, low_rate, elsewhere]
seeds: 101-103
table: docs/tables/interruptions.md
metrics:
  - {key: ate.posed_after_return, label: "posed after the view's return (final trajectory)", digits: 3, better: higher}
  - {key: ate.frames_to_pose_after_return, label: "frames from the return to the first pose", digits: 0}
  - {key: ate.ate_rmse_m, label: "ATE RMSE over the posed frames (mm)", scale: 1000, digits: 3,
     ratio_to: {interruption: none}}
  - {key: ate.tracked_fraction, label: "posed, of all frames (final trajectory)", digits: 3, better: higher}
  - {key: ate_online.posed_after_return, label: "tracked online after the return", digits: 3, better: higher}
  - {key: slam.initializations, label: "map initialisations (maps started)", digits: 0}
  - {key: slam.relocalizations, label: "relocalisations", digits: 0}
  - {key: slam.relocalizations_from_arm, label: "of them from the arm's pose", digits: 0}
  - {key: slam.maps_created, label: "maps created after a loss", digits: 0}
  - {key: slam.maps_merged, label: "maps merged", digits: 0}
  - {key: slam.maps, label: "maps at the end", digits: 0}
  - {key: cell.wall_s, label: "wall time per run (s, two side by side)", digits: 1}
