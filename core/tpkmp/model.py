"""Task-parameterized KMP: one local KMP per frame, fused by a product of Gaussians.

References
----------
Y. Huang, L. Rozo, J. Silverio, D. G. Caldwell, "Kernelized movement primitives", IJRR 2019,
Sec. 5 (task-parameterized KMP).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np

from core.tpkmp.alignment import align_indices
from core.tpkmp.arrangement import arrangement_stats, displacement, inflation, looseness, remoteness
from core.tpkmp.coupling import GRID, coupling_scale
from core.tpkmp.data import BLOCKS, Demonstration, Trajectory
from core.tpkmp.fusion import fuse_poses, local_to_world
from core.tpkmp.gmm import GMM
from core.tpkmp.kmp import KMP
from core.tpkmp.poses import (
    Frame,
    continuous,
    left_jacobian,
    quat_conjugate,
    quat_log,
    quat_mean,
    quat_multiply,
    quat_normalize,
    quat_to_matrix,
)
from core.tpkmp.serial import check_array, check_version

__all__ = ["DEFAULTS", "TPKMP", "fusion_floor"]

TPKMP_VERSION = 1

DEFAULTS: dict = {
    "n_components": 15,
    "n_reference": 100,
    "kernel": "rbf",
    "length_scale": 0.05,
    "lambda_mean": 1.0,
    "lambda_cov": 50.0,
    "cov_scale": "auto",
    "gmm_reg": 1e-6,
    "shrinkage": 0.3,
    "block_covariance": True,
    "gmr_spread": False,
    "gmm_init": "time",
    "gmm_samples": 200,
    "dtw_samples": 200,
    "dtw_band": 0.25,
    "fusion_iterations": 3,
    "fusion_floor": [0.001, 0.02],
    "extrapolation": False,
    "coupling": False,
    "orientation_lever": None,
    "displacement": False,
    "remoteness": None,
}
"""Fit hyperparameters (``TPKMP.fit(**hyper)`` overrides any of them).

``cov_scale="auto"`` replaces KMP's ``N / lambda_cov`` by the factor that makes the predicted
variances at the reference phases match the GMR variances (geometric mean over points and
dimensions), so standard deviations are in the units of the data and ``tau`` in
:func:`~core.tpkmp.compatibility.compatibility` means metres / radians. ``None`` keeps
``N / lambda_cov``; a float sets it.

``shrinkage`` (beta) shrinks each reference covariance towards its diagonal,
``(1 - beta) Sigma + beta diag(Sigma)``. With few demonstrations the spread of a frame that does
not matter in a phase spans only ``n_demos - 1`` directions; without shrinkage the other
directions look as certain as the regularisation floor and the product of Gaussians is pulled
towards the wrong frame (measured on 4 synthetic pick-and-place demos: grasp error up to 22 mm
without, < 3 mm with beta = 0.3).

``block_covariance`` drops the reference covariance between the position, orientation and
gripper blocks. From 2-5 demonstrations those cross terms are estimated from a handful of
samples; in the product of Gaussians they let one frame's orientation certainty move the fused
position, and at a hand-over between two loose frames that threw the composed Fig. 1 trajectory
35 cm off to the side (x = 0.86 m, outside the workspace); with the blocks apart it stays
between the two local means.

``fusion_floor`` (position std m, orientation std rad) is added to every frame's covariance
before the product when there are two or more frames (models saved without it get the
default): no demonstration fixes a pose better than
about 1 mm and 1 degree. Without it two frames both "certain" about the yaw (sd 0.001 rad) but
44 degrees apart (the composed Fig. 1 hand-over: the grasp keeps the hand's yaw, the insertion
squares it with the station) have precision needles a few degrees apart, and their product
tilted the hand 29 degrees; with the floor it is the expected compromise, pointing down.

``lambda_cov = 50`` (rather than a few): with the calibrated scale it barely changes the
predicted variances (grasp std 1.29 vs 1.21 mm, place error 1.7 vs 1.5 mm), but it conditions
the covariance system 10x better, so the fused prediction is far less sensitive to rounding.

