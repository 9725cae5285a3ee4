"""Motion features of demonstrations: what the end effector did, relative to which objects.

From one or more :class:`~core.robot.recording.Recording` this finds the grasp and release events
(gripper closing / opening), the object nearest the TCP at the grasp, the object the TCP is above
at the release, tips of the held object while above a container (pour), slow precise vertical
descents onto a shaft-like object (insert) and where objects end up. The result, a
:class:`MotionSummary`, decides the skill's action type and its frames (ordered roles bound to the
objects the end effector interacted with).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from core.objects import OBJECTS, base_label
from core.robot.recording import Recording

__all__ = [
    "INSERT_SPEED",
    "TILT_POUR",
    "FrameChoice",
    "MotionEvent",
    "MotionSummary",
    "summarize",
]

TILT_POUR = np.deg2rad(45.0)
"""Tip (rad) of the held object's up axis away from the vertical that counts as pouring."""
INSERT_SPEED = 0.06
"""Maximum mean descent speed (m/s) of a precise insertion."""
INSERT_LATERAL = 0.006
"""Maximum lateral spread (m) of the TCP during a precise insertion descent."""
INSERT_WINDOW = 0.05
"""Length (m) of the final descent judged for speed and precision."""
MIN_SWING = 0.003
"""Smallest gripper opening change (m) read as a grasp: the fingers stop on the object, so an
apple (7.5 cm) in the 8 cm gripper closes by only ~5 mm."""
ABOVE_MARGIN = 0.03
"""Horizontal margin (m) beyond an object's half footprint that still counts as 'above' it."""
POUR_REACH = 0.12
"""How far (m) beyond a container's rim the TCP may be while the source it holds pours into it."""

ROLES = {
    "pick_and_place": ("object", "target"),
    "pick_and_pour": ("source", "target"),
    "insert": ("ring", "station"),
    "pick": ("object",),
}


@dataclass
class MotionEvent:
    """A detected event: ``kind`` in {grasp, release, tilt, descent}, at ``phase`` in [0, 1]."""

    kind: str
    phase: float
    label: str | None
    detail: str = ""

    def to_dict(self) -> dict:
        return {"kind": self.kind, "phase": round(self.phase, 4), "label": self.label,
                "detail": self.detail}


@dataclass
class FrameChoice:
    """One frame of the skill: its role, the object label and why it was chosen."""

    role: str
    label: str
    reason: str

    def to_dict(self) -> dict:
        return {"role": self.role, "label": self.label, "reason": self.reason}


@dataclass
class MotionSummary:
    """What the demonstrations show.

    Attributes
    ----------
    action : str
        ``pick_and_place``, ``pick_and_pour``, ``insert``, ``pick`` or ``unknown``.
    frames : list of FrameChoice
        Ordered roles (grasped object first); ``len(frames) <= number of objects``.
    events : list of MotionEvent
        Events of the first demonstration, phases in [0, 1].
    evidence : list of str
        Human-readable reasons, one per finding.
    max_tilt : float
        Largest tip of the held object (rad) seen while grasping, median over demonstrations.
    placed_on : dict of str to str
        For moved objects, what each ended resting on (first demonstration).
    n_demos : int
    sizes : dict of str to tuple of float
        Bounding-box size of each object in the first demonstration.
    held : str or None
        The object already in the hand when the demonstrations start (the gripper starts closed
        on it); it is not a frame, and holding it is the skill's precondition.
    relation : str or None
        ``next_to`` when a place released the object beside its target (the TCP above no object
        and the object resting on none), in most demonstrations; None for on/in.
    """

    action: str
    frames: list[FrameChoice]
    events: list[MotionEvent] = field(default_factory=list)
    evidence: list[str] = field(default_factory=list)
    max_tilt: float = 0.0
    placed_on: dict[str, str] = field(default_factory=dict)
    n_demos: int = 0
    sizes: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    held: str | None = None
    relation: str | None = None

    @property
    def labels(self) -> list[str]:
        return [f.label for f in self.frames]

    def to_dict(self) -> dict:
        return {
            "action": self.action,
            "frames": [f.to_dict() for f in self.frames],
            "events": [e.to_dict() for e in self.events],
            "evidence": list(self.evidence),
            "max_tilt": round(self.max_tilt, 4),
            "placed_on": dict(self.placed_on),
            "n_demos": self.n_demos,
            "held": self.held,
            "relation": self.relation,
        }


@dataclass
class _Demo:
    """Per-recording findings."""

    action: str
    grasped: str | None
    target: str | None
    events: list[MotionEvent]
    evidence: list[str]
    tilt: float
    placed_on: dict[str, str]
    held: bool = False
    beside: bool = False


def summarize(recordings: list[Recording]) -> MotionSummary:
    """Summarise demonstrations of one skill.

    Parameters
    ----------
    recordings : list of Recording
        At least one; findings are put to a majority vote across them.

    Returns
    -------
    MotionSummary
    """
    if not recordings:
        raise ValueError("summarize needs at least one recording")
    demos = [_analyse(r) for r in recordings]
    action = Counter(d.action for d in demos).most_common(1)[0][0]
    agree = [d for d in demos if d.action == action]
    grasped = _vote([d.grasped for d in agree])
    target = _vote([d.target for d in agree if d.target != grasped])
    frames: list[FrameChoice] = []
    roles = ROLES.get(action, ("object", "target"))
    n_obj = len(recordings[0].objects)
    held = grasped if sum(d.held for d in agree) * 2 > len(agree) else None
    if grasped is not None and held is None:
        frames.append(FrameChoice(roles[0], grasped, _reason_grasp(agree, grasped)))
    if target is not None and len(roles) > 1 and len(frames) < n_obj:
        frames.append(FrameChoice(roles[1], target, _reason_target(action, agree, target)))
    evidence = list(demos[0].evidence)
    if len(demos) > 1:
        evidence.append(f"{len(agree)}/{len(demos)} demonstrations agree on {action}")
    sizes = {o["label"]: tuple(o["size"]) for o in recordings[0].objects}
    if held is not None and target is None:
        frames = []
    relation = None
    if action == "pick_and_place" and sum(d.beside for d in agree) * 2 > len(agree):
        relation = "next_to"
        evidence.append(f"the object was released beside {target}, not on it: next to")
    return MotionSummary(action=action, frames=frames, events=demos[0].events, evidence=evidence,
                         max_tilt=float(np.median([d.tilt for d in demos])),
                         placed_on=demos[0].placed_on, n_demos=len(demos), sizes=sizes,
                         held=held, relation=relation)


