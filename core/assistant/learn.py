"""Learning a skill: raw recordings on disk first, then frames, schema, TP-KMP, library."""

from __future__ import annotations

import time
from collections.abc import Callable

from core.assistant.events import Event
from core.assistant.frames import (
    HELD_ANCHOR,
    demonstrated_bearings,
    demonstrated_yaws,
    placements,
    recording_frames,
)
from core.perception.types import DetectedObject, Observation
from core.robot.recording import Recording
from core.tpkmp import TPKMP, Demonstration
from core.vlm.motion import summarize
from core.vlm.reasoner import Reasoner
from core.vlm.schema import SkillSchema
from skill_library.library import SkillLibrary
from skill_library.skill import Skill, make_provenance

__all__ = ["MAX_DEMOS", "MIN_DEMOS", "LearningError", "fit_model", "frame_references",
           "learn_skill", "unique_name"]

MIN_DEMOS = 2
MAX_DEMOS = 5


class LearningError(ValueError):
    """The demonstrations cannot make a skill (too few, no frames, inconsistent objects)."""


def observation_of(recording: Recording) -> Observation:
    """The scene a recording started in, as an observation (ground truth at demonstration)."""
    return Observation([DetectedObject(o["label"], o["position"], o["quaternion"], o["size"],
                                       1.0, "truth") for o in recording.objects])


def unique_name(library: SkillLibrary, name: str) -> str:
    """``name``, or ``name_2``, ``name_3``, ... if taken."""
    if name not in library:
        return name
    k = 2
    while f"{name}_{k}" in library:
        k += 1
    return f"{name}_{k}"


LEARN_HYPER = {"extrapolation": True, "displacement": True, "orientation_lever": 0.5,
               "remoteness": 4.0}
"""What CLASP's learning sets beyond the TP-KMP defaults (:data:`core.tpkmp.model.DEFAULTS`):
extrapolation-aware fusion (:mod:`core.tpkmp.arrangement`) with its additive part (a loose
frame no surer of the hand than how far the other frames moved from where the demonstrations
put them, :func:`core.tpkmp.arrangement.displacement`), and the orientation lever (a frame
no surer of the hand's turn than of its place, ``orientation_lever`` in
:data:`~core.tpkmp.model.DEFAULTS`), and remoteness (a frame far from the hand, against
the nearest one, counts as loose for the additive part: ``remoteness`` there). They matter
most with two demonstrations: on the dev
split's 2-demonstration pour the fused hand stood 15-42 mm off the can frame's pour and closed
on the box 21-174 degrees off its axis; with them, within 1 mm and 1.3 degrees (dev
2-demonstration pours 18/24 against 10/24, base seeds 3-5; test 7/15 against 5/15). Where the
two demonstrations put the can in about the same place relative to the box, the can frame was
as sure of the grasp as the box frame and the fingers closed 2-22 cm from the box frame's grasp
(dev base seed 5, seven of eight layouts); with remoteness, within 1 mm. Not the
orientation coupling (:mod:`core.tpkmp.coupling`): measured again on dev at `7c845b9`, it
mends the grasp yaw but turns the hand later and faster in the transit (dev pose base seed 4
configuration 5: a branch switch and a tracking stop in every variant)."""


def fit_model(recordings: list[Recording], schema: SkillSchema, convention: str = HELD_ANCHOR,
              **hyper) -> TPKMP:
    """Train the TP-KMP of ``schema``'s frames (roles bound to its default objects), the frames
    built in ``convention`` (see :mod:`core.assistant.frames`); ``hyper`` overrides
    :data:`LEARN_HYPER` and the TP-KMP defaults."""
    roles = {role: schema.parameters[role].object for role in schema.object_order}
    placed = placements(schema)
    demos = []
    for i, rec in enumerate(recordings):
        try:
            frames = recording_frames(rec.objects, roles, convention=convention,
                                      placements=placed)
        except KeyError as exc:
            raise LearningError(f"demonstration {i + 1}: {exc.args[0]}") from exc
        demos.append(Demonstration(rec.time, rec.position, rec.quaternion, rec.gripper, frames))
    return TPKMP.fit(demos, frames=list(schema.object_order), **{**LEARN_HYPER, **hyper})