``extrapolation`` (off by default; skills learned by CLASP turn it on) stores the frames'
demonstrated arrangement and inflates a frame's configuration-induced spread when the frames
stand beyond it (:mod:`core.tpkmp.arrangement`); inside the demonstrated arrangement the
prediction is the plain product.

``coupling`` (off) lets a frame that governs the position also govern the orientation where
no other frame is clearly surer of it (:mod:`core.tpkmp.coupling`): from two demonstrations
that did not vary an object's yaw, a frame that does not matter looks as certain of the hand's
turn as the one that does, and the plain product closed the fingers between the two. CLASP's
learning leaves it off: on the evaluation it did not pay (dev 2-demonstration pours 4/12 with
it, 4/12 in an earlier run without; dev pose suite 73/90 against 75/90; test base seed 1's
pose suite 15/30 against 23/30).

``displacement`` (off by default; skills learned by CLASP turn it on) adds, beyond the
demonstrated arrangement, the square of how far the other frames now stand from where the
demonstrations put them to a frame's loose position variance
(:func:`core.tpkmp.arrangement.displacement`): from two demonstrations the multiplicative
inflation leaves a loose frame millimetres sure across the one direction they varied.

``remoteness`` (a distance ratio; None: off; only with ``displacement``) lets a frame count
as loose for the displacement term where it is far from the hand against the nearest frame
(:func:`core.tpkmp.arrangement.remoteness`: from half this ratio, fully at it): where two
demonstrations put the can in about the same place relative to the box, the can frame was as
sure of the grasp as the box frame and the plain product closed the fingers 2-22 cm from the
box frame's grasp (dev split, base seed 5, seven of eight layouts); with ``4``, within 1 mm.

``orientation_lever`` (m; None: off) adds ``v / L**2`` to a frame's orientation variances
(each axis), ``v`` its mean position variance at that phase, when there are two or more frames:
a frame that cannot place the hand to within ``sigma`` cannot be surer of the hand's turn than
``sigma / L`` (a turn by ``theta`` moves what the hand holds, ``L`` away, by ``L theta``). From
two demonstrations that did not vary an object's yaw, the frame that does not matter is as
certain of the hand's turn as the one that does (both at the fusion floor) while it is 15-20 cm
unsure of the hand's position; with the lever it yields the turn where it is loose, smoothly
and in proportion, not through the coupling's thresholds (dev split, base seed 3, the
2-demonstration pour: the grasp 21-174 degrees off the box's axis at eight layouts with the
plain product, 0.6-1.3 degrees with ``L = 0.5``; with four demonstrations the prediction moves
by at most 6 degrees, in the transit).

``gmr_spread`` adds the between-component spread to the GMR covariance (law of total
covariance). Off by default: a broad component's linear regression extrapolated far from its
centre has a wrong mean, and even at a small responsibility its spread term inflates the
variance where the demonstrations agree (measured, 6 seeds x 8 scenes, worst grasp / place error
2.7 / 17.8 mm with it, 0.5 / 1.5 mm without).
"""


def fusion_floor(hyper: dict, n_frames: int) -> np.ndarray:
    """The covariance (7, 7) added to each frame's world prediction before the product (see
    ``fusion_floor`` in :data:`DEFAULTS`); zero for a single frame."""
    floor = np.zeros((7, 7))
    if n_frames > 1:
        pos_sd, rot_sd = hyper.get("fusion_floor", DEFAULTS["fusion_floor"])
        floor[np.arange(3), np.arange(3)] = pos_sd**2
        floor[np.arange(3, 6), np.arange(3, 6)] = rot_sd**2
    return floor


_ROT_BLOCK = np.diag([0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0])
"""The orientation block of a (7, 7) covariance, as a mask."""
_POS_BLOCK = np.diag([1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0])
"""The position block of a (7, 7) covariance, as a mask."""

GOVERN_GAIN = 1.0e4
"""Variance factor by which a frame yields a block another frame governs (std x 100)."""

_GOVERNED_DIMS = {"position": [*BLOCKS["position"], *BLOCKS["gripper"]],
                  "orientation": list(BLOCKS["orientation"])}
"""The gripper yields with the position block (it closes where the hand has arrived)."""


def _yield(cov: np.ndarray, gov: dict | None, name: str, phase: np.ndarray) -> np.ndarray:
    """``cov`` (T, 7, 7) of frame ``name`` scaled up where another frame governs a block (see
    :func:`core.tpkmp.composition.governance`): by ``1 + GOVERN_GAIN w`` for the other's weight
    ``w`` in [0, 1]; unchanged without governance."""
    if not gov or name not in gov.get("weights", {}):
        return cov
    s = np.asarray(gov["phase"], float)
    scale = np.ones(cov.shape[:2])
    for other, blocks in gov["weights"].items():
        if other == name:
            continue
        for block, dims in _GOVERNED_DIMS.items():
            w = np.interp(phase, s, np.asarray(blocks.get(block, np.zeros(len(s))), float))
            scale[:, dims] += GOVERN_GAIN * w[:, None]
    root = np.sqrt(scale)
    return cov * root[:, :, None] * root[:, None, :]


def _interp_rows(x: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Rows of ``x`` (H, D) at fractional indices ``idx`` (n,), linear; returns (n, D)."""
    lo = np.clip(np.floor(idx).astype(int), 0, len(x) - 1)
    hi = np.minimum(lo + 1, len(x) - 1)
    t = (idx - lo)[:, None]
    return (1.0 - t) * x[lo] + t * x[hi]


