mspipe: 1
description: The out-of-tree example stage between two built-in ones
nodes:
  ramp: {type: util.signal, params: {kind: ramp, count: 10}}
  double: {type: example.scale, params: {factor: 2}}
  stats: {type: util.statistics}
edges:
  - ramp.samples -> double.in
  - double.out -> stats.in
