# A centipede walks, stops, rears up on its master controls, strikes with its
# poison claws, settles and walks on. Blend weight: 0 walking rig, 1 master rig.
creature:
  name: Centipede
  kind: centipede
  segments: 21
  leg_joints: 5
  length: 0.1
motion:
  path: {points: [[0.0, 0.0], [0.0, 0.5]]}
  speed: [[0.0, 0.03], [1.4, 0.03], [1.7, 0.0], [4.5, 0.0], [4.8, 0.03], [6.0, 0.03]]
  master:
    legs: 4                      # per side: pairs 1, 8, 14, 21
    spine: 5                     # head, segments 6, 11, 16, end
    anchor: walk                 # master space rides on the walking rig's root
    modes: {legs: ik, spine: ik, mouthparts: ik}
    mirror: left                 # the left keys drive the right side too
    keys:
      Ctrl_Head_C_Centipede:
        translate:
          - {time: 2.0, value: [0.0, 0.0, 0.0]}
          - {time: 2.6, value: [0.0, 0.012, -0.006]}
          - {time: 3.6, value: [0.0, 0.012, -0.006]}
          - {time: 4.2, value: [0.0, 0.0, 0.0]}
      Ctrl_Spine6_C_Centipede:
        translate:
          - {time: 2.0, value: [0.0, 0.0, 0.0]}
          - {time: 2.6, value: [0.0, 0.004, -0.003]}
          - {time: 3.6, value: [0.0, 0.004, -0.003]}
          - {time: 4.2, value: [0.0, 0.0, 0.0]}
      Ctrl_Leg1_L_Centipede:
        foot:
          - {time: 2.0, value: [0.0, 0.0, 0.0]}
          - {time: 2.6, value: [0.0, 0.009, -0.004]}
          - {time: 3.6, value: [0.0, 0.009, -0.004]}
          - {time: 4.2, value: [0.0, 0.0, 0.0]}
      Ctrl_PoisonClaw1_L_Centipede:
        target:
          - {time: 2.6, value: [0.0, 0.0, 0.0]}
          - {time: 2.9, value: [0.0015, 0.0, -0.001]}    # open
          - {time: 3.05, value: [-0.0015, -0.0005, 0.0015], interpolation: smooth}   # strike
          - {time: 3.3, value: [-0.0015, -0.0005, 0.0015]}
          - {time: 3.7, value: [0.0, 0.0, 0.0]}
  blend:
    weight:
      - {time: 1.7, value: 0}
      - {time: 2.0, value: 1}
      - {time: 4.2, value: 1}
      - {time: 4.5, value: 0}
camera: {mode: track}
render:
  resolution: [640, 360]
  spp: 64
  fps: 24
  frames: [1, 144]
output:
  dir: out/centipede_strike
  name: centipede_strike