def _demonstrated_frames(recordings: list[Recording], schema: SkillSchema,
                         convention: str) -> tuple[list[dict], dict[str, str]]:
    """Each recording's frames (role -> Frame) and the role -> label map of the schema."""
    labels = {role: schema.parameters[role].object for role in schema.object_order}
    frames = [recording_frames(r.objects, labels, convention=convention,
                               placements=placements(schema)) for r in recordings]
    return frames, labels


def frame_references(recordings: list[Recording], schema: SkillSchema,
                     convention: str = HELD_ANCHOR) -> dict[str, dict[str, float]]:
    """The provenance's demonstrated references of the symmetric frames, from one pass over the
    recordings' frames: ``frame_yaw`` the mean yaw of each frame with a discrete symmetry
    (:func:`core.assistant.frames.demonstrated_yaws`), ``frame_bearing`` the mean bearing of
    each frame symmetric about z (:func:`core.assistant.frames.demonstrated_bearings`)."""
    frames = _demonstrated_frames(recordings, schema, convention)
    return {"frame_yaw": demonstrated_yaws(*frames),
            "frame_bearing": demonstrated_bearings(*frames)}


def learn_skill(
    recordings: list[Recording],
    library: SkillLibrary,
    reasoner: Reasoner,
    *,
    name_hint: str | None = None,
    scene: str = "",
    emit: Callable[[Event], None] | None = None,
    hyper: dict | None = None,
) -> Skill:
    """Turn 2-5 demonstrations into a skill in ``library``.

    The raw recordings are written to the library before training, so a failure later (or a
    crash) loses nothing. Raises :class:`LearningError` with a clear reason on bad input.
    """
    emit = emit or (lambda e: None)
    n = len(recordings)
    if n < MIN_DEMOS:
        raise LearningError(f"a skill needs at least {MIN_DEMOS} demonstrations; got {n}")
    if n > MAX_DEMOS:
        raise LearningError(f"at most {MAX_DEMOS} demonstrations are used; got {n}")
    motion = summarize(recordings)
    if not motion.frames:
        raise LearningError("the demonstrations show no interaction with any object "
                            "(no grasp, release or approach): nothing to learn a frame from")
    obs = observation_of(recordings[0])
    schema = reasoner.write_schema(motion, obs, name_hint=name_hint)
    schema, fixes = reasoner.verify_schema(schema, motion, obs)
    for fix in fixes:
        emit(Event("info", f"schema check: {fix}", {"fix": fix}))
    name = unique_name(library, schema.skill_name)
    if name != schema.skill_name:
        schema = SkillSchema.from_dict({**schema.to_dict(), "skill_name": name})
    library.save_recordings(name, recordings)
    t0 = time.perf_counter()
    model = fit_model(recordings, schema, **(hyper or {}))
    seconds = time.perf_counter() - t0
    emit(Event("skill_trained", f"trained **{name}** on {n} demonstrations in {seconds:.2f} s "
               f"(frames: {', '.join(schema.object_order)})",
               {"skill": name, "frames": list(schema.object_order), "seconds": seconds,
                "motion": motion.to_dict()}))
    demonstrator = str(recordings[0].meta.get("demonstrator", "unknown"))
    skill = Skill(name, model, schema, list(recordings),
                  make_provenance(scene=scene or str(recordings[0].meta.get("scene", "")),
                                  demonstrator=demonstrator, n_demos=n,
                                  hyperparameters=dict(hyper or {}), frames=HELD_ANCHOR,
                                  **frame_references(recordings, schema)))
    library.add(skill, overwrite=True)
    emit(Event("skill_added", f"added **{name}** to the library: {schema.explanation}",
               {"skill": name, "schema": schema.to_dict()}))
    return skill
