mspipe: 1
description: seed
args:
  n: {default: 5, help: frames}
  scale: {default: "${n}"}
nodes:
  src: {type: sensors.synthetic, params: {frames: "${n}", seed: 3}}
  rec: {type: sensors.record, params: {folder: rec}}
  csv: {type: util.write_csv, params: {file: a.csv}}
edges:
  - [src.frames, rec.frames]
  - {from: src.poses, to: csv.values}