def _alignment_features(local: dict, gripper: np.ndarray, names: list[str]) -> np.ndarray:
    """DTW features, shape (H, 2 P + 1): distance to each frame origin, height along each frame's
    z axis, gripper opening. All are invariant to a rigid transform of the world. (Measured on
    synthetic pick-and-place: the worst spread of the aligned height drops from 3-8 cm with raw
    local positions, whose shape differs with the scene geometry, to 1.4-2.8 cm.)"""
    cols = [np.linalg.norm(local[n][0], axis=1) for n in names]
    cols += [local[n][0][:, 2] for n in names]
    return np.column_stack([*cols, gripper])


def _local_kmp(s: np.ndarray, xi: np.ndarray, hyper: dict) -> KMP:
    """GMM over (s, xi), GMR at N phases, KMP on that reference database."""
    gmm = GMM.fit(
        np.column_stack([s, xi]), hyper["n_components"], hyper["gmm_init"], hyper["gmm_reg"]
    )
    s_ref = np.linspace(0.0, 1.0, int(hyper["n_reference"]))
    mu, sigma = gmm.regress(s_ref, spread=bool(hyper["gmr_spread"]))
    beta = float(hyper["shrinkage"])
    diag = np.eye(xi.shape[1]) * np.diagonal(sigma, axis1=1, axis2=2)[:, None, :]
    sigma = (1.0 - beta) * sigma + beta * diag + hyper["gmm_reg"] * 1e-3 * np.eye(xi.shape[1])
    if hyper.get("block_covariance", False):
        block = np.zeros((xi.shape[1],) * 2, bool)
        for idx in BLOCKS.values():
            block[np.ix_(idx, idx)] = True
        sigma = np.where(block, sigma, 0.0)
    auto = hyper["cov_scale"] == "auto"
    kmp = KMP.from_reference(
        s_ref,
        mu,
        sigma,
        kernel=hyper["kernel"],
        length_scale=hyper["length_scale"],
        lambda_mean=hyper["lambda_mean"],
        lambda_cov=hyper["lambda_cov"],
        cov_scale=None if auto else hyper["cov_scale"],
    )
    if auto:
        kmp = kmp.calibrated()
    return kmp