# ---------------------------------------------------------------------- one demonstration
def _analyse(rec: Recording) -> _Demo:
    H = len(rec)
    phase = (rec.time - rec.time[0]) / max(rec.duration, 1e-9)
    objects = rec.objects
    events: list[MotionEvent] = []
    evidence: list[str] = []
    closed = _closed_mask(rec.gripper)
    grasps = [i for i in range(1, H) if closed[i] and not closed[i - 1]]
    releases = [i for i in range(1, H) if closed[i - 1] and not closed[i]]
    grasped = target = None
    i_g = i_r = None
    held = bool(H and closed[0] and objects)
    if held:  # the demonstration starts with an object already in the hand
        i_g = 0
        dists = {o["label"]: _box_distance(rec.position[0], o) for o in objects}
        grasped = min(dists, key=dists.get)
        events.append(MotionEvent("held", 0.0, grasped,
                                  f"in the hand from the start ({dists[grasped] * 100:.1f} cm)"))
        evidence.append(f"the gripper starts closed on {grasped}: it is held, not grasped, so it "
                        "is no frame of the skill")
        i_r = releases[0] if releases else None
    elif grasps and objects:
        i_g = grasps[0]
        dists = {o["label"]: _box_distance(rec.position[i_g], o) for o in objects}
        centre = {o["label"]: float(np.linalg.norm(rec.position[i_g] - o["position"]))
                  for o in objects}
        grasped = min(dists, key=lambda lb: (round(dists[lb], 3), centre[lb]))
        events.append(MotionEvent("grasp", float(phase[i_g]), grasped,
                                  f"gripper closed {dists[grasped] * 100:.1f} cm from it"))
        evidence.append(f"grasp at phase {phase[i_g]:.2f}: nearest object {grasped} "
                        f"({dists[grasped] * 100:.1f} cm)")
        later = [i for i in releases if i > i_g]
        i_r = later[0] if later else None
    others = [o for o in objects if o["label"] != grasped]
    end = i_r if i_r is not None else H - 1
    # how far the held object is tipped: its up axis (vertical when it was grasped, carried
    # rigidly by the hand) away from the vertical; a roll about a side grasp's approach axis and
    # a pitch about the fingers' axis both show, a top grasp's wrist turn does not
    tilt = np.zeros(H)
    if i_g is not None:
        R = Rotation.from_quat(rec.quaternion)
        up = R.apply(R[i_g].inv().apply([0.0, 0.0, 1.0]))
        tilt = np.arccos(np.clip(up[:, 2], -1.0, 1.0))
        tilt[:i_g] = 0.0
        tilt[end + 1:] = 0.0
    max_tilt = float(tilt.max()) if H else 0.0
    action = "unknown"
    if i_g is not None and max_tilt > TILT_POUR:
        i_t = int(np.argmax(tilt))
        under = _above(rec.position[i_t], others, containers_only=True)
        if under is None:  # the TCP is off to the side of the mouth it pours from
            under = _near_container(rec.position[i_t], others)
        if under is not None:
            target, action = under, "pick_and_pour"
            events.append(MotionEvent("tilt", float(phase[i_t]), under,
                                      f"held object tipped {np.rad2deg(max_tilt):.0f} deg"))
            evidence.append(f"tilt of {np.rad2deg(max_tilt):.0f} deg at phase {phase[i_t]:.2f} "
                            f"above the container {under}: pour")
        else:
            evidence.append(f"tilt of {np.rad2deg(max_tilt):.0f} deg but above no container")
    if action == "unknown" and i_g is not None:
        station = _insert_descent(rec, phase, i_g, end, others, events, evidence)
        if station is not None:
            target, action = station, "insert"
    if action == "unknown" and i_g is not None:
        if i_r is not None:
            under = _above(rec.position[i_r], others)
            how = "above"
            if under is None and others:
                under = min(others, key=lambda o: _hdist(rec.position[i_r], o))["label"]
                how = "closest to"
            target = under
            action = "pick_and_place" if under is not None else "pick"
            events.append(MotionEvent("release", float(phase[i_r]), under, f"TCP {how} it"))
            evidence.append(f"release at phase {phase[i_r]:.2f} with the TCP {how} {under}")
        else:
            action = "pick"
            evidence.append("the gripper never reopened: pick only")
    if i_r is not None and action != "pick_and_place":
        events.append(MotionEvent("release", float(phase[i_r]), target, "gripper opened"))
    if i_g is None:
        evidence.append("the gripper never closed: no grasp")
    if held and action == "pick":
        action = "unknown"
    placed_on = _placed_on(rec)
    if grasped in placed_on and action == "pick_and_place" and placed_on[grasped] != target:
        evidence.append(f"{grasped} ended on {placed_on[grasped]}, not {target}: using the end "
                        "scene")
        target = placed_on[grasped]
    beside = action == "pick_and_place" and i_r is not None and grasped not in placed_on and \
        _above(rec.position[i_r], others) is None
    events.sort(key=lambda e: e.phase)
    return _Demo(action, grasped, target, events, evidence, max_tilt, placed_on, held, beside)


def _closed_mask(g: np.ndarray) -> np.ndarray:
    """Gripper closed (True) per sample, thresholded midway (``MIN_SWING`` at least); shape (H,)."""
    lo, hi = float(g.min()), float(g.max())
    if hi - lo < MIN_SWING:
        return np.zeros(g.shape, dtype=bool)
    return g < 0.5 * (lo + hi)


def _box_distance(p: np.ndarray, o: dict) -> float:
    """Distance (m) from a point to an object's oriented bounding box (0 inside)."""
    local = Rotation.from_quat(o["quaternion"]).inv().apply(np.subtract(p, o["position"]))
    excess = np.maximum(np.abs(local) - 0.5 * np.asarray(o["size"]), 0.0)
    return float(np.linalg.norm(excess))


def _hdist(p: np.ndarray, o: dict) -> float:
    return float(np.linalg.norm(np.asarray(p[:2]) - np.asarray(o["position"][:2])))


def _above(p: np.ndarray, objects: list[dict], containers_only: bool = False) -> str | None:
    """The object whose footprint (plus margin) the point is above, nearest first."""
    best, best_d = None, np.inf
    for o in objects:
        if containers_only and not _is_container(o["label"]):
            continue
        top = o["position"][2] + 0.5 * o["size"][2]
        d = _hdist(p, o)
        # above the object's mid-height: the TCP may be inside a container when it lets go
        if p[2] > top - 0.5 * o["size"][2] and d < 0.5 * max(o["size"][:2]) + ABOVE_MARGIN \
                and d < best_d:
            best, best_d = o["label"], d
    return best


def _near_container(p: np.ndarray, objects: list[dict]) -> str | None:
    """The nearest open container whose rim is within ``POUR_REACH`` (horizontally) of ``p`` and
    below it: a tilted source is held by its side, so its mouth, not the TCP, is over the target."""
    best, best_d = None, np.inf
    for o in objects:
        if not _is_container(o["label"]):
            continue
        top = o["position"][2] + 0.5 * o["size"][2]
        d = _hdist(p, o) - 0.5 * max(o["size"][:2])
        if p[2] > top and d < POUR_REACH and d < best_d:
            best, best_d = o["label"], d
    return best


def _is_container(label: str) -> bool:
    model = OBJECTS.get(base_label(label))
    return bool(model and model.container)


def _is_shaft(o: dict) -> bool:
    model = OBJECTS.get(base_label(o["label"]))
    if model is not None:
        return model.shape == "station"
    return False


def _insert_descent(rec: Recording, phase: np.ndarray, i_g: int, end: int, others: list[dict],
                    events: list[MotionEvent], evidence: list[str]) -> str | None:
    """A slow, laterally precise descent that takes the TCP below the top of a shaft.

    The last ``INSERT_WINDOW`` metres of the descent (within 2 cm of the shaft axis, ending at
    the lowest point before the release) must be slower than ``INSERT_SPEED`` with a lateral
    spread under ``INSERT_LATERAL``, and end below the shaft's top (a place would stay above).
    """
    for o in others:
        if not _is_shaft(o):
            continue
        idx = np.arange(i_g, end + 1)
        near = np.array([_hdist(rec.position[i], o) < 0.02 for i in idx])
        if near.sum() < 10:
            continue
        k = int(np.argmin(np.where(near, rec.position[idx, 2], np.inf)))
        start = k
        while start > 0 and near[start - 1]:
            start -= 1
        run = idx[start:k + 1]
        z = rec.position[run, 2]
        z_min = float(z[-1])
        top = o["position"][2] + 0.5 * o["size"][2]
        first = int(np.nonzero(z < z_min + INSERT_WINDOW)[0][0])
        window = run[first:]
        drop = float(z[first] - z_min)
        if len(window) < 5 or drop < 0.01:
            continue
        dt = float(rec.time[window[-1]] - rec.time[window[0]]) or 1e-9
        speed = drop / dt
        lateral = float(np.ptp(rec.position[window, :2], axis=0).max())
        below = z_min < top - 0.01
        if speed < INSERT_SPEED and lateral < INSERT_LATERAL and below:
            events.append(MotionEvent("descent", float(phase[window[0]]), o["label"],
                                      f"{drop * 100:.1f} cm at {speed * 100:.1f} cm/s"))
            evidence.append(f"slow vertical descent ({speed * 100:.1f} cm/s, lateral spread "
                            f"{lateral * 1000:.1f} mm) to {(top - z_min) * 100:.1f} cm below the "
                            f"top of the shaft of {o['label']}: insert")
            return o["label"]
        evidence.append(f"descent above {o['label']} is no insertion ({speed * 100:.1f} cm/s, "
                        f"lateral {lateral * 1000:.1f} mm, ends {(z_min - top) * 100:+.1f} cm "
                        "from the shaft top)")
    return None


def _placed_on(rec: Recording) -> dict[str, str]:
    """For objects that moved more than 2 cm: the object each ended resting on."""
    if not rec.objects_end:
        return {}
    start = {o["label"]: o for o in rec.objects}
    out: dict[str, str] = {}
    for o in rec.objects_end:
        s = start.get(o["label"])
        if s is None or np.linalg.norm(np.subtract(o["position"], s["position"])) < 0.02:
            continue
        bottom = o["position"][2] - 0.5 * o["size"][2]
        for other in rec.objects_end:
            if other["label"] == o["label"]:
                continue
            top = other["position"][2] + 0.5 * other["size"][2]
            if _hdist(o["position"], other) < 0.5 * max(other["size"][:2]) and \
                    bottom > top - other["size"][2] - 0.01 and bottom < top + 0.02:
                out[o["label"]] = other["label"]
                break
    return out


def _vote(labels: list[str | None]) -> str | None:
    labels = [x for x in labels if x is not None]
    return Counter(labels).most_common(1)[0][0] if labels else None


def _reason_grasp(demos: list[_Demo], label: str) -> str:
    n = sum(d.grasped == label for d in demos)
    return f"nearest the TCP when the gripper closed ({n}/{len(demos)} demonstrations)"


def _reason_target(action: str, demos: list[_Demo], label: str) -> str:
    n = sum(d.target == label for d in demos)
    why = {"pick_and_pour": "container under the tilted tool",
           "insert": "shaft the TCP descended onto slowly",
           "pick_and_place": "object under the TCP at the release"}.get(action, "closest approach")
    return f"{why} ({n}/{len(demos)} demonstrations)"
