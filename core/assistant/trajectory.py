"""A skill's trajectory for the scene as perceived, leaving from where the arm is.

Every execution (the assistant's, the evaluation's trials) gets its trajectory here: the frames
of the bound objects in the skill's convention (:mod:`core.assistant.frames`) and the TP-KMP's
fused prediction for them, whose opening is replaced by a smooth move from the arm's current
pose (:func:`leave_from`).

Why: each demonstration left from wherever the demonstrator's arm was, and the object frames
record that departure relative to the objects. Once the objects stand elsewhere the departure
maps elsewhere too: a pick learned beside the robot starts 30 cm off, towards the base, when its
object is across the table (the object suite's first dev run: 4 of 25 trials stopped there,
leaving the workspace or at a joint's speed limit). The demonstrations do not constrain that
stretch (every frame is loose there); what they agree on starts where the fused prediction first
becomes certain, the approach to the first object. Up to there the arm moves from its pose to
the prediction along a minimum-jerk path in the same phase window.
"""

from __future__ import annotations

import numpy as np

from core.assistant.frames import skill_frames
from core.perception.types import Observation
from core.tpkmp import Trajectory
from core.tpkmp.poses import quat_exp, quat_log, quat_multiply

__all__ = ["START_CERTAIN", "leave_from", "skill_trajectory"]

START_CERTAIN = 0.02
"""Position std (m, largest axis) of the fused prediction from which the demonstrations govern
the motion: before it, the arm leaves from its own pose (:func:`leave_from`)."""


def leave_from(traj: Trajectory, position, quaternion,
               level: float = START_CERTAIN) -> Trajectory:
    """``traj`` with its loose opening replaced by a move from the pose ``(position,
    quaternion)``.

    The opening runs up to the first sample whose position std (largest axis, from the fused
    covariance) is at most ``level``; over it, position and orientation go from the given pose
    to that sample's along a minimum-jerk profile in phase, the gripper as predicted. A
    trajectory certain from its first sample is returned unchanged but for its first pose.

    Parameters
    ----------
    traj : Trajectory
    position : array, shape (3,)
    quaternion : array, shape (4,)
        ``[x, y, z, w]``.
    level : float
        Std (m) at which the demonstrations take over.
    """
    sd = np.sqrt(np.diagonal(traj.covariance, axis1=1, axis2=2)[:, :3].max(axis=1))
    certain = np.flatnonzero(sd <= level)
    k = int(certain[0]) if certain.size else len(sd) // 4
    pos = traj.position.copy()
    quat = traj.quaternion.copy()
    p0 = np.asarray(position, float)
    q0 = np.asarray(quaternion, float) / np.linalg.norm(quaternion)
    if k == 0:
        pos[0], quat[0] = p0, q0 if q0 @ quat[0] >= 0 else -q0
        return Trajectory(traj.phase, pos, quat, traj.gripper, traj.covariance, traj.duration)
    s = (traj.phase[: k + 1] - traj.phase[0]) / max(traj.phase[k] - traj.phase[0], 1e-12)
    b = 10 * s**3 - 15 * s**4 + 6 * s**5
    pos[: k + 1] = p0 + b[:, None] * (pos[k] - p0)
    qk = quat[k]
    if q0 @ qk < 0:
        q0 = -q0
    rel = quat_log(quat_multiply(qk, q0 * np.array([-1.0, -1.0, -1.0, 1.0]))[None])[0]
    quat[: k + 1] = quat_multiply(quat_exp(b[:, None] * rel[None]), np.broadcast_to(q0, (k + 1, 4)))
    # keep the sign continuous after the splice
    for i in range(k + 1, len(quat)):
        if quat[i] @ quat[i - 1] < 0:
            quat[i:] *= -1.0
            break
    return Trajectory(traj.phase, pos, quat, traj.gripper, traj.covariance, traj.duration)


def skill_trajectory(skill, observation: Observation, bindings: dict[str, str],
                     start: tuple[np.ndarray, np.ndarray] | None = None, *,
                     symmetric: bool = True, samples_per_second: float = 50.0) -> Trajectory:
    """The trajectory of ``skill`` for the bound objects' perceived poses.

    Parameters
    ----------
    skill : Skill
    observation : Observation
        Where the objects are (perceived).
    bindings : dict of str to str
        Frame role -> label in ``observation``.
    start : (array (3,), array (4,)), optional
        The TCP's current position and quaternion ``[x, y, z, w]``: the trajectory leaves from
        there (:func:`leave_from`); None keeps the prediction as it is.
    symmetric : bool
        The symmetric-frame choice of :func:`core.assistant.frames.frame_of`.
    samples_per_second : float
        Sampling of the returned trajectory over the skill's duration (at least 100 samples).

    Returns
    -------
    Trajectory
    """
    frames = skill_frames(skill, observation, bindings, symmetric=symmetric)
    T = max(100, int(skill.duration * samples_per_second))
    traj = skill.model.predict(frames, np.linspace(0.0, 1.0, T))
    return traj if start is None else leave_from(traj, *start)
