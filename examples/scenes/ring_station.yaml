# The ring_station scene as a scene file: bearing ring beside its box and the measurement station.
# Use it with `clasp decide "CMD" --scene examples/scenes/ring_station.yaml`, or
# `clasp --scene examples/scenes/ring_station.yaml`; edit the poses to try others.
# Units: metres; position = bounding-box centre in the robot base frame (z up);
# quaternion = [x, y, z, w] (a rounding such as [0, 0, 0.38, 0.92] is normalised).
objects:
  - label: bearing_ring
    position: [0.46, -0.08, 0.008]
    quaternion: [0.0, 0.0, 0.0, 1.0]
    size: [0.056, 0.056, 0.016]
  - label: ring_box
    position: [0.45, -0.25, 0.015]
    quaternion: [0.0, 0.0, 0.0, 1.0]
    size: [0.09, 0.09, 0.03]
  - label: measurement_station
    position: [0.5, 0.16, 0.055]
    quaternion: [0.0, 0.0, 0.0, 1.0]
    size: [0.14, 0.14, 0.11]
