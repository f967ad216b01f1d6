# A millipede walks, stops (the wave freezes), backs up, and walks on.
creature:
  name: Millipede
  kind: millipede
  segments: 30
  length: 0.09
motion:
  path: {points: [[0.0, 0.0], [0.0, 0.3]]}
  speed: [[0.0, 0.015], [1.0, 0.015], [1.4, 0.0], [2.0, 0.0], [2.4, -0.01], [3.2, -0.01], [3.6, 0.015]]
camera: {mode: track}
render:
  resolution: [640, 360]
  spp: 64
  fps: 24
  frames: [1, 96]
output:
  dir: out/millipede_stop_backup
  name: millipede_stop_backup
