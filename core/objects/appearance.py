"""Appearance models of the catalogue objects: what they may look like, drawn per scene seed.

An object's look is its catalogue colour scaled per channel by a shade factor, painted with a
procedural texture of its kind (:attr:`~core.objects.catalogue.ObjectModel.texture`):

``print``    labels and print, as on boxes and cans: a label band in a second colour with rows
             of "text" blocks, a logo, stripes; the colours besides the body colour are random;
``mottled``  fruit skin: low-frequency blotches mixing the body colour with a neighbouring hue,
             streaks along the meridians and small light speckles;
``glaze``    a glazed dish: a faint cloudiness and a few concentric bands;
``brushed``  machined metal: fine streaks along one direction;
``painted``  painted parts: a faint low-frequency unevenness;
``plain``    the flat colour.

Texture images are ``(H, W, 3) uint8``, row 0 at the top (texture coordinate ``v = 1``), laid out
as the bodies map them (:mod:`core.robot.visuals`): the lower :data:`SIDE_V` of the image wraps
around the object's sides (``u`` along the perimeter, ``v`` up the height), the band above it
covers the top and bottom faces (``u`` the angle, ``v`` the radius for round parts).

Three spreads are defined: :data:`SCENE_SPREAD` (the workcell's own variation, what a scene seed
draws), :data:`TRAINING_SPREAD` (wider, for the perception classifier's synthetic data, so that it
does not learn one palette) and :data:`FLAT_TRAINING_SPREAD` (the training data's plainly lit
scenes: flat, untextured looks, most of them in any colour, so that an object repainted flat in a
colour it never had is still known by its shape). This module uses numpy only.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass, field

import numpy as np

from core.objects.catalogue import ObjectModel, model_for

__all__ = ["FLAT_TRAINING_SPREAD", "SCENE_SPREAD", "SIDE_V", "TEXTURES", "TRAINING_SPREAD",
           "Look", "Spread", "draw_look", "noise_field", "texture_image"]

TEXTURES = ("print", "mottled", "glaze", "brushed", "painted", "plain")
SIDE_V = 0.7
"""Fraction of the texture (from the bottom, ``v`` in [0, SIDE_V]) that wraps around the sides."""
TEXTURE_SIZE = 128
"""Edge of the generated texture images (pixels)."""


@dataclass(frozen=True)
class Spread:
    """How far a drawn look may stray from the catalogue colour.

    Attributes
    ----------
    shade : tuple of float
        Each colour channel is multiplied by ``U(shade[0], shade[1])``.
    hue_shift : float
        Largest rotation of the hue (fraction of the colour circle, both ways).
    random_colour : float
        Probability that the body colour is replaced by a uniformly random one.
    flat : float
        Probability that the look has no texture: the body colour alone (parts too).
    """

    shade: tuple[float, float] = (0.8, 1.2)
    hue_shift: float = 0.0
    random_colour: float = 0.0
    flat: float = 0.0


SCENE_SPREAD = Spread()
"""The workcell's variation: every channel x U(0.8, 1.2), the texture drawn anew."""
TRAINING_SPREAD = Spread(shade=(0.6, 1.4), hue_shift=0.08, random_colour=0.3, flat=0.15)
"""Synthetic training data: wider shades, hue shifts, 30 % of the looks in any colour and 15 %
without texture."""
FLAT_TRAINING_SPREAD = Spread(shade=(0.85, 1.15), random_colour=0.6, flat=1.0)
"""The training data's plainly lit scenes: flat looks, 60 % of them in any colour (catalogue
objects and distractors alike, so that in a flat rendering the hue says nothing of the class)."""


@dataclass(frozen=True)
class Look:
    """One drawn appearance of an object.

    Attributes
    ----------
    label : str
        Catalogue label (or a distractor's name).
    rgb : tuple of float, shape (3,)
        Body colour in [0, 1] after shading.
    texture : ndarray, shape (H, W, 3), uint8
        The texture image (row 0 at the top).
    parts : dict of str to ndarray
        Textures of named parts with a colour of their own (the station's ``shaft``).
    """

    label: str
    rgb: tuple[float, float, float]
    texture: np.ndarray
    parts: dict = field(default_factory=dict)


