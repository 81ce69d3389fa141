mspipe: 1
description: A breathing-like signal (util stages only), its statistics and a CSV recording
args:
  samples: {default: 600, help: number of samples}
  rate: {default: 30, help: sample rate in Hz}
nodes:
  breathing:
    type: util.signal
    params: {kind: sine, count: "${samples}", rate_hz: "${rate}", amplitude: 7.5, frequency_hz: 0.29, noise_std: 0.3, seed: 7}
  stats: {type: util.statistics}
  record: {type: util.write_csv, params: {file: breathing.csv}}
edges:
  - breathing.samples -> stats.in
  - breathing.samples -> record.in
