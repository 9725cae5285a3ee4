"""The cluster classifier: a small CNN on the crop plus the metric features, run with numpy.

Architecture (:data:`LAYERS`; trained by :mod:`core.perception.train` with torch, shipped as
plain arrays in ``weights/classifier.npz``, so inference needs neither torch nor pickle):

    crop (6, 32, 32) -> conv3x3 16 -> ReLU -> maxpool 2 -> conv3x3 32 -> ReLU -> maxpool 2
                     -> conv3x3 64 -> ReLU -> maxpool 2 -> [mean, max] over 4 x 4  (128)
    features (14), standardised -------------------------------------------------  (14)
    concat (142) -> linear 96 -> ReLU -> linear K -> softmax

The K classes are the catalogue labels the weights were trained on, ``unknown`` (an object the
catalogue does not know) and ``background`` (the arm, pour particles, sensor debris).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

__all__ = ["BACKGROUND", "LAYERS", "UNKNOWN", "WEIGHTS", "Classifier", "default_classifier"]

WEIGHTS = Path(__file__).with_name("weights") / "classifier.npz"
UNKNOWN = "unknown"
BACKGROUND = "background"
LAYERS = (("conv1", 6, 16), ("conv2", 16, 32), ("conv3", 32, 64))
"""Convolutions: (name, in channels, out channels), each 3x3, padding 1, then ReLU, maxpool 2."""
HIDDEN = 96
FORMAT = 1
"""Version of the weights file layout."""


def _conv3x3(x: np.ndarray, w: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3x3 convolution with zero padding 1, channels last: (B, H, W, C) -> (B, H, W, O).

    im2col: the nine shifted copies of the padded input side by side, one matrix product;
    ``w`` is torch's (O, C, 3, 3).
    """
    n, h, wd, c = x.shape
    xp = np.zeros((n, h + 2, wd + 2, c), dtype=np.float32)
    xp[:, 1:-1, 1:-1] = x
    cols = np.empty((n, h, wd, 3, 3, c), dtype=np.float32)
    for i in range(3):
        for j in range(3):
            cols[:, :, :, i, j, :] = xp[:, i:i + h, j:j + wd, :]
    kernel = w.transpose(2, 3, 1, 0).reshape(9 * c, -1)  # (i, j, c) x O
    return (cols.reshape(-1, 9 * c) @ kernel + b).reshape(n, h, wd, -1)


def _pool2(x: np.ndarray) -> np.ndarray:
    """2x2 max pooling, channels last."""
    n, h, w, c = x.shape
    return x.reshape(n, h // 2, 2, w // 2, 2, c).max(axis=(2, 4))


class Classifier:
    """Class probabilities of clusters from their crops and features.

    Parameters
    ----------
    params : dict of str to ndarray
        ``conv{i}.weight`` (O, C, 3, 3), ``conv{i}.bias`` (O,), ``fc1.weight`` (96, 142),
        ``fc1.bias``, ``fc2.weight`` (K, 96), ``fc2.bias``.
    classes : list of str
    feature_mean, feature_std : ndarray, shape (F,)
        Standardisation of the metric features.
    """

    def __init__(self, params: dict[str, np.ndarray], classes: list[str],
                 feature_mean: np.ndarray, feature_std: np.ndarray) -> None:
        self.params = {k: np.asarray(v, dtype=np.float32) for k, v in params.items()}
        self.classes = list(classes)
        self.feature_mean = np.asarray(feature_mean, dtype=np.float32)
        self.feature_std = np.asarray(feature_std, dtype=np.float32)
        k = self.params["fc2.weight"].shape[0]
        if k != len(self.classes):
            raise ValueError(f"classifier: {k} outputs but {len(self.classes)} class names")

    @classmethod
    def load(cls, path: str | Path = WEIGHTS) -> Classifier:
        """Read a weights file (plain arrays, ``allow_pickle=False``)."""
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"classifier weights not found: {path}; regenerate them with "
                                    "`python -m core.perception.train`")
        with np.load(path, allow_pickle=False) as z:
            if int(z["format"]) != FORMAT:
                raise ValueError(f"{path}: weights format {int(z['format'])}, expected {FORMAT}")
            params = {k[2:]: z[k] for k in z.files if k.startswith("p.")}
            return cls(params, [str(c) for c in z["classes"]], z["feature_mean"],
                       z["feature_std"])

    def save(self, path: str | Path) -> Path:
        """Write the weights atomically (temporary file, then rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez_compressed(tmp, format=np.int64(FORMAT), classes=np.array(self.classes),
                            feature_mean=self.feature_mean, feature_std=self.feature_std,
                            **{f"p.{k}": v for k, v in self.params.items()})
        tmp.replace(path)
        return path

    def logits(self, crops: np.ndarray, features: np.ndarray) -> np.ndarray:
        """Raw scores, (B, C, 32, 32) and (B, F) -> (B, K)."""
        x = np.ascontiguousarray(np.asarray(crops, dtype=np.float32).transpose(0, 2, 3, 1))
        for name, _, _ in LAYERS:
            x = _pool2(np.maximum(_conv3x3(x, self.params[f"{name}.weight"],
                                           self.params[f"{name}.bias"]), 0.0))
        pooled = np.concatenate([x.mean(axis=(1, 2)), x.max(axis=(1, 2))], axis=1)
        f = (np.asarray(features, dtype=np.float32) - self.feature_mean) / self.feature_std
        h = np.concatenate([pooled, f], axis=1)
        h = np.maximum(h @ self.params["fc1.weight"].T + self.params["fc1.bias"], 0.0)
        return h @ self.params["fc2.weight"].T + self.params["fc2.bias"]

    def probabilities(self, crops: np.ndarray, features: np.ndarray) -> np.ndarray:
        """Softmax of :meth:`logits`, shape (B, K)."""
        if len(crops) == 0:
            return np.zeros((0, len(self.classes)), dtype=np.float32)
        z = self.logits(crops, features)
        z = np.exp(z - z.max(axis=1, keepdims=True))
        return z / z.sum(axis=1, keepdims=True)


@cache
def default_classifier() -> Classifier:
    """The shipped classifier (read once per process)."""
    return Classifier.load(WEIGHTS)
