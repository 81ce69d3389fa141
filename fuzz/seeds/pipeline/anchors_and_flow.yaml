mspipe: 1
nodes:
  a: &n {type: util.passthrough, params: {x: [1, 2.5, "t"], y: {k: v}}}
  b: *n
  c: {type: no.such_type}
edges: [[a.out, b.in], [b.out, a.in]]
