mspipe: 1
description: Seeded simulation of the thesis's dVRK calibration experiments (Tables 3.2-3.4), point-based vs Tsai, over 10 seeds
args:
  seed: {default: 1, help: random seed}
  robot_noise_mm: {default: 1.0, help: 3-D RMS error of a touched point / kinematic reading (mm)}
  depth_noise: {default: 0.02, help: RGB-D depth noise per sample (fraction of the distance)}
  seeds: {default: 10, help: consecutive seeds summarised (mean and spread) from seed}
nodes:
  dvrk:
    type: calibration.dvrk_simulation
    params: {seed: "${seed}", robot_noise_mm: "${robot_noise_mm}", depth_noise: "${depth_noise}", seeds: "${seeds}"}
edges: []
