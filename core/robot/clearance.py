"""Does the arm, along a planned path, touch what it should not? Collisions checked before a run.

The inverse kinematics of :mod:`core.robot.plan` says whether the arm can take the poses of a
path; it does not see the objects. A posture the IK finds may put the forearm through the box
the hand carries, or the hand into the can beside the box it reaches for (the pose suite's dev
runs: contact stops of links 4, 5 and 7 against the held cracker box and the master chef can).
:class:`PlanningScene` rebuilds what perception reported (catalogue geometry for the labels it
knows, the measured box for ``unknown`` objects; never the simulator's truth) with the Panda in
a private PyBullet client and checks each planned posture:

- the arm's links up to the wrist (0-7) against every object, the carried one included, with
  :data:`LINK_MARGIN` clearance;
- the hand and fingers against every object with :data:`HAND_MARGIN`, except an object the
  path grasps while it is held and in the unbroken run of touching samples that leads into the
  hold and out of it (the demonstrations bring the fingers around it there); a finger clipping
  the box on the way to it, with clear samples before the grasp, is a collision (the pose
  suite's dev run: a finger caught the box's corner 10 s before the grasp, 60 N, and the hand
  fell 10 cm behind).

A carried object follows the TCP rigidly from the sample where the gripper closes on it (the
object nearest the TCP there) until it opens. The table is not checked (the hand works close to
it by demonstration; the world's own filter keeps the upper links from it).
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from core.objects import GRIPPER_CLOSED, base_label
from core.objects.catalogue import OBJECTS
from core.perception.types import Observation
from core.robot.arm import GRIPPER_MAX, HAND_LINK
from core.robot.model import N_ARM, PANDA_URDF
from core.tpkmp.poses import quat_to_matrix, rot_to_quat

__all__ = ["HAND_MARGIN", "LINK_MARGIN", "PlanningScene"]

LINK_MARGIN = 0.01
"""Clearance (m) the arm's links keep from every object along a plan."""
HAND_MARGIN = 0.003
"""Clearance (m) the hand and fingers keep from the objects the path does not grasp."""
GRASP_REACH = 0.15
"""An object whose centre is within this distance (m) of the TCP where the gripper closes is
the one grasped (the nearest)."""
_FINGERS = (9, 10)


