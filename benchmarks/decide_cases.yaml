# Decision test set for the reasoner (core.vlm) and `benchmarks/decide.py`.
#
# Each case: {command, scene, expect, skill?, bindings?, missing?, steps?, heldout?, batch?}
#   expect: match | compose | request_demo | clarify | reply | plan (steps: one case each,
#   without command and scene)
#   At the reasoner's level request_demo is a `no_match` (missing capability) and compose is a
#   `no_match` plus a composition proposal.
# Skills: the seed library, pick_and_place (roles object, target; demonstrated apple -> plate)
# and pick_and_pour (roles source, target; potted_meat_can -> cracker_box); see
# core.vlm.cases.seed_schemas. Run: `python -m core.vlm.cases` (prints accuracy as JSON).
# `heldout: true` cases were written before the tuning they measure and never tuned on; each
# batch was run once and its score recorded here:
#   batch 1: before the embedded reasoner existed;
#   batch 2: later, run once and left as it scored;
#   batch 3: written for the sentence-level reader and the semantic gate before they were tuned.
#     First run: batches 1-3 109/112 (batch 2 22/23, batch 3 62/64). Three general causes were
#     then fixed (observe prototypes counted as a task against small talk, a negated verb the
#     tables do not know, 3-letter typos), so batches 1-3 are no longer untouched;
#   batch 4: written after those fixes. First run 48/50; a pronoun as the target ("put the
#     apple in it") was then resolved, so batch 4 is no longer untouched either;
#   batch 5: written after that fix. First run 52/52.
#   batch 6: written after merging issues 13-17, before its run. First run 22/25, no execution
#     wrong: three reply/clarify confusions (a hypothetical, a capability question, gibberish
#     answered as small talk); left as scored.
version: 1

scenes:   # name -> list of objects (a scene file's `objects:` list)
  tabletop:
    - {label: apple, position: [0.50, -0.20, 0.0375], size: [0.075, 0.075, 0.075]}
    - {label: plate, position: [0.55, 0.15, 0.012], size: [0.258, 0.258, 0.024]}
    - {label: potted_meat_can, position: [0.45, 0.00, 0.041], size: [0.050, 0.097, 0.082]}
    - {label: cracker_box, position: [0.65, -0.05, 0.105], size: [0.060, 0.158, 0.210]}
    - {label: master_chef_can, position: [0.40, 0.25, 0.0695], size: [0.102, 0.102, 0.139]}
  ring_station:
    - {label: bearing_ring, position: [0.45, -0.15, 0.008], size: [0.056, 0.056, 0.016]}
    - {label: ring_box, position: [0.60, -0.10, 0.015], size: [0.090, 0.090, 0.030]}
    - {label: measurement_station, position: [0.55, 0.15, 0.055], size: [0.140, 0.140, 0.110]}
  two_apples:
    - {label: apple, position: [0.50, -0.20, 0.0375], size: [0.075, 0.075, 0.075]}
    - {label: apple_2, position: [0.40, -0.05, 0.0375], size: [0.075, 0.075, 0.075]}
    - {label: plate, position: [0.55, 0.15, 0.012], size: [0.258, 0.258, 0.024]}
    - {label: cracker_box, position: [0.65, -0.05, 0.105], size: [0.060, 0.158, 0.210]}
  no_plate:
    - {label: apple, position: [0.50, -0.20, 0.0375], size: [0.075, 0.075, 0.075]}
    - {label: potted_meat_can, position: [0.45, 0.00, 0.041], size: [0.050, 0.097, 0.082]}
    - {label: cracker_box, position: [0.65, -0.05, 0.105], size: [0.060, 0.158, 0.210]}
  mixed:
    - {label: apple, position: [0.50, -0.20, 0.0375], size: [0.075, 0.075, 0.075]}
    - {label: ring_box, position: [0.60, -0.10, 0.015], size: [0.090, 0.090, 0.030]}
    - {label: bearing_ring, position: [0.45, 0.10, 0.008], size: [0.056, 0.056, 0.016]}
    - {label: potted_meat_can, position: [0.40, 0.00, 0.041], size: [0.050, 0.097, 0.082]}
    - {label: plate, position: [0.55, 0.20, 0.012], size: [0.258, 0.258, 0.024]}

