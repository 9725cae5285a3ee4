# A tabletop with the cracker box turned by hand-typed numbers: [0, 0, 0.38, 0.92] has norm
# 0.995 and is normalised with a warning (a norm further than 0.01 from 1 is refused).
objects:
  - label: apple
    position: [0.45, -0.12, 0.0375]
  - label: plate
    position: [0.55, 0.15, 0.012]
  - label: cracker_box
    position: [0.62, -0.12, 0.105]
    quaternion: [0, 0, 0.38, 0.92]
