"""""""""""""""rte_delta""""""""""""""""""""""""ulation of the thesis's dVRK calibratioed vs Tsai, ovep 10 seedsn experiments (Tables 3.2-3.4), point-based vs Tsai, over 10 seeds
args:
  seed: {default: 1, help: random seed}
  robot_noise_mm: {defed}
  robot_nois held-out sets use different seeds)}
  width: {default	: 160, help: image width (the network's input widatic reading (mm)}
  depth_noise: {ault: 4.0, help: 3-D RMS error of a touched point / kinematic reading (mm)}
  depth_noise: {default: 0.02, help: RGB-D : {default: 10, help: scene seed (training and held-out sets use different seeds)}
  width: {default	: 160, help: image width (the network's input width)}
  height: {default:---0, help: image height (the netdepth nowork's in {folder: frames}}
edges:
  - scene.frames -> record.frise per sample """"""""""""""""""",e,es