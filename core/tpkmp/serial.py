"""Validation for ``to_dict`` / ``from_dict``: errors name the field, its value and the range.

:func:`validate_tpkmp_dict` checks a stored model (plain data, as read from YAML) against
:data:`MODEL_BOUNDS` *before* anything is built from it, so a model that loads is one whose
prediction is finite and cheap: every array finite and of the right shape, covariances symmetric
positive definite, quaternions unit, scales and regularisers positive within sane bounds, sizes
and iteration counts bounded. The bounds are generous for any model CLASP learns (the shipped
seeds sit far inside them) and say what the numbers mean physically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "HYPER_BOUNDS",
    "MODEL_BOUNDS",
    "Bound",
    "FieldError",
    "check_array",
    "check_version",
    "show",
    "validate_hyper",
    "validate_tpkmp_dict",
]


class FieldError(ValueError):
    """A stored value is out of its allowed range; ``field`` is its dotted / indexed path."""

    def __init__(self, field: str, detail: str) -> None:
        self.field = field
        self.detail = detail
        super().__init__(f"{field}: {detail}")


def show(value: Any, limit: int = 80) -> str:
    """``repr`` of a value cut to ``limit`` characters (what an error message quotes)."""
    text = repr(value) if not isinstance(value, np.ndarray) else np.array2string(
        value, threshold=6, precision=4)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


@dataclass(frozen=True)
class Bound:
    """A closed (or half-open) interval a stored number must lie in."""

    lo: float
    hi: float
    integer: bool = False
    lo_open: bool = False
    unit: str = ""

    def text(self) -> str:
        kind = "an integer" if self.integer else "a number"
        lo = f"> {self.lo:g}" if self.lo_open else f">= {self.lo:g}"
        unit = f" {self.unit}" if self.unit else ""
        return f"{kind} {lo} and <= {self.hi:g}{unit}"

    def check(self, field: str, value: Any) -> float | int:
        """Return ``value`` (int or float) if it is in range, else raise FieldError."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise FieldError(field, f"is {show(value)} ({type(value).__name__}); "
                             f"allowed: {self.text()}")
        if self.integer and not isinstance(value, int):
            raise FieldError(field, f"is {show(value)}; allowed: {self.text()}")
        ok = math.isfinite(value) and (value > self.lo if self.lo_open else value >= self.lo) \
            and value <= self.hi
        if not ok:
            raise FieldError(field, f"is {show(value)}; allowed: {self.text()}")
        return value


MODEL_BOUNDS: dict[str, Any] = {
    "frames": Bound(1, 8, integer=True),
    "duration": Bound(0.5, 120.0, unit="s"),
    "n_reference": Bound(1, 500, integer=True),
    "total_reference": Bound(1, 2000, integer=True),
    "s": Bound(0.0, 1.0),
    "position": Bound(0.0, 2.0, unit="m (norm of a local mean position)"),
    "rotation": Bound(0.0, 2 * math.pi, unit="rad (norm of a local rotation vector)"),
    "gripper": Bound(-0.1, 1.1, unit="(gripper opening, m or 0..1)"),
    "sigma_eigenvalue": Bound(0.0, 1.0e4, lo_open=True),
    "sigma_asymmetry": 1e-9,
    "quaternion_norm": 1e-6,
    "length_scale": Bound(1e-4, 10.0),
    "lambda_mean": Bound(1e-9, 1e9, lo_open=True),
    "lambda_cov": Bound(1e-9, 1e9, lo_open=True),
    "cov_scale": Bound(0.0, 1.0e6, lo_open=True),
    "governance_samples": Bound(2, 5000, integer=True),
    "arrangement_mean": Bound(-10.0, 10.0, unit="m"),
    "arrangement_eigenvalue": Bound(1e-8, 1e4),
    "weight": Bound(-1e-9, 1.0 + 1e-9),  # [0, 1] up to rounding
}
"""Bounds of a stored TP-KMP (``model`` in a skill file).

``frames`` frames per model, ``duration`` its execution time, ``n_reference`` reference points
per local KMP and ``total_reference`` over all frames (the mean and covariance systems are
``7 N`` square: 500 points is a 3500 x 3500 factorisation, about 0.2 s and 100 MB each);
``s`` reference phases (non-decreasing); local means: ``position`` norm (the arm reaches 0.855 m,
so a TCP more than 2 m from an object frame is not a motion in the workcell), ``rotation``
norm, ``gripper`` value; ``sigma`` each reference covariance symmetric (``|S - S^T| <=
sigma_asymmetry * max|S|``) with eigenvalues in ``sigma_eigenvalue`` (positive definite, a
standard deviation of at most 100 m / rad); ``aux_quaternion`` unit within
``quaternion_norm``; the kernel length scale, the two regularisers and the covariance scale
positive within their bounds; ``governance`` phase samples and weights in [0, 1];
``arrangement`` means and covariance eigenvalues (the covariance is at least the arrangement's
spread floor, 0.02 m squared, in a learned model).
"""