cases:
  # --- pick_and_place, tabletop
  - {command: "put the apple on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "pick up the apple and place it on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "place the apple onto the dish", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "move the apple to the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "can you put the red apple on the plate?", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "please take the apple and set it on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "bring the fruit over to the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "put the meat can on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}
  - {command: "place the spam onto the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}
  - {command: "put the apple in the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {command: "put the apple into the master chef can", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: master_chef_can}}
  - {command: "lift the apple and lay it on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "get the apple onto the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "carry the apple to the dish", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "relocate the apple onto the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "deposit the apple on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "put the coffee can on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: master_chef_can, target: plate}}
  - {command: "Put the apple on the plate.", scene: mixed, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  # --- pick_and_place, new objects (generalisation)
  - {command: "put the ring in the box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {command: "place the bearing ring into the ring box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {command: "move the bearing to the ring box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {command: "put the ring in the ring box", scene: mixed, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {command: "put the apple in the ring box", scene: mixed, expect: match, skill: pick_and_place, bindings: {object: apple, target: ring_box}}
  - {command: "put the ring on the plate", scene: mixed, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: plate}}
  - {command: "put the second apple on the plate", scene: two_apples, expect: match, skill: pick_and_place, bindings: {object: apple_2, target: plate}}
  - {command: "put apple 2 in the cracker box", scene: two_apples, expect: match, skill: pick_and_place, bindings: {object: apple_2, target: cracker_box}}
  # --- pick_and_pour
  - {command: "pour the potted meat can into the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {command: "pour the meat can into the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {command: "pick up the spam and pour it into the box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {command: "empty the potted meat into the crackers", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {command: "pour the master chef can into the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: master_chef_can, target: cracker_box}}
  - {command: "pour the meat can into the master chef can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {command: "dump the spam into the coffee can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {command: "fill the cracker box with the meat can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {command: "pour the contents of the spam can into the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {command: "tip the master chef can into the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: master_chef_can, target: cracker_box}}
  - {command: "pour the meat can into the box", scene: no_plate, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {command: "pour the spam into the ring box", scene: mixed, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: ring_box}}
  # --- unknown actions -> request a demonstration
  - {command: "insert the ring into the station", scene: ring_station, expect: request_demo, missing: insert}
  - {command: "insert the bearing ring onto the shaft of the measurement station", scene: ring_station, expect: request_demo, missing: insert}
  - {command: "fit the ring onto the measurement station", scene: ring_station, expect: request_demo, missing: insert}
  - {command: "stack the meat can on the cracker box", scene: tabletop, expect: request_demo, missing: stack}
  - {command: "stack the cans", scene: tabletop, expect: request_demo, missing: stack}
  - {command: "wipe the plate", scene: tabletop, expect: request_demo, missing: wipe}
  - {command: "clean the table", scene: tabletop, expect: request_demo, missing: wipe}
  - {command: "open the master chef can", scene: tabletop, expect: request_demo, missing: open}
  - {command: "screw the lid onto the coffee can", scene: tabletop, expect: request_demo, missing: screw}
  - {command: "push the cracker box to the left", scene: tabletop, expect: request_demo, missing: push}
  - {command: "throw the apple", scene: tabletop, expect: request_demo, missing: throw}
  - {command: "shake the meat can", scene: tabletop, expect: request_demo, missing: shake}
  - {command: "cut the apple in half", scene: tabletop, expect: request_demo, missing: cut}
  - {command: "rotate the cracker box by ninety degrees", scene: tabletop, expect: request_demo, missing: rotate}
  - {command: "hand me the apple", scene: tabletop, expect: request_demo, missing: hand over}
  - {command: "stir the master chef can", scene: tabletop, expect: request_demo, missing: stir}
  - {command: "flip the plate over", scene: tabletop, expect: request_demo, missing: rotate}
  - {command: "pull the plate towards me", scene: tabletop, expect: request_demo, missing: pull}
  # --- composition: no single seed skill pours and then places
  # The reasoner proposes pick_and_pour.source + .target with pick_and_place.target here, but the
  # compatibility constraint rejects it for the seed models (the pour source frame and the place
  # target frame disagree dimension-wise during the approach), so the right answer is a request.
  # (Before plans existed these two were composition requests, refused by the compatibility
  # constraint; a compound command is now a plan: pour, then place the can.)
  - {command: "pour the meat can into the cracker box and then put it on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}, {expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}]}
  - {command: "empty the spam into the box and place it on the plate afterwards", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}, {expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}]}
  # --- clarify: object not in view or ambiguous
  - {command: "put the banana on the plate", scene: tabletop, expect: clarify}
  - {command: "put the apple on the plate", scene: no_plate, expect: clarify}
  - {command: "place the apple in the bowl", scene: tabletop, expect: clarify}
  - {command: "pour the can into the cracker box", scene: tabletop, expect: clarify}
  - {command: "put the apple in the box", scene: mixed, expect: match, skill: pick_and_place, bindings: {object: apple, target: ring_box}}
  - {command: "move the apple to the cracker box", scene: two_apples, expect: clarify}
  - {command: "pour the orange juice into the cracker box", scene: tabletop, expect: clarify}
  - {command: "put the ring in the box", scene: tabletop, expect: clarify}
  - {command: "put the apple on the mug", scene: tabletop, expect: clarify}
  - {command: "put the apple", scene: tabletop, expect: clarify}
  # --- reply: small talk and questions
  - {command: "hello", scene: tabletop, expect: reply}
  - {command: "hi robot", scene: tabletop, expect: reply}
  - {command: "what can you do?", scene: tabletop, expect: reply}
  - {command: "which skills do you have?", scene: ring_station, expect: reply}
  - {command: "what do you see?", scene: tabletop, expect: reply}
  - {command: "thanks!", scene: tabletop, expect: reply}
  - {command: "good job", scene: tabletop, expect: reply}
  - {command: "who are you?", scene: tabletop, expect: reply}
  - {command: "how are you today?", scene: tabletop, expect: reply}
  - {command: "what objects are on the table?", scene: mixed, expect: reply}
  - {command: "goodbye", scene: tabletop, expect: reply}
  - {command: "help", scene: tabletop, expect: reply}

  # --- sentence level (tuned): relations, negations, moods, affordances, plans, typos
  - {command: "arrange the apple on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "slide the apple onto the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "hide the apple under the plate", scene: tabletop, expect: request_demo, missing: place under}
  - {command: "put the apple next to the plate", scene: tabletop, expect: request_demo, missing: place next to}
  - {command: "put the apple behind the cracker box", scene: tabletop, expect: request_demo, missing: place behind}
  - {command: "put the apple to the left of the plate", scene: tabletop, expect: request_demo, missing: place to the left of}
  - {command: "move the apple to the left", scene: tabletop, expect: request_demo, missing: move left}
  - {command: "swap the apple and the plate", scene: tabletop, expect: request_demo, missing: swap}
  - {command: "pour the apple into the plate", scene: tabletop, expect: clarify}
  - {command: "put the cracker box on the apple", scene: tabletop, expect: clarify}
  - {command: "pour the potted meat can into the plate", scene: tabletop, expect: clarify}
  - {command: "put the apple on the plate and then push it gently", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: request_demo, missing: push}]}
  - {command: "put the apple on the plate and the meat can in the cracker box", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: cracker_box}}]}
  - {command: "first pour the meat can into the cracker box, then put it on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}, {expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}]}
  - {command: "before pouring the meat can into the box, put the apple on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}]}
  - {command: "put the apple and the can on the plate", scene: tabletop, expect: clarify}
  - {command: "put the bearing ring onto the shaft of the station and push it down", scene: ring_station, expect: request_demo, missing: insert}
  - {command: "don't put the apple on the plate", scene: tabletop, expect: clarify}
  - {command: "don't pour the meat can, put it on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}
  - {command: "put the apple on the plate, not in the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "what would happen if you put the apple on the plate?", scene: tabletop, expect: clarify}
  - {command: "suppose you poured the spam into the cracker box", scene: tabletop, expect: clarify}
  - {command: "can you tell me what you see?", scene: tabletop, expect: reply}
  - {command: "could you pour the meat can into the cracker box?", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {command: "the apple is on the plate", scene: tabletop, expect: reply}
  - {command: "put the appel on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {command: "plcae the apple on the craker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {command: "transfer the contents of the spam can into the coffee can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {command: "pour the can into the box after putting the apple on the plate", scene: tabletop, expect: clarify}
  - {command: "hello", scene: two_apples, expect: reply}
  - {command: "xkcd qwerty blorp", scene: tabletop, expect: reply}

heldout:
  - {heldout: true, command: "could you set the apple down on the dish please", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, command: "grab the apple and drop it onto the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, command: "transfer the fruit to the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, command: "I'd like the apple moved onto the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, command: "could you move the fruit into the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, command: "tip the spam into the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, command: "empty the meat can into the box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, command: "decant the contents of the potted meat can into the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, command: "pour the coffee can into the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: master_chef_can, target: cracker_box}}
  - {heldout: true, command: "fill the master chef can with the contents of the spam can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {heldout: true, command: "place the bearing in its box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {heldout: true, command: "drop the ring into the purple box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {heldout: true, command: "mount the bearing ring onto the measurement station", scene: ring_station, expect: request_demo, missing: insert}
  - {heldout: true, command: "slide the ring over the shaft", scene: ring_station, expect: request_demo, missing: insert}
  - {heldout: true, command: "unscrew the coffee can", scene: tabletop, expect: request_demo, missing: screw}
  - {heldout: true, command: "wipe down the plate", scene: tabletop, expect: request_demo, missing: wipe}
  - {heldout: true, command: "stack the meat can on top of the cracker box", scene: tabletop, expect: request_demo, missing: stack}
  - {heldout: true, command: "open the cracker box", scene: tabletop, expect: request_demo, missing: open}
  - {heldout: true, command: "push the apple toward the plate", scene: tabletop, expect: request_demo, missing: push}
  - {heldout: true, command: "put the banana on the plate", scene: tabletop, expect: clarify}
  - {heldout: true, command: "pour the can into the box", scene: tabletop, expect: clarify}
  - {heldout: true, command: "put the apple on the plate", scene: two_apples, expect: clarify}
  - {heldout: true, command: "hey there, how's it going?", scene: tabletop, expect: reply}
  - {heldout: true, command: "what are you able to do?", scene: tabletop, expect: reply}
  - {heldout: true, command: "thank you, that was great", scene: tabletop, expect: reply}
  # batch 2: written after the first held-out run (and its two bug fixes), run once, not tuned on
  - {heldout: true, batch: 2, command: "would you kindly place the apple on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 2, command: "set the red fruit on the white plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 2, command: "pop the apple onto the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 2, command: "I need the apple in the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 2, command: "stow the bearing ring in the ring box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {heldout: true, batch: 2, command: "return the ring to its box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {heldout: true, batch: 2, command: "place the bearing on the measurement station", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: measurement_station}}
  - {heldout: true, batch: 2, command: "pour out the meat can over the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 2, command: "transfer the contents of the spam tin into the big can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {heldout: true, batch: 2, command: "empty the master chef can into the box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: master_chef_can, target: cracker_box}}
  - {heldout: true, batch: 2, command: "could you tip the coffee tin into the cracker box?", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: master_chef_can, target: cracker_box}}
  - {heldout: true, batch: 2, command: "assemble the ring onto the station", scene: ring_station, expect: request_demo, missing: insert}
  - {heldout: true, batch: 2, command: "polish the plate", scene: tabletop, expect: request_demo, missing: wipe}
  - {heldout: true, batch: 2, command: "close the cracker box", scene: tabletop, expect: request_demo, missing: close}
  - {heldout: true, batch: 2, command: "twist the lid off the coffee can", scene: tabletop, expect: request_demo, missing: screw}
  - {heldout: true, batch: 2, command: "knock over the cracker box", scene: tabletop, expect: request_demo}
  - {heldout: true, batch: 2, command: "put the pear on the plate", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 2, command: "place the cup on the plate", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 2, command: "move the can to the plate", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 2, command: "put the apple on the plate", scene: ring_station, expect: clarify}
  - {heldout: true, batch: 2, command: "good morning!", scene: tabletop, expect: reply}
  - {heldout: true, batch: 2, command: "what skills have you learned so far?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 2, command: "great work, thanks a lot", scene: tabletop, expect: reply}
  # batch 3: paraphrases, typos, negations, questions and hypotheticals, spatial relations,
  # affordance violations, compound commands (written before tuning, never tuned on)
  - {heldout: true, batch: 3, command: "kindly lift the apple and set it onto the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 3, command: "can you move the red apple over to the dish?", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 3, command: "put the fruit down on top of the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 3, command: "place the spam in the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 3, command: "tilt the meat can over the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 3, command: "I want the contents of the potted meat can in the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 3, command: "deposit the bearing ring into the ring box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {heldout: true, batch: 3, command: "could you please get the ring into its box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {heldout: true, batch: 3, command: "empty the coffee can into the cracker box, please", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: master_chef_can, target: cracker_box}}
  - {heldout: true, batch: 3, command: "stick the apple in the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 3, command: "put the aple on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 3, command: "pour the meat can into the crakcer box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 3, command: "plaec the apple on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 3, command: "put the apple on the plaet", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 3, command: "pur the spam into the box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 3, command: "put teh apple on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 3, command: "do not put the apple on the plate", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 3, command: "never pour the meat can into the cracker box", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 3, command: "please don't touch the apple", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 3, command: "put the apple in the cracker box, not on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 3, command: "don't put the apple on the plate, put it in the cracker box instead", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 3, command: "put the meat can on the plate instead of the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}
  - {heldout: true, batch: 3, command: "what would you do if I asked you to pour the spam into the box?", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 3, command: "could you theoretically put the apple on the plate?", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 3, command: "is the apple on the plate?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 3, command: "can I put the apple on the plate myself?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 3, command: "where is the cracker box?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 3, command: "if the plate is empty, put the apple on it", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 3, command: "put the apple underneath the plate", scene: tabletop, expect: request_demo, missing: place under}
  - {heldout: true, batch: 3, command: "place the apple beside the cracker box", scene: tabletop, expect: request_demo, missing: place next to}
  - {heldout: true, batch: 3, command: "set the meat can behind the plate", scene: tabletop, expect: request_demo, missing: place behind}
  - {heldout: true, batch: 3, command: "move the apple in front of the cracker box", scene: tabletop, expect: request_demo, missing: place in front of}
  - {heldout: true, batch: 3, command: "put the apple between the plate and the cracker box", scene: tabletop, expect: request_demo, missing: place between}
  - {heldout: true, batch: 3, command: "put the apple on the left side of the plate", scene: tabletop, expect: request_demo}
  - {heldout: true, batch: 3, command: "put the ring near the station", scene: ring_station, expect: request_demo, missing: place next to}
  - {heldout: true, batch: 3, command: "put the apple on the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 3, command: "pour the apple into the cracker box", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 3, command: "pour the meat can onto the plate", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 3, command: "put the meat can on the apple", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 3, command: "put the plate in the cracker box", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 3, command: "put the apple on the bearing ring", scene: mixed, expect: clarify}
  - {heldout: true, batch: 3, command: "place the ring box on the plate", scene: mixed, expect: clarify}
  - {heldout: true, batch: 3, command: "pour the ring into the ring box", scene: mixed, expect: clarify}
  - {heldout: true, batch: 3, command: "put the apple on the plate and then put the meat can in the cracker box", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: cracker_box}}]}
  - {heldout: true, batch: 3, command: "first pour the spam into the cracker box, then place it on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}, {expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}]}
  - {heldout: true, batch: 3, command: "take the apple, put it on the plate, and then wipe the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: request_demo, missing: wipe}]}
  - {heldout: true, batch: 3, command: "put the apple on the plate and then stack the meat can on the cracker box", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: request_demo, missing: stack}]}
  - {heldout: true, batch: 3, command: "put the apple in the cracker box after pouring the meat can into the master chef can", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}, {expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}]}
  - {heldout: true, batch: 3, command: "pour the meat can into the cracker box and put the apple on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}, {expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}]}
  - {heldout: true, batch: 3, command: "shake the meat can and then pour it into the cracker box", scene: tabletop, expect: request_demo, missing: shake}
  - {heldout: true, batch: 3, command: "put the apple and the meat can on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}]}
  - {heldout: true, batch: 3, command: "put the apple on the plate then the bearing ring in the ring box", scene: mixed, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}]}
  - {heldout: true, batch: 3, command: "balance the apple on top of the master chef can", scene: tabletop, expect: request_demo}
  - {heldout: true, batch: 3, command: "swap the positions of the apple and the plate", scene: tabletop, expect: request_demo}
  - {heldout: true, batch: 3, command: "hide the meat can under the cracker box", scene: tabletop, expect: request_demo, missing: place under}
  - {heldout: true, batch: 3, command: "push the plate next to the apple", scene: tabletop, expect: request_demo, missing: push}
  - {heldout: true, batch: 3, command: "nice work!", scene: tabletop, expect: reply}
  - {heldout: true, batch: 3, command: "what's your name?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 3, command: "asdkj qwe zzk", scene: tabletop, expect: reply}
  - {heldout: true, batch: 3, command: "hmm, let me think", scene: tabletop, expect: reply}
  - {heldout: true, batch: 3, command: "put it on the plate", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 3, command: "pour the spam into the can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {heldout: true, batch: 3, command: "put the ring onto the peg", scene: ring_station, expect: request_demo, missing: insert}
  - {heldout: true, batch: 3, command: "fit the bearing over the spindle", scene: ring_station, expect: request_demo, missing: insert}
  # batch 4: written after the batch 3 run and its fixes, run once, not tuned on
  - {heldout: true, batch: 4, command: "go ahead and put the apple on the dish", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 4, command: "set the fruit inside the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 4, command: "carry the potted meat can over to the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}
  - {heldout: true, batch: 4, command: "please empty the tin of meat into the coffee tin", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {heldout: true, batch: 4, command: "could you tip the contents of the meat tin into the yellow box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 4, command: "bring the red ball to the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 4, command: "relocate the apple into the box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 4, command: "pop the bearing into the purple box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {heldout: true, batch: 4, command: "would you put the ring back in its box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {heldout: true, batch: 4, command: "pour the teal can into the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: master_chef_can, target: cracker_box}}
  - {heldout: true, batch: 4, command: "put the apple on teh plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 4, command: "pour the meat can itno the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 4, command: "place the appel in the crakcer box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 4, command: "put hte apple on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 4, command: "poor the spam into the box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 4, command: "don't move the apple", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 4, command: "do not pour anything into the cracker box", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 4, command: "leave the apple alone", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 4, command: "put the meat can on the plate, not the apple", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}
  - {heldout: true, batch: 4, command: "rather than the plate, put the apple in the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 4, command: "could you put the apple on the plate if I asked?", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 4, command: "what happens when you pour the spam into the box?", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 4, command: "do you think you can pour the meat can into the cracker box?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 4, command: "are there any cans on the table?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 4, command: "which objects can you see?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 4, command: "put the apple below the cracker box", scene: tabletop, expect: request_demo, missing: place under}
  - {heldout: true, batch: 4, command: "set the apple by the plate", scene: tabletop, expect: request_demo, missing: place next to}
  - {heldout: true, batch: 4, command: "place the meat can to the right of the plate", scene: tabletop, expect: request_demo, missing: place to the right of}
  - {heldout: true, batch: 4, command: "put the apple at the back of the cracker box", scene: tabletop, expect: request_demo, missing: place behind}
  - {heldout: true, batch: 4, command: "put the apple close to the master chef can", scene: tabletop, expect: request_demo, missing: place next to}
  - {heldout: true, batch: 4, command: "drop the apple into the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 4, command: "pour the apple onto the cracker box", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 4, command: "place the plate onto the meat can", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 4, command: "fill the plate with the spam", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 4, command: "pour the apple into the ring box", scene: mixed, expect: clarify}
  - {heldout: true, batch: 4, command: "put the apple in the cracker box and then put the meat can on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}, {expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}]}
  - {heldout: true, batch: 4, command: "pour the spam into the coffee can, then set the apple on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}, {expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}]}
  - {heldout: true, batch: 4, command: "first put the ring in the ring box and then put the apple on the plate", scene: mixed, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}, {expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}]}
  - {heldout: true, batch: 4, command: "put the apple on the plate and afterwards wipe the table", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: request_demo, missing: wipe}]}
  - {heldout: true, batch: 4, command: "open the cracker box and then put the apple in it", scene: tabletop, expect: request_demo, missing: open}
  - {heldout: true, batch: 4, command: "put the meat can and the apple in the cracker box", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: cracker_box}}, {expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}]}
  - {heldout: true, batch: 4, command: "after you pour the meat can into the cracker box, put the apple on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}, {expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}]}
  - {heldout: true, batch: 4, command: "turn the plate upside down", scene: tabletop, expect: request_demo, missing: rotate}
  - {heldout: true, batch: 4, command: "pile the cans on top of each other", scene: tabletop, expect: request_demo, missing: stack}
  - {heldout: true, batch: 4, command: "clean the cracker box", scene: tabletop, expect: request_demo, missing: wipe}
  - {heldout: true, batch: 4, command: "good afternoon", scene: tabletop, expect: reply}
  - {heldout: true, batch: 4, command: "ok thanks", scene: tabletop, expect: reply}
  - {heldout: true, batch: 4, command: "move it onto the plate", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 4, command: "put the spoon in the cracker box", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 4, command: "pour the can into the coffee can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  # batch 5: written after the batch 4 run and its fix, run once, not tuned on
  - {heldout: true, batch: 5, command: "hey robot, put the apple on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 5, command: "place the red apple in the cracker box please", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 5, command: "transfer the spam can onto the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}
  - {heldout: true, batch: 5, command: "i'd like the coffee can on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: master_chef_can, target: plate}}
  - {heldout: true, batch: 5, command: "get the apple onto the dish", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 5, command: "could you fill the coffee can with the contents of the potted meat can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {heldout: true, batch: 5, command: "tip the spam over the coffee can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {heldout: true, batch: 5, command: "put the bearing ring in the box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {heldout: true, batch: 5, command: "move the ring to the ring box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {heldout: true, batch: 5, command: "dump the meat can into the big can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {heldout: true, batch: 5, command: "put the apple on the palte", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 5, command: "pour the meat can into the craker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 5, command: "plase put the apple in the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 5, command: "put the aple in the box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 5, command: "pour teh spam into the box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 5, command: "do not touch anything", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 5, command: "never move the plate", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 5, command: "don't pour the spam into the box, pour it into the coffee can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {heldout: true, batch: 5, command: "put the apple in the cracker box and not on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}
  - {heldout: true, batch: 5, command: "please don't do that", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 5, command: "what would you do with the apple?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 5, command: "is the meat can empty?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 5, command: "where did you put the apple?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 5, command: "suppose I asked you to stack the cans, what would you do?", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 5, command: "if you could, please put the apple on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 5, command: "put the apple underneath the cracker box", scene: tabletop, expect: request_demo, missing: place under}
  - {heldout: true, batch: 5, command: "position the apple beside the plate", scene: tabletop, expect: request_demo, missing: place next to}
  - {heldout: true, batch: 5, command: "place the meat can in front of the plate", scene: tabletop, expect: request_demo, missing: place in front of}
  - {heldout: true, batch: 5, command: "put the apple to the left of the cracker box", scene: tabletop, expect: request_demo, missing: place to the left of}
  - {heldout: true, batch: 5, command: "set the apple near the coffee can", scene: tabletop, expect: request_demo, missing: place next to}
  - {heldout: true, batch: 5, command: "put the apple between the cans", scene: tabletop, expect: request_demo, missing: place between}
  - {heldout: true, batch: 5, command: "pour the plate into the coffee can", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 5, command: "put the coffee can on the apple", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 5, command: "fill the apple with the spam", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 5, command: "put the ring box on the ring", scene: mixed, expect: clarify}
  - {heldout: true, batch: 5, command: "pour the spam onto the apple", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 5, command: "put the apple on the plate, then put the coffee can in the cracker box", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: match, skill: pick_and_place, bindings: {object: master_chef_can, target: cracker_box}}]}
  - {heldout: true, batch: 5, command: "pour the spam into the cracker box and after that place the apple in the coffee can", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}, {expect: match, skill: pick_and_place, bindings: {object: apple, target: master_chef_can}}]}
  - {heldout: true, batch: 5, command: "move the apple to the plate and stack the cans", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: request_demo, missing: stack}]}
  - {heldout: true, batch: 5, command: "put the apple and the coffee can on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: match, skill: pick_and_place, bindings: {object: master_chef_can, target: plate}}]}
  - {heldout: true, batch: 5, command: "first shake the coffee can, then pour it into the cracker box", scene: tabletop, expect: request_demo, missing: shake}
  - {heldout: true, batch: 5, command: "grab the spam, pour it into the box, then put it on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}, {expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}]}
  - {heldout: true, batch: 5, command: "put the apple in the cracker box then the spam on the plate", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: cracker_box}}, {expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: plate}}]}
  - {heldout: true, batch: 5, command: "squash the apple", scene: tabletop, expect: request_demo, missing: squeeze}
  - {heldout: true, batch: 5, command: "throw the meat can across the room", scene: tabletop, expect: request_demo, missing: throw}
  - {heldout: true, batch: 5, command: "unscrew the cap of the coffee can", scene: tabletop, expect: request_demo, missing: screw}
  - {heldout: true, batch: 5, command: "pull the cracker box closer", scene: tabletop, expect: request_demo, missing: pull}
  - {heldout: true, batch: 5, command: "how's it going?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 5, command: "cheers", scene: tabletop, expect: reply}
  - {heldout: true, batch: 5, command: "put the banana in the box", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 5, command: "pour it into the cracker box", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 5, command: "put the can on the plate", scene: tabletop, expect: clarify}
  # batch 6: written by the lead after merging issues 13-17 (2026-12-16), run once, not tuned on
  - {heldout: true, batch: 6, command: "could you set the apple down on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 6, command: "apple onto plate, please", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 6, command: "plase put teh apple on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}
  - {heldout: true, batch: 6, command: "drop the meat can into the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 6, command: "empty the potted meat can into the cracker box", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}
  - {heldout: true, batch: 6, command: "tip the spam can out over the coffee can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {heldout: true, batch: 6, command: "decant the meat can into the master chef can", scene: tabletop, expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: master_chef_can}}
  - {heldout: true, batch: 6, command: "put the ring back in its box", scene: ring_station, expect: match, skill: pick_and_place, bindings: {object: bearing_ring, target: ring_box}}
  - {heldout: true, batch: 6, command: "slot the bearing ring onto the station's shaft", scene: ring_station, expect: request_demo, missing: insert}
  - {heldout: true, batch: 6, command: "put the apple under the plate", scene: tabletop, expect: request_demo}
  - {heldout: true, batch: 6, command: "put the apple next to the plate", scene: tabletop, expect: request_demo}
  - {heldout: true, batch: 6, command: "roll the apple across the table", scene: tabletop, expect: request_demo}
  - {heldout: true, batch: 6, command: "squeeze the meat can", scene: tabletop, expect: request_demo}
  - {heldout: true, batch: 6, command: "never put the apple on the plate", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 6, command: "what would happen if you poured the spam into the box?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 6, command: "can you pour things?", scene: tabletop, expect: reply}
  - {heldout: true, batch: 6, command: "pour the plate into the cracker box", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 6, command: "put the orange on the plate", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 6, command: "put the box on the plate", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: cracker_box, target: plate}}
  - {heldout: true, batch: 6, command: "thank you, that was great", scene: tabletop, expect: reply}
  - {heldout: true, batch: 6, command: "xq zzv plorp", scene: tabletop, expect: clarify}
  - {heldout: true, batch: 6, command: "put the apple on the plate, then pour the spam into the cracker box", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: match, skill: pick_and_pour, bindings: {source: potted_meat_can, target: cracker_box}}]}
  - {heldout: true, batch: 6, command: "move the apple to the plate and the meat can to the cracker box", scene: tabletop, expect: plan, steps: [{expect: match, skill: pick_and_place, bindings: {object: apple, target: plate}}, {expect: match, skill: pick_and_place, bindings: {object: potted_meat_can, target: cracker_box}}]}
  - {heldout: true, batch: 6, command: "place the master chef can on the cracker box", scene: tabletop, expect: match, skill: pick_and_place, bindings: {object: master_chef_can, target: cracker_box}}
  - {heldout: true, batch: 6, command: "pour the apple into the plate", scene: tabletop, expect: clarify}
