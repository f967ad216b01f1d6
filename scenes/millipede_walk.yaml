# The default shot: a millipede walking an S-curve (render-walk with no config renders this).
creature:
  name: Millipede
  kind: millipede
  segments: 40
  leg_joints: 4
  length: 0.12
motion:
  # start: the head begins 0.14 m along the path, so the whole body lies on the S-curve
  path: {points: [[0.0, 0.0], [0.03, 0.13], [-0.03, 0.27], [0.0, 0.4]], closed: false, start: 0.14}
  speed: 0.024              # m/s: 0.2 body lengths per second, an unhurried millipede's walk
  gait: {wave: direct}      # duty factor, stride and legs per wave by speed, from the species table
camera: {mode: track}      # from above and to its left, at the distance that keeps the whole walk in frame
render:
  resolution: [640, 360]
  spp: 64
  fps: 24
  frames: [1, 48]
output:
  dir: out/millipede
  name: millipede