HYPER_BOUNDS: dict[str, Any] = {
    "n_components": Bound(1, 100, integer=True),
    "n_reference": Bound(2, 500, integer=True),
    "kernel": ("rbf", "matern52"),
    "length_scale": MODEL_BOUNDS["length_scale"],
    "lambda_mean": MODEL_BOUNDS["lambda_mean"],
    "lambda_cov": MODEL_BOUNDS["lambda_cov"],
    "cov_scale": ("auto", None, MODEL_BOUNDS["cov_scale"]),
    "gmm_reg": Bound(0.0, 1.0),
    "shrinkage": Bound(0.0, 1.0),
    "block_covariance": bool,
    "gmr_spread": bool,
    "gmm_init": ("time", "kmeans"),
    "gmm_samples": Bound(2, 10_000, integer=True),
    "dtw_samples": Bound(2, 10_000, integer=True),
    "dtw_band": Bound(0.0, 1.0),
    "fusion_iterations": Bound(1, 20, integer=True),
    "fusion_floor": (Bound(0.0, 1.0, unit="m"), Bound(0.0, 1.0, unit="rad")),
    "extrapolation": bool,
    "coupling": bool,
    "orientation_lever": (None, Bound(0.01, 10.0, unit="m")),
    "displacement": bool,
    "remoteness": (None, Bound(1.05, 100.0)),
}
"""Bounds of the fit hyperparameters (``model.hyper`` and ``provenance.hyperparameters``);
``fusion_iterations`` is run at every prediction, the sizes at every retraining."""