@dataclass
class TPKMP:
    """A task-parameterized KMP with outputs ``[position (3), rotation vector (3), gripper (1)]``.

    Attributes
    ----------
    frame_names : list of str
        Role names of the frames, in fusion order.
    kmps : dict of str to KMP
        The local KMP of each frame.
    aux : dict of str to ndarray, shape (4,)
        The local auxiliary quaternion of each frame: local orientation ``aux * exp(r)``.
    duration : float
        Mean demonstration duration, seconds (the default execution time).
    hyper : dict
        Fit hyperparameters (plain data).
    composition_report : CompatibilityReport, list or None
        Set by :func:`~core.tpkmp.composition.compose`.
    """

    frame_names: list[str]
    kmps: dict[str, KMP]
    aux: dict[str, np.ndarray]
    duration: float
    hyper: dict = field(default_factory=dict)
    composition_report: object = None

    @classmethod
    def fit(cls, demos: list[Demonstration], frames: list[str] | None = None, **hyper) -> TPKMP:
        """Learn from demonstrations.

        Each demo is projected into every frame (``xi_p = A_p^-1 (xi - b_p)``); demos are aligned
        by DTW (:func:`_alignment_features`) onto the demo of median length, giving a common
        phase; then per frame a GMM / GMR gives the reference database of one local KMP.

        Parameters
        ----------
        demos : list of Demonstration
            Two or more is typical; one works.
        frames : list of str, optional
            Frame role names to use; default all frames of the first demo.
        **hyper
            Overrides of :data:`DEFAULTS`.
        """
        unknown = set(hyper) - set(DEFAULTS)
        if unknown:
            raise TypeError(f"unknown hyperparameters: {sorted(unknown)}")
        if not demos:
            raise ValueError("demos: need at least one demonstration")
        hp = {**DEFAULTS, **hyper}
        names = list(frames) if frames is not None else list(demos[0].frames)
        if not names:
            raise ValueError("frames: need at least one frame")
        for i, demo in enumerate(demos):
            missing = [n for n in names if n not in demo.frames]
            if missing:
                raise KeyError(f"demonstration {i} has no frame {missing[0]!r}")
        local = [{n: d.frames[n].to_local(d.position, d.quaternion) for n in names} for d in demos]
        features = [
            _alignment_features(loc, d.gripper, names) for loc, d in zip(local, demos, strict=True)
        ]
        ref, indices = align_indices(
            features, max_samples=int(hp["dtw_samples"]), band=float(hp["dtw_band"])
        )
        h_ref = len(indices[ref])
        grid = np.linspace(0.0, h_ref - 1, min(h_ref, int(hp["gmm_samples"])))
        phase = grid / max(h_ref - 1, 1)
        kmps, aux = {}, {}
        for n in names:
            pos, quat, grip = [], [], []
            for loc, d, idx in zip(local, demos, indices, strict=True):
                at = np.interp(grid, np.arange(h_ref), idx)
                pos.append(_interp_rows(loc[n][0], at))
                quat.append(quat_normalize(_interp_rows(continuous(loc[n][1]), at)))
                grip.append(_interp_rows(d.gripper[:, None], at))
            quats = np.concatenate(quat)
            aux[n] = quat_mean(quats)
            rot = quat_log(quat_multiply(quat_conjugate(aux[n])[None], quats))
            xi = np.column_stack([np.concatenate(pos), rot, np.concatenate(grip)])
            kmps[n] = _local_kmp(np.tile(phase, len(demos)), xi, hp)
        duration = float(np.mean([d.duration for d in demos]))
        if hp.get("extrapolation") and len(names) > 1:
            hp["arrangement"] = arrangement_stats([d.frames for d in demos], names)
        return cls(names, kmps, aux, duration, hp)

    def local(self, name: str) -> KMP:
        """The local KMP of frame ``name``."""
        if name not in self.kmps:
            raise KeyError(f"no frame {name!r}; this model has frames {self.frame_names}")
        return self.kmps[name]

    def _phase(self, phase) -> np.ndarray:
        if phase is None:
            phase = max(2, round(self.duration * 100.0) + 1)
        if np.ndim(phase) == 0:
            return np.linspace(0.0, 1.0, int(phase))
        return np.asarray(phase, dtype=float).reshape(-1)

    def _mapped(self, frames: dict[str, Frame], phase: np.ndarray) -> list[tuple]:
        out = []
        floor = fusion_floor(self.hyper, len(self.frame_names))
        for name in self.frame_names:
            if name not in frames:
                raise KeyError(
                    f"missing frame {name!r}: predict needs frames {self.frame_names}, "
                    f"got {sorted(frames)}"
                )
        lever = self.hyper.get("orientation_lever")
        stats = self.hyper.get("arrangement")
        alpha = inflation(stats, frames, self.frame_names) if stats else {}
        moved = (displacement(stats, frames, self.frame_names)
                 if stats and self.hyper.get("displacement") else {})
        local = {name: self.kmps[name].predict(phase) for name in self.frame_names}
        ratio = self.hyper.get("remoteness")
        remote = (remoteness({n: m for n, (m, _) in local.items()}, ratio)
                  if moved and ratio and len(self.frame_names) > 1 else {})
        for name in self.frame_names:
            mean, cov = local[name]
            a = alpha.get(name, 1.0)
            if a > 1.0:  # beyond the demonstrated arrangement: the loose part grows
                loose = looseness(cov)
                cov = cov * (1.0 + (a - 1.0) * loose)[:, None, None]
                if name in moved:  # and is no surer than how far the others moved
                    far = np.maximum(loose, remote[name]) if name in remote else loose
                    cov = cov + (far * moved[name] ** 2)[:, None, None] * _POS_BLOCK
            p, q, g, c = local_to_world(frames[name], self.aux[name], mean, cov)
            if lever and len(self.frame_names) > 1:  # no surer of the turn than of the place
                v = np.trace(c[:, :3, :3], axis1=1, axis2=2) / 3.0
                c = c + (v / lever**2)[:, None, None] * _ROT_BLOCK
            out.append((p, q, g, c + floor))
        return out

    def predict_locals(
        self, frames: dict[str, Frame], phase=None
    ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Each frame's local prediction mapped into the world (for plots and checks).

        Returns
        -------
        dict of str to (mean, cov)
            ``mean`` (T, 7): world position, world rotation vector ``log(q)``, gripper;
            ``cov`` (T, 7, 7): world-aligned covariance (orientation ``q' = exp(w) * q``).
        """
        phase = self._phase(phase)
        out = {}
        for name, (p, q, g, c) in zip(self.frame_names, self._mapped(frames, phase), strict=True):
            out[name] = (np.column_stack([p, quat_log(q), g]), c)
        return out

    def predict(self, frames: dict[str, Frame], phase=None) -> Trajectory:
        """Fused trajectory for the current frames.

        A composed model's governance (:func:`core.tpkmp.composition.governance`), or a learned
        one's coupling (:mod:`core.tpkmp.coupling`), scales each frame's covariance before the
        product that gives the mean; the returned covariance is the plain product's (how certain
        the frames are, not how much each one yielded).

        Parameters
        ----------
        frames : dict of str to Frame
            One Frame per name in ``frame_names`` (extra entries are ignored).
        phase : array (T,), int or None
            Phases in [0, 1]; an int T means ``linspace(0, 1, T)``; None samples at 100 Hz over
            ``duration``.

        Raises
        ------
        KeyError
            Naming a missing frame.
        """
        phase = self._phase(phase)
        iters = int(self.hyper.get("fusion_iterations", 3))
        mapped = self._mapped(frames, phase)
        p, q, g, c = (np.stack(x) for x in zip(*mapped, strict=True))
        pos, quat, grip, cov = fuse_poses(p, q, g, c, iters)
        gov = self.hyper.get("governance")
        if gov:  # the governed product gives the motion; the plain one, the frames' certainty
            c = np.stack([_yield(c[i], gov, n, phase) for i, n in enumerate(self.frame_names)])
            pos, quat, grip, _ = fuse_poses(p, q, g, c, iters)
        elif self.hyper.get("coupling") and len(self.frame_names) > 1:
            grid = np.linspace(0.0, 1.0, GRID)
            grid_cov = np.stack([m[3] for m in self._mapped(frames, grid)])
            root = np.sqrt(coupling_scale(phase, grid_cov, grid))  # (P, T)
            c = c.copy()
            c[:, :, 3:6, :] *= root[:, :, None, None]
            c[:, :, :, 3:6] *= root[:, :, None, None]
            pos, quat, grip, _ = fuse_poses(p, q, g, c, iters)
        return Trajectory(phase, pos, continuous(quat), grip, cov, self.duration)

    def with_via_point(
        self,
        frames: dict[str, Frame],
        phase: float,
        position: np.ndarray,
        quaternion: np.ndarray,
        gripper: float | None = None,
        std: tuple[float, float, float] = (1e-3, 1e-2, 1e-3),
    ) -> TPKMP:
        """A copy whose prediction passes through a world pose at ``phase`` (e.g. start / goal).

        The pose is projected into every frame (for the given frame poses) and inserted into each
        local reference database (:meth:`KMP.with_via_points`), so the fused prediction for these
        frames goes through it; for other frames the via-point moves with its frames.

        Parameters
        ----------
        frames : dict of str to Frame
        phase : float
            In [0, 1].
        position : array, shape (3,)
        quaternion : array, shape (4,)
        gripper : float, optional
            Finger opening; None leaves the gripper free (the local prediction, unit variance).
        std : (float, float, float)
            Standard deviations of the via-point: position (m), orientation (rad), gripper (m).
        """
        out = copy.copy(self)
        out.kmps = dict(self.kmps)
        out.composition_report = None
        world_cov = np.diag([std[0] ** 2] * 3 + [std[1] ** 2] * 3 + [std[2] ** 2])
        for name in self.frame_names:
            if name not in frames:
                raise KeyError(f"missing frame {name!r}: the model needs {self.frame_names}")
            frame, kmp = frames[name], self.kmps[name]
            local_p, local_q = frame.to_local(np.asarray(position, float), quaternion)
            r = quat_log(quat_multiply(quat_conjugate(self.aux[name]), local_q))
            mean = np.concatenate([local_p, r, [0.0]])
            a = np.eye(7)
            a[:3, :3] = frame.rotation
            base = quat_multiply(frame.quaternion, self.aux[name])
            a[3:6, 3:6] = quat_to_matrix(base) @ left_jacobian(r)
            a_inv = np.linalg.inv(a)
            cov = a_inv @ world_cov @ a_inv.T
            if gripper is None:
                mean[6] = kmp.predict_mean([phase])[0, 6]
                cov[6, :], cov[:, 6], cov[6, 6] = 0.0, 0.0, 1.0
            else:
                mean[6] = gripper
            out.kmps[name] = kmp.with_via_points([phase], mean[None], cov[None])
        return out

    def to_dict(self) -> dict:
        """Plain data (lists, floats, strings) with a format version; see :meth:`from_dict`."""
        return {
            "format": "clasp-tpkmp",
            "version": TPKMP_VERSION,
            "frame_names": list(self.frame_names),
            "duration": float(self.duration),
            "hyper": _plain(self.hyper),
            "locals": {
                n: {"aux_quaternion": self.aux[n].tolist(), "kmp": self.kmps[n].to_dict()}
                for n in self.frame_names
            },
        }

    @classmethod
    def from_dict(cls, data: dict) -> TPKMP:
        """Rebuild from :meth:`to_dict` output (refits the Cholesky factors).

        Raises
        ------
        ValueError
            Unknown version or missing / wrongly shaped field, naming it.
        """
        check_version(data, TPKMP_VERSION, "tpkmp")
        try:
            names = [str(n) for n in data["frame_names"]]
            duration = float(data["duration"])
            locals_ = data["locals"]
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"tpkmp: missing or invalid field {exc}") from exc
        kmps, aux = {}, {}
        for n in names:
            entry = locals_.get(n) if isinstance(locals_, dict) else None
            if entry is None:
                raise ValueError(f"tpkmp.locals.{n}: missing")
            if "aux_quaternion" not in entry or "kmp" not in entry:
                raise ValueError(f"tpkmp.locals.{n}: needs aux_quaternion and kmp")
            aux[n] = check_array(f"tpkmp.locals.{n}.aux_quaternion", entry["aux_quaternion"], (4,))
            kmps[n] = KMP.from_dict(entry["kmp"], where=f"tpkmp.locals.{n}.kmp")
            if kmps[n].n_outputs != 7:
                raise ValueError(f"tpkmp.locals.{n}.kmp.mu: expected 7 outputs")
        return cls(names, kmps, aux, duration, dict(data.get("hyper") or {}))


def _plain(value):
    """Recursively convert numpy scalars / arrays to plain Python data."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value