class PlanningScene:
    """The observed objects and a kinematic Panda in a private physics client (never stepped).

    Parameters
    ----------
    observation : Observation
        What perception reported; each object becomes a static body at its reported pose.
    """

    def __init__(self, observation: Observation) -> None:
        from core.robot.bodies import spawn_object

        self.client = p.connect(p.DIRECT)
        self.arm = p.loadURDF(PANDA_URDF, [0, 0, 0], useFixedBase=True,
                              physicsClientId=self.client)
        self.objects: dict[str, int] = {}
        for o in observation.objects:
            if base_label(o.label) in OBJECTS:
                body = spawn_object(self.client, o.label, o.position, o.quaternion)
            else:  # an object the catalogue does not know: the box perception measured
                shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=(np.asarray(o.size) / 2
                                                                        ).tolist(),
                                               physicsClientId=self.client)
                body = p.createMultiBody(0.0, shape, -1, o.position.tolist(),
                                         o.quaternion.tolist(), physicsClientId=self.client)
            self.objects[o.label] = body
        self.seen = {lb: p.getBasePositionAndOrientation(b, physicsClientId=self.client)
                     for lb, b in self.objects.items()}
        """Label -> the pose perception reported, ``(position, quaternion)``."""

    def close(self) -> None:
        if self.client is not None:
            p.disconnect(self.client)
            self.client = None

    def __enter__(self) -> PlanningScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @staticmethod
    def _grasped(poses: dict, position: np.ndarray) -> str | None:
        best, label = GRASP_REACH, None
        for lb, (pos, _) in poses.items():
            d = float(np.linalg.norm(np.asarray(pos) - position))
            if d < best:
                best, label = d, lb
        return label

    def collisions(self, q: np.ndarray, position: np.ndarray, quaternion: np.ndarray,
                   gripper: np.ndarray) -> np.ndarray:
        """Which postures of a plan touch an object they should not.

        Parameters
        ----------
        q : array, shape (K, 7)
            Planned joint postures.
        position : array, shape (K, 3)
            The path's TCP positions at those samples (m).
        quaternion : array, shape (K, 4)
            The path's TCP orientations ``[x, y, z, w]``.
        gripper : array, shape (K,)
            The gripper command (m; below 0.04 closed).

        Returns
        -------
        ndarray of bool, shape (K,)
        """
        R = quat_to_matrix(np.asarray(quaternion, float))
        closed = np.asarray(gripper, float) < GRIPPER_CLOSED
        carried = list(self._carried(position, R, closed))
        grasped = {lb for lb, _ in carried if lb}
        hit = np.zeros(len(q), dtype=bool)
        near = {lb: np.zeros(len(q), dtype=bool) for lb in grasped}
        c = self.client
        for k, (label, pose) in enumerate(carried):
            if label is not None:
                p.resetBasePositionAndOrientation(self.objects[label], *pose, physicsClientId=c)
            for j in range(N_ARM):
                p.resetJointState(self.arm, j, float(q[k, j]), physicsClientId=c)
            width = float(np.clip(gripper[k], 0.0, GRIPPER_MAX)) / 2
            for j in _FINGERS:
                p.resetJointState(self.arm, j, width, physicsClientId=c)
            hit[k], touched = self._touching(grasped)
            for lb in touched:
                near[lb][k] = True
        for lb, mask in near.items():  # the hand on what it grasps: only next to the hold
            hit |= mask & ~_attached(mask, np.array([x == lb for x, _ in carried]))
        self._reset()
        return hit

    def grasp_target(self, position: np.ndarray) -> str | None:
        """The object a gripper closing at ``position`` (3,) takes: the nearest one within
        :data:`GRASP_REACH`, where perception saw it (None: nothing in reach)."""
        return self._grasped(self.seen, np.asarray(position, float))

    def palm_gap(self, q: np.ndarray, label: str, reach: float = 0.05) -> float:
        """Distance (m, negative inside, at most ``reach``) from the hand's body (the palm, not
        the fingers) to object ``label`` where perception saw it, the arm at posture ``q``
        (7,)."""
        c = self.client
        for j in range(N_ARM):
            p.resetJointState(self.arm, j, float(q[j]), physicsClientId=c)
        pts = p.getClosestPoints(self.arm, self.objects[label], reach, linkIndexA=HAND_LINK,
                                 physicsClientId=c)
        return min((pt[8] for pt in pts), default=reach)

    def _reset(self) -> None:
        """Every object back where perception saw it."""
        for lb, (pos, quat) in self.seen.items():
            p.resetBasePositionAndOrientation(self.objects[lb], pos, quat,
                                              physicsClientId=self.client)

    def _carried(self, position: np.ndarray, R: np.ndarray, closed: np.ndarray):
        """Per sample, the carried object's label and pose ``(position, quaternion)`` (or
        ``(None, None)``): from a closing on the object nearest the TCP until the opening."""
        poses = dict(self.seen)
        held = None  # label, offset and rotation in the TCP frame
        for k in range(len(position)):
            if closed[k] and held is None:
                label = self._grasped(poses, position[k])
                if label is not None:
                    pos, quat = poses[label]
                    held = (label, R[k].T @ (np.asarray(pos) - position[k]),
                            R[k].T @ quat_to_matrix(np.asarray(quat, float)))
            if held is None:
                yield None, None
                continue
            label, off, rot = held
            pose = ((position[k] + R[k] @ off).tolist(), rot_to_quat(R[k] @ rot).tolist())
            if not closed[k]:  # released here: it stays where it was put
                poses[label] = pose
                held = None
            yield label, pose

    def _touching(self, grasped: set[str]) -> tuple[bool, set[str]]:
        """Whether the posture touches what it never may, and which grasped objects the hand
        comes within :data:`HAND_MARGIN` of."""
        c = self.client
        touched: set[str] = set()
        for lb, body in self.objects.items():
            for pt in p.getClosestPoints(self.arm, body, LINK_MARGIN, physicsClientId=c):
                if pt[3] < HAND_LINK - 1:  # the base and panda_link1-7
                    return True, touched
                if pt[8] < HAND_MARGIN:
                    if lb not in grasped:
                        return True, touched
                    touched.add(lb)
        return False, touched


def _attached(near: np.ndarray, held: np.ndarray) -> np.ndarray:
    """Samples (K,) of ``near`` that belong to a hold: the held samples and the unbroken runs of
    ``near`` just before and after each (the fingers closing round the object, and letting go of
    it). A touch separated from every hold by a clear sample is a collision."""
    out = held.copy()
    for k in range(1, len(near)):
        out[k] |= near[k] and out[k - 1]
    for k in range(len(near) - 2, -1, -1):
        out[k] |= near[k] and out[k + 1]
    return out