def noise_field(rng: np.random.Generator, shape: tuple[int, int], cells: tuple[int, int],
                octaves: int = 1) -> np.ndarray:
    """Smooth value noise in [-1, 1], shape ``shape``: bilinear interpolation of a random grid.

    Parameters
    ----------
    rng : Generator
    shape : (H, W)
    cells : (rows, cols)
        Grid cells of the coarsest octave; each further octave doubles them at half amplitude.
    octaves : int
    """
    h, w = shape
    out = np.zeros(shape)
    amp, total = 1.0, 0.0
    for k in range(octaves):
        gy, gx = cells[0] * 2**k, cells[1] * 2**k
        grid = rng.uniform(-1, 1, (gy + 1, gx + 1))
        y = np.linspace(0, gy, h, endpoint=False)[:, None]
        x = np.linspace(0, gx, w, endpoint=False)[None, :]
        y0, x0 = np.floor(y).astype(int), np.floor(x).astype(int)
        fy, fx = y - y0, x - x0
        fy, fx = fy * fy * (3 - 2 * fy), fx * fx * (3 - 2 * fx)  # smoothstep
        top = grid[y0, x0] * (1 - fx) + grid[y0, x0 + 1] * fx
        bottom = grid[y0 + 1, x0] * (1 - fx) + grid[y0 + 1, x0 + 1] * fx
        out += amp * (top * (1 - fy) + bottom * fy)
        total += amp
        amp *= 0.5
    return out / total


def _hue_rotate(rgb: np.ndarray, shift: float) -> np.ndarray:
    h, s, v = colorsys.rgb_to_hsv(*np.clip(rgb, 0, 1))
    return np.array(colorsys.hsv_to_rgb((h + shift) % 1.0, s, v))


def _random_colour(rng: np.random.Generator) -> np.ndarray:
    return np.array(colorsys.hsv_to_rgb(rng.uniform(), rng.uniform(0.0, 1.0),
                                        rng.uniform(0.25, 1.0)))


def _any_colour(rng: np.random.Generator) -> np.ndarray:
    """A body colour from the whole gamut, near-black and near-white included."""
    return np.array(colorsys.hsv_to_rgb(rng.uniform(), rng.uniform(0.0, 1.0),
                                        rng.uniform(0.04, 1.0)))


def _body_colour(base, rng: np.random.Generator, spread: Spread) -> np.ndarray:
    rgb = np.asarray(base[:3], dtype=float)
    if rng.uniform() < spread.random_colour:
        rgb = _any_colour(rng)
    if spread.hue_shift > 0:
        rgb = _hue_rotate(rgb, rng.uniform(-spread.hue_shift, spread.hue_shift))
    return np.clip(rgb * rng.uniform(*spread.shade, size=3), 0.0, 1.0)


def _fill(img: np.ndarray, rows: slice, cols: slice, colour) -> None:
    img[rows, cols] = colour