# ---------------------------------------------------------------------------- arrays
def check_array(name: str, value, shape: tuple) -> np.ndarray:
    """A finite float array of the given shape (``None`` entries match any length >= 1).

    Raises
    ------
    ValueError
        Naming ``name`` when the value is not numeric, not finite or has the wrong shape.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(f"{name}: not a numeric array ({exc})") from exc
    ok = arr.ndim == len(shape) and all(
        (n >= 1 if want is None else n == want) for n, want in zip(arr.shape, shape, strict=False)
    )
    if not ok:
        want = "x".join("N" if w is None else str(w) for w in shape)
        raise ValueError(f"{name}: shape {arr.shape}, expected ({want})")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains non-finite values")
    return arr


def check_version(data, version: int, where: str) -> None:
    """Raise ValueError naming ``where.version`` unless ``data['version'] == version``."""
    if not isinstance(data, dict):
        raise ValueError(f"{where}: expected a mapping, got {type(data).__name__}")
    if data.get("version") != version:
        raise ValueError(
            f"{where}.version: unsupported format version {data.get('version')!r}, "
            f"expected {version}"
        )


def _array(field: str, value: Any, shape: tuple, bound: Bound | None = None) -> np.ndarray:
    """A float array of ``shape`` (None: any length >= 1) with finite entries inside ``bound``."""
    if not isinstance(value, list):
        raise FieldError(field, f"is {show(value)} ({type(value).__name__}); allowed: a list "
                         f"of shape ({'x'.join('N' if w is None else str(w) for w in shape)})")
    try:
        raw = np.asarray(value)
        arr = raw.astype(float) if raw.dtype.kind in "iuf" else None
    except (TypeError, ValueError, OverflowError):
        arr = None
    if arr is None:
        where, what = _locate(value, len(shape))
        raise FieldError(f"{field}{where}", f"is {show(what)}; allowed: numbers in an array of "
                         f"shape ({'x'.join('N' if w is None else str(w) for w in shape)})")
    want = tuple(arr.shape[i] if w is None else w for i, w in enumerate(shape)) \
        if arr.ndim == len(shape) else shape
    if arr.ndim != len(shape) or arr.shape != want or 0 in arr.shape:
        text = "x".join("N" if w is None else str(w) for w in shape)
        raise FieldError(field, f"has shape {arr.shape}; allowed: ({text})")
    bad = ~np.isfinite(arr)
    if bound is not None:
        bad |= ~bad & ((arr <= bound.lo) if bound.lo_open else (arr < bound.lo))
        bad |= ~np.isnan(arr) & (arr > bound.hi)
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        allowed = bound.text() if bound is not None else "finite numbers"
        raise FieldError(f"{field}{list(where)}", f"is {show(float(arr[where]))}; "
                         f"allowed: {allowed}")
    return arr


def _locate(value: Any, ndim: int) -> tuple[str, Any]:
    """The index (``"[3][1]"``) and value of the first entry of a nested list that breaks an
    array of ``ndim`` dimensions: a non-number, or a row of another length than the first."""
    path, node = "", value
    for _ in range(ndim):
        if not isinstance(node, list):
            return path, node
        lengths = [len(v) if isinstance(v, list) else -1 for v in node]
        bad = next((i for i, n in enumerate(lengths) if n != lengths[0]), None)
        if bad is None:
            bad = next((i for i, v in enumerate(node) if not _numeric_tree(v)), 0)
        path, node = f"{path}[{bad}]", node[bad] if node else node
    return path, node


def _numeric_tree(v: Any) -> bool:
    stack = [v]
    while stack:
        x = stack.pop()
        if isinstance(x, list):
            stack.extend(x)
        elif isinstance(x, bool) or not isinstance(x, int | float):
            return False
    return True


def _mapping(field: str, value: Any) -> dict:
    if not isinstance(value, dict):
        raise FieldError(field, f"is {show(value)} ({type(value).__name__}); allowed: a mapping")
    return value


def _check_unit(field: str, q: np.ndarray) -> None:
    norm = float(np.linalg.norm(q))
    tol = MODEL_BOUNDS["quaternion_norm"]
    if abs(norm - 1.0) > tol:
        raise FieldError(field, f"{show(q.tolist())} has norm {norm:.6g}; allowed: a unit "
                         f"quaternion [x, y, z, w] (norm 1 +- {tol:g})")


def _check_sigma(field: str, sigma: np.ndarray, bound: Bound | None = None,
                 index: bool = True) -> None:
    """Each (O, O) matrix of ``sigma`` (N, O, O) symmetric positive definite with eigenvalues
    in ``bound`` (default ``sigma_eigenvalue``); ``index`` names the matrix in the field."""
    scale = np.abs(sigma).max(axis=(1, 2))
    asym = np.abs(sigma - np.swapaxes(sigma, 1, 2)).max(axis=(1, 2))
    tol = MODEL_BOUNDS["sigma_asymmetry"]
    bad = np.nonzero(asym > tol * np.maximum(scale, 1e-300))[0]
    if len(bad):
        i = int(bad[0])
        raise FieldError(f"{field}[{i}]" if index else field,
                         f"is not symmetric (|S - S^T| = {asym[i]:.3g}, max |S| = "
                         f"{scale[i]:.3g}); allowed: symmetric to {tol:g} relative")
    eig = np.linalg.eigvalsh(sigma)
    bound = bound or MODEL_BOUNDS["sigma_eigenvalue"]
    low = (eig[:, 0] <= bound.lo) if bound.lo_open else (eig[:, 0] < bound.lo)
    bad = np.nonzero(low | (eig[:, -1] > bound.hi))[0]
    if len(bad):
        i = int(bad[0])
        raise FieldError(f"{field}[{i}]" if index else field,
                         f"has eigenvalues {eig[i, 0]:.3g} .. {eig[i, -1]:.3g}; allowed: positive "
                         f"definite, eigenvalues {bound.text()}")


# ---------------------------------------------------------------------------- model
def validate_kmp_dict(data: Any, where: str) -> int:
    """Check one local KMP (:meth:`KMP.to_dict` layout, 7 outputs); returns its N."""
    from core.tpkmp.kmp import KERNELS, KMP_VERSION

    data = _mapping(where, data)
    if data.get("version") != KMP_VERSION:
        raise FieldError(f"{where}.version", f"is {show(data.get('version'))}; allowed: "
                         f"{KMP_VERSION}")
    for key in ("kernel", "length_scale", "lambda_mean", "lambda_cov", "s", "mu", "sigma"):
        if key not in data:
            raise FieldError(f"{where}.{key}", "is missing")
    if data["kernel"] not in KERNELS:
        raise FieldError(f"{where}.kernel", f"is {show(data['kernel'])}; allowed: one of "
                         f"{', '.join(KERNELS)}")
    for key in ("length_scale", "lambda_mean", "lambda_cov"):
        MODEL_BOUNDS[key].check(f"{where}.{key}", data[key])
    if data.get("cov_scale") is not None:
        MODEL_BOUNDS["cov_scale"].check(f"{where}.cov_scale", data["cov_scale"])
    s_raw = data["s"]
    if isinstance(s_raw, list):
        MODEL_BOUNDS["n_reference"].check(f"{where}.s (length)", len(s_raw))
    s = _array(f"{where}.s", s_raw, (None,), MODEL_BOUNDS["s"])
    if np.any(np.diff(s) < 0):
        i = int(np.nonzero(np.diff(s) < 0)[0][0]) + 1
        raise FieldError(f"{where}.s[{i}]", f"is {s[i]:.6g} after {s[i - 1]:.6g}; allowed: "
                         "non-decreasing phases")
    n = len(s)
    if isinstance(data["mu"], list) and len(data["mu"]) != n:
        raise FieldError(f"{where}.mu", f"has {len(data['mu'])} rows; allowed: one per phase "
                         f"in s ({n})")
    mu = _array(f"{where}.mu", data["mu"], (n, 7))
    for name, cols in (("position", slice(0, 3)), ("rotation", slice(3, 6))):
        norms = np.linalg.norm(mu[:, cols], axis=1)
        bound = MODEL_BOUNDS[name]
        if norms.max() > bound.hi:
            i = int(np.argmax(norms))
            raise FieldError(f"{where}.mu[{i}]", f"has a {name} of norm {norms[i]:.4g}; "
                             f"allowed: {bound.text()}")
    _array(f"{where}.mu (gripper column)", mu[:, 6].tolist(), (n,), MODEL_BOUNDS["gripper"])
    if isinstance(data["sigma"], list) and len(data["sigma"]) != n:
        raise FieldError(f"{where}.sigma", f"has {len(data['sigma'])} matrices; allowed: one "
                         f"per phase in s ({n})")
    sigma = _array(f"{where}.sigma", data["sigma"], (n, 7, 7))
    _check_sigma(f"{where}.sigma", sigma)
    return n


def validate_hyper(data: Any, where: str, frame_names: list[str] | None = None) -> None:
    """Check fit hyperparameters against :data:`HYPER_BOUNDS`; with ``frame_names`` also the
    composed model's ``governance`` and ``composed_from`` entries. Other keys must be small
    plain data."""
    data = _mapping(where, data)
    for key, value in data.items():
        field = f"{where}.{key}"
        rule = HYPER_BOUNDS.get(key)
        if isinstance(rule, Bound):
            rule.check(field, value)
        elif rule is bool:
            if not isinstance(value, bool):
                raise FieldError(field, f"is {show(value)}; allowed: true or false")
        elif key == "fusion_floor":
            if not isinstance(value, list) or len(value) != 2:
                raise FieldError(field, f"is {show(value)}; allowed: [position std m, "
                                 "orientation std rad], each >= 0 and <= 1")
            for i, (v, b) in enumerate(zip(value, rule, strict=True)):
                b.check(f"{field}[{i}]", v)
        elif key in ("orientation_lever", "remoteness"):
            if value is not None:
                try:
                    rule[1].check(field, value)
                except FieldError as exc:
                    raise FieldError(field, f"{exc.detail}, or null") from None
        elif key == "cov_scale":
            if not (value is None or (isinstance(value, str) and value == "auto")):
                try:
                    MODEL_BOUNDS["cov_scale"].check(field, value)
                except FieldError as exc:
                    raise FieldError(field, f"{exc.detail}, or auto, or null") from None
        elif isinstance(rule, tuple):
            if not isinstance(value, str) or value not in rule:
                raise FieldError(field, f"is {show(value)}; allowed: one of {', '.join(rule)}")
        elif key == "governance" and frame_names is not None:
            _validate_governance(value, field, frame_names)
        elif key == "composed_from" and frame_names is not None:
            _validate_composed_from(value, field, frame_names)
        elif key == "arrangement" and frame_names is not None:
            _validate_arrangement(value, field, frame_names)
        else:
            check_plain(value, field)


def _validate_governance(value: Any, field: str, frame_names: list[str]) -> None:
    value = _mapping(field, value)
    if not isinstance(value.get("phase"), list):
        raise FieldError(f"{field}.phase", f"is {show(value.get('phase'))}; allowed: a list of "
                         "phases in [0, 1]")
    MODEL_BOUNDS["governance_samples"].check(f"{field}.phase (length)", len(value["phase"]))
    phase = _array(f"{field}.phase", value["phase"], (None,), MODEL_BOUNDS["s"])
    if np.any(np.diff(phase) < 0):
        raise FieldError(f"{field}.phase", "is not non-decreasing")
    weights = _mapping(f"{field}.weights", value.get("weights"))
    for name, blocks in weights.items():
        if name not in frame_names:
            raise FieldError(f"{field}.weights.{show(name, 64)}", "is not a frame of the model "
                             f"({', '.join(frame_names)})")
        blocks = _mapping(f"{field}.weights.{name}", blocks)
        for block, w in blocks.items():
            if block not in ("position", "orientation"):
                raise FieldError(f"{field}.weights.{name}.{show(block, 64)}",
                                 "allowed blocks: position, orientation")
            _array(f"{field}.weights.{name}.{block}", w, (len(phase),), MODEL_BOUNDS["weight"])
    extra = set(value) - {"phase", "weights"}
    if extra:
        raise FieldError(f"{field}.{show(sorted(extra)[0], 64)}", "is not a governance field "
                         "(phase, weights)")


def _validate_arrangement(value: Any, field: str, frame_names: list[str]) -> None:
    """``{"p|q": {"mean": (5,), "cov": (5, 5)}}`` for frame pairs (:mod:`core.tpkmp.arrangement`):
    finite means, SPD covariances with eigenvalues in ``arrangement_eigenvalue`` (their inverse
    scales a frame's covariance at every prediction)."""
    value = _mapping(field, value)
    for key, entry in value.items():
        pair = key.split("|") if isinstance(key, str) else []
        if len(pair) != 2 or pair[0] == pair[1] or not set(pair) <= set(frame_names):
            raise FieldError(f"{field}.{show(key, 64)}", "allowed keys: 'p|q' for two frames of "
                             f"the model ({', '.join(frame_names)})")
        entry = _mapping(f"{field}.{key}", entry)
        _array(f"{field}.{key}.mean", entry.get("mean"), (5,), MODEL_BOUNDS["arrangement_mean"])
        cov = _array(f"{field}.{key}.cov", entry.get("cov"), (5, 5))
        _check_sigma(f"{field}.{key}.cov", cov[None], MODEL_BOUNDS["arrangement_eigenvalue"],
                     index=False)


def _validate_composed_from(value: Any, field: str, frame_names: list[str]) -> None:
    if not isinstance(value, list) or len(value) != len(frame_names):
        raise FieldError(field, f"is {show(value)}; allowed: one {{frame, duration}} entry per "
                         f"frame of the model ({len(frame_names)})")
    for i, entry in enumerate(value):
        entry = _mapping(f"{field}[{i}]", entry)
        frame = entry.get("frame")
        if not isinstance(frame, str) or not 0 < len(frame) <= 64:
            raise FieldError(f"{field}[{i}].frame", f"is {show(frame)}; allowed: a frame name "
                             "of 1 to 64 characters")
        MODEL_BOUNDS["duration"].check(f"{field}[{i}].duration", entry.get("duration"))


def validate_tpkmp_dict(data: Any, where: str = "model") -> None:
    """Check a stored TP-KMP (:meth:`TPKMP.to_dict` layout) against :data:`MODEL_BOUNDS`.

    Raises
    ------
    FieldError
        Naming the field (``model.locals.object.kmp.sigma[12]``), its value and the allowed
        range.
    """
    with np.errstate(all="ignore"):  # huge values are reported, not warned about
        _validate_tpkmp(data, where)


def _validate_tpkmp(data: Any, where: str) -> None:
    from core.tpkmp.model import TPKMP_VERSION

    data = _mapping(where, data)
    if data.get("version") != TPKMP_VERSION:
        raise FieldError(f"{where}.version", f"is {show(data.get('version'))}; allowed: "
                         f"{TPKMP_VERSION}")
    names = data.get("frame_names")
    if not isinstance(names, list):
        raise FieldError(f"{where}.frame_names", f"is {show(names)}; allowed: a list of names")
    MODEL_BOUNDS["frames"].check(f"{where}.frame_names (length)", len(names))
    for i, n in enumerate(names):
        if not isinstance(n, str) or not 0 < len(n) <= 64 or not n.isprintable():
            raise FieldError(f"{where}.frame_names[{i}]", f"is {show(n)}; allowed: a printable "
                             "name of 1 to 64 characters")
    if len(set(names)) != len(names):
        raise FieldError(f"{where}.frame_names", f"{show(names)} repeats a name")
    MODEL_BOUNDS["duration"].check(f"{where}.duration", data.get("duration"))
    locals_ = _mapping(f"{where}.locals", data.get("locals"))
    extra = [k for k in locals_ if k not in names]
    if extra:
        raise FieldError(f"{where}.locals.{show(extra[0], 64)}", "is not in frame_names "
                         f"({', '.join(names)})")
    total = 0
    for n in names:
        entry = _mapping(f"{where}.locals.{n}", locals_.get(n))
        for key in ("aux_quaternion", "kmp"):
            if key not in entry:
                raise FieldError(f"{where}.locals.{n}.{key}", "is missing")
        q = _array(f"{where}.locals.{n}.aux_quaternion", entry["aux_quaternion"], (4,))
        _check_unit(f"{where}.locals.{n}.aux_quaternion", q)
        total += validate_kmp_dict(entry["kmp"], f"{where}.locals.{n}.kmp")
    MODEL_BOUNDS["total_reference"].check(f"{where}.locals (reference points over all frames)",
                                          total)
    validate_hyper(data.get("hyper") or {}, f"{where}.hyper", names)


# ---------------------------------------------------------------------------- plain data
PLAIN_LIMITS = {"depth": 16, "items": 100_000, "string": 4096}
"""Free-form plain data (metadata, extra provenance): nesting depth, total items, string
length."""


def check_plain(value: Any, field: str, limits: dict | None = None) -> None:
    """Check free-form plain data is small: bounded depth, item count and string length, only
    YAML / JSON scalars (finite numbers), string keys. Iterative (no recursion)."""
    lim = {**PLAIN_LIMITS, **(limits or {})}
    stack: list[tuple[Any, str, int]] = [(value, field, 0)]
    items = 0
    while stack:
        v, where, depth = stack.pop()
        items += 1
        if items > lim["items"]:
            raise FieldError(field, f"holds more than {lim['items']} items")
        if depth > lim["depth"]:
            raise FieldError(where, f"is nested deeper than {lim['depth']} levels")
        if isinstance(v, dict):
            for k, x in v.items():
                if not isinstance(k, str) or len(k) > 64:
                    raise FieldError(f"{where}.{show(k, 64)}", "allowed keys: strings of at "
                                     "most 64 characters")
                stack.append((x, f"{where}.{k}", depth + 1))
        elif isinstance(v, list):
            stack.extend((x, f"{where}[{i}]", depth + 1) for i, x in enumerate(v))
        elif isinstance(v, str):
            if len(v) > lim["string"]:
                raise FieldError(where, f"is a string of {len(v)} characters; allowed: at most "
                                 f"{lim['string']}")
        elif isinstance(v, float):
            if not math.isfinite(v):
                raise FieldError(where, f"is {v}; allowed: finite numbers")
        elif isinstance(v, int) and not isinstance(v, bool):
            if abs(v) > 2**63:
                raise FieldError(where, f"is {show(v)}; allowed: integers within 64 bits")
        elif v is not None and not isinstance(v, bool):
            raise FieldError(where, f"is a {type(v).__name__}; allowed: plain data (mappings, "
                             "lists, strings, numbers, booleans, null)")
