# The default shot: a millipede walking an S-curve (render-walk with no config renders this).
creature:
  name: Millipede
  kind: millipede
  segments: 40
  leg_joints: 4
  length: 0.12
motion:
  # start: the head begins 0.14 m along the path, so the whole body lies on the S-curve
  path: {points: [[0.0, 0.0], [0.05, 0.12], [-0.05, 0.26], [0.0, 0.4]], closed: false, start: 0.14}
  speed: 0.008              # m/s: slow enough that every swing spans several frames
  gait: {duty_factor: 0.7, wave: direct}
camera: {mode: track, offset: [0.16, 0.065, 0.1]}   # metres from the body centre
render:
  resolution: [640, 360]
  spp: 64
  fps: 24
  frames: [1, 48]
output:
  dir: out/millipede
  name: millipede