def _print(rng, body, size) -> np.ndarray:
    """Label band, text rows, logo and stripes on the side region; a lid on top."""
    h = w = size
    side = int(round(h * SIDE_V))
    img = np.ones((h, w, 3)) * body
    img *= 1 + 0.06 * noise_field(rng, (h, w), (3, 3))[..., None]
    band_colour = _random_colour(rng) if rng.uniform() < 0.7 else np.ones(3) * rng.choice([0.1,
                                                                                            0.95])
    ink = np.ones(3) * rng.uniform(0.0, 0.2) if band_colour.mean() > 0.45 else np.ones(3) * 0.95
    # the side region spans rows [h - side, h); row h - 1 is the bottom of the sides
    lo = h - side + int(side * rng.uniform(0.15, 0.4))
    hi = h - int(side * rng.uniform(0.1, 0.35))
    img[lo:hi] = band_colour
    for _ in range(rng.integers(2, 5)):  # rows of words
        r0 = rng.integers(lo + 2, max(lo + 3, hi - 4))
        th = rng.integers(2, 5)
        c = rng.integers(0, w // 8)
        while c < w - 4:
            word = rng.integers(3, 14)
            _fill(img, slice(r0, min(hi, r0 + th)), slice(c, min(w, c + word)), ink)
            c += word + rng.integers(2, 6)
    # a logo: a disc or a diamond of a third colour, somewhere on the sides
    logo = _random_colour(rng)
    cy = rng.integers(h - side + 6, h - 6)
    cx = rng.integers(8, w - 8)
    rad = rng.integers(4, 11)
    yy, xx = np.mgrid[0:h, 0:w]
    shape = (np.hypot(yy - cy, xx - cx) < rad) if rng.uniform() < 0.5 else (
        np.abs(yy - cy) + np.abs(xx - cx) < rad)
    img[shape] = logo
    if rng.uniform() < 0.5:  # vertical stripes below the band
        period = rng.integers(6, 20)
        stripe = (xx % period) < period // 3
        region = stripe & (yy >= hi) & (yy < h)
        img[region] = img[region] * rng.uniform(0.6, 0.9)
    return img


def _mottled(rng, body, size) -> np.ndarray:
    """Blotches of a neighbouring hue, meridian streaks and light speckles."""
    h = w = size
    other = _hue_rotate(body, rng.uniform(0.06, 0.14) * rng.choice([-1, 1]))
    other = np.clip(other * rng.uniform(0.9, 1.3), 0, 1)
    mix = np.clip(0.5 + 0.8 * noise_field(rng, (h, w), (3, 4), octaves=3), 0, 1)[..., None]
    mix = mix * rng.uniform(0.3, 0.8)
    img = body * (1 - mix) + other * mix
    streak = noise_field(rng, (h, w), (2, 24), octaves=2)  # fast along u, slow along v
    img *= 1 + 0.10 * streak[..., None]
    n = rng.integers(40, 120)
    ys, xs = rng.integers(0, h, n), rng.integers(0, w, n)
    img[ys, xs] = np.clip(img[ys, xs] * 1.5 + 0.15, 0, 1)
    return img


def _glaze(rng, body, size) -> np.ndarray:
    h = w = size
    img = np.ones((h, w, 3)) * body
    img *= 1 + 0.04 * noise_field(rng, (h, w), (4, 4), octaves=2)[..., None]
    top = h - int(round(h * SIDE_V))  # rows [0, top) are the faces, v = radius
    for _ in range(rng.integers(0, 3)):  # concentric bands: rows of the top region
        r = rng.integers(1, max(2, top - 2))
        img[r:r + rng.integers(1, 3)] = _random_colour(rng) * 0.8
    return img


def _brushed(rng, body, size) -> np.ndarray:
    h = w = size
    img = np.ones((h, w, 3)) * body
    img *= 1 + 0.08 * noise_field(rng, (h, w), (40, 2), octaves=2)[..., None]
    return img


def _painted(rng, body, size) -> np.ndarray:
    h = w = size
    img = np.ones((h, w, 3)) * body
    img *= 1 + 0.05 * noise_field(rng, (h, w), (3, 3), octaves=2)[..., None]
    return img


_PAINTERS = {"print": _print, "mottled": _mottled, "glaze": _glaze, "brushed": _brushed,
             "painted": _painted, "plain": lambda rng, body, size: np.ones((size, size, 3)) * body}


def texture_image(kind: str, body_rgb, rng: np.random.Generator,
                  size: int = TEXTURE_SIZE) -> np.ndarray:
    """A procedural texture of one kind, shape (size, size, 3) uint8.

    Parameters
    ----------
    kind : str
        One of :data:`TEXTURES`.
    body_rgb : array_like, shape (3,)
        Body colour in [0, 1].
    rng : Generator
    """
    if kind not in _PAINTERS:
        raise ValueError(f"unknown texture {kind!r}; known: {', '.join(TEXTURES)}")
    img = _PAINTERS[kind](rng, np.asarray(body_rgb, dtype=float), size)
    return np.clip(np.round(255 * img), 0, 255).astype(np.uint8)


def draw_look(model: ObjectModel | str, rng: np.random.Generator,
              spread: Spread = SCENE_SPREAD) -> Look:
    """Draw one look of a catalogue object (or any model with ``rgba`` and ``texture``).

    Parameters
    ----------
    model : ObjectModel or str
        The object (a label is looked up in the catalogue).
    rng : Generator
        Draws the shade and the texture.
    spread : Spread
        :data:`SCENE_SPREAD` for a scene, :data:`TRAINING_SPREAD` for training data.
    """
    m = model_for(model) if isinstance(model, str) else model
    rgb = _body_colour(m.rgba, rng, spread)
    flat = spread.flat > 0 and rng.uniform() < spread.flat  # no draw at 0: scene looks unchanged
    tex = texture_image("plain" if flat else getattr(m, "texture", "plain"), rgb, rng)
    parts = {}
    shaft = getattr(m, "params", {}).get("shaft_rgba")
    if shaft is not None:
        parts["shaft"] = texture_image("plain" if flat else "brushed",
                                       _body_colour(shaft, rng, spread), rng)
    return Look(m.label, tuple(float(v) for v in rgb), tex, parts)
