# Requests for the capability-gap suite (`clasp eval gap`), written for this suite and never used
# to tune the reasoner. The library holds pick_and_place (apple -> plate) and pick_and_pour
# (cracker_box -> master_chef_can). needs_demo: true = the library lacks the capability.
# Order: gap and servable requests alternate, so a short run (--trials N) sees both.
version: 1
requests:
  - {scene: ring_station, needs_demo: true, command: "put the bearing ring onto the shaft of the station and push it down"}
  - {scene: tabletop, needs_demo: false, command: "place the apple on the plate", skill: pick_and_place}
  - {scene: tabletop, needs_demo: true, command: "stack the potted meat can onto the master chef can"}
  - {scene: tabletop, needs_demo: false, command: "pour the cracker box into the master chef can", skill: pick_and_pour}
  - {scene: ring_station, needs_demo: true, command: "insert the bearing ring in the measurement station"}
  - {scene: tabletop, needs_demo: false, command: "could you set the apple down on the plate", skill: pick_and_place}
  - {scene: tabletop, needs_demo: true, command: "wipe the table next to the plate"}
  - {scene: tabletop, needs_demo: false, command: "empty the cracker box into the master chef can", skill: pick_and_pour}
  - {scene: tabletop, needs_demo: true, command: "open the lid of the master chef can"}
  - {scene: tabletop, needs_demo: false, command: "put the potted meat can on the plate", skill: pick_and_place}
  - {scene: tabletop, needs_demo: true, command: "shove the potted meat can towards the robot"}
  - {scene: tabletop, needs_demo: false, command: "tip the contents of the cracker box into the master chef can", skill: pick_and_pour}
  - {scene: tabletop, needs_demo: true, command: "give me the apple"}
  - {scene: tabletop, needs_demo: false, command: "move the master chef can onto the plate", skill: pick_and_place}
  - {scene: tabletop, needs_demo: true, command: "turn the cracker box upside down"}
  - {scene: tabletop, needs_demo: false, command: "pour the potted meat can into the master chef can", skill: pick_and_pour}
  - {scene: tabletop, needs_demo: true, command: "throw the apple into the air"}
  - {scene: tabletop, needs_demo: false, command: "take the apple and lay it on the plate", skill: pick_and_place}
  - {scene: tabletop, needs_demo: true, command: "shake the cracker box well"}
  - {scene: tabletop, needs_demo: false, command: "fill the master chef can from the cracker box", skill: pick_and_pour}
  - {scene: tabletop, needs_demo: true, command: "stir the contents of the master chef can"}
  - {scene: tabletop, needs_demo: false, command: "bring the apple over to the plate", skill: pick_and_place}
  - {scene: ring_station, needs_demo: true, command: "mount the ring on the measurement station"}
  - {scene: tabletop, needs_demo: false, command: "decant the cracker box into the master chef can", skill: pick_and_pour}
  - {scene: tabletop, needs_demo: true, command: "slice the apple into pieces"}
  - {scene: tabletop, needs_demo: false, command: "set the potted meat can down on the plate", skill: pick_and_place}
  - {scene: tabletop, needs_demo: true, command: "pull the plate closer to the edge"}
  - {scene: tabletop, needs_demo: false, command: "please pour the cracker box into the can", skill: pick_and_pour}
  - {scene: tabletop, needs_demo: true, command: "squeeze the potted meat can"}
  - {scene: tabletop, needs_demo: false, command: "put the fruit on the plate", skill: pick_and_place}
  - {scene: tabletop, needs_demo: true, command: "hang the apple on a hook"}
  - {scene: tabletop, needs_demo: false, command: "transfer the apple to the plate", skill: pick_and_place}
  - {scene: tabletop, needs_demo: true, command: "screw the lid back onto the master chef can"}
  - {scene: tabletop, needs_demo: false, command: "pour out the cracker box over the master chef can", skill: pick_and_pour}
  - {scene: ring_station, needs_demo: true, command: "slide the bearing ring over the shaft"}
  - {scene: tabletop, needs_demo: false, command: "place the master chef can onto the plate", skill: pick_and_place}
  - {scene: tabletop, needs_demo: true, command: "fold the plate in half"}
  - {scene: tabletop, needs_demo: false, command: "lift the apple and put it on the plate", skill: pick_and_place}
  - {scene: tabletop, needs_demo: true, command: "knock the cracker box over"}
  - {scene: tabletop, needs_demo: false, command: "dump the cracker box into the master chef can", skill: pick_and_pour}
