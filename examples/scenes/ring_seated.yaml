# The ring_station objects with the bearing ring already seated on the station's shaft (what the
# workcell looks like after the Fig. 1 insertion): inserting it again is refused by the
# preconditions ("already seated"), not attempted.
# Units: metres; position = bounding-box centre in the robot base frame (z up);
# quaternion = [x, y, z, w].
objects:
  - label: bearing_ring
    position: [0.5, 0.16, 0.048]
    quaternion: [0.0, 0.0, 0.0, 1.0]
  - label: ring_box
    position: [0.45, -0.25, 0.015]
    quaternion: [0.0, 0.0, 0.0, 1.0]
  - label: measurement_station
    position: [0.5, 0.16, 0.055]
    quaternion: [0.0, 0.0, 0.0, 1.0]
