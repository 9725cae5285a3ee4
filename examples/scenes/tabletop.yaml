# The tabletop scene as a scene file: apple, plate, potted meat can, cracker box and
# master chef can on the table.
# Use it with `clasp decide "CMD" --scene examples/scenes/tabletop.yaml`, or
# `clasp --scene examples/scenes/tabletop.yaml`; edit the poses to try others.
# Units: metres; position = bounding-box centre in the robot base frame (z up);
# quaternion = [x, y, z, w] (a rounding such as [0, 0, 0.38, 0.92] is normalised).
objects:
  - label: apple
    position: [0.45, -0.12, 0.0375]
    quaternion: [0.0, 0.0, 0.0, 1.0]
    size: [0.075, 0.075, 0.075]
  - label: plate
    position: [0.55, 0.15, 0.012]
    quaternion: [0.0, 0.0, 0.0, 1.0]
    size: [0.258, 0.258, 0.024]
  - label: potted_meat_can
    position: [0.36, -0.01, 0.041]
    quaternion: [0.0, 0.0, -0.3825, 0.924]
    size: [0.05, 0.097, 0.082]
    particles: 10  # pour particles inside (a pour source)
  - label: cracker_box
    position: [0.62, -0.12, 0.105]
    quaternion: [0.0, 0.0, -0.3825, 0.924]
    size: [0.06, 0.158, 0.21]
  - label: master_chef_can
    position: [0.31, 0.31, 0.0695]
    quaternion: [0.0, 0.0, 0.0, 1.0]
    size: [0.102, 0.102, 0.139]
