"""What ``--scene`` names: a built-in workcell scene or a YAML scene file, resolved once.

The built-in scenes are :data:`core.robot.scenes.SCENES`; a scene file is YAML with an
``objects:`` list of ``{label, position, quaternion, size}`` (see
:mod:`core.perception.manual`, which validates it and normalises quaternions that are a rounding
away from unit norm, with a warning). Both give the same two things: the scene to build in the
simulator (:meth:`SceneSource.spec`) and, for ``clasp decide``, the objects as detections
(:meth:`SceneSource.observation`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from core.objects import model_for
from core.perception.manual import SceneFileError, SceneFileWarning, load_scene_file
from core.perception.types import DetectedObject, Observation
from core.robot.scenes import SCENES, SceneSpec, UnknownSceneError, make_scene, scene_from_objects

__all__ = ["SceneSource", "resolve_scene"]


@dataclass
class SceneSource:
    """A resolved ``--scene`` argument.

    Attributes
    ----------
    arg : str
        What was given (a scene name or a file path).
    name : str
        The scene name, or the file's stem.
    path : Path or None
        The scene file, if it is one.
    objects : list of DetectedObject
        The file's objects (validated); empty for a named scene.
    warnings : list of str
        Repairs made while reading the file (e.g. a quaternion normalised).
    particles : dict of str to int
        Pour particles spawned inside each listed container (the file's ``particles:``).
    """

    arg: str
    name: str
    path: Path | None = None
    objects: list[DetectedObject] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    particles: dict[str, int] = field(default_factory=dict)

    @property
    def is_file(self) -> bool:
        return self.path is not None

    def spec(self, seed: int | None = None) -> SceneSpec:
        """The scene to load in a :class:`~core.robot.world.World`: a named scene's layout
        (seeded), or the file's objects at their poses (``seed`` does not move them)."""
        if self.path is None:
            return make_scene(self.name, seed)
        return scene_from_objects([{**o.to_dict(), "particles": self.particles.get(o.label, 0)}
                                   for o in self.objects], name=self.name)

    def observation(self, seed: int | None = None) -> Observation:
        """The scene's objects as detections (exact poses, catalogue sizes for a named scene)."""
        if self.path is not None:
            return Observation(list(self.objects))
        spec = make_scene(self.name, seed)
        return Observation([DetectedObject(o.label, o.position, o.quaternion,
                                           model_for(o.label).size, 1.0, "scene")
                            for o in spec.objects])


def resolve_scene(arg: str) -> SceneSource:
    """Resolve a scene name or a YAML scene file.

    Raises
    ------
    UnknownSceneError
        ``arg`` is neither a scene name nor an existing file; the message lists the scenes.
    core.perception.manual.SceneFileError
        The file is malformed (the message names the file, the entry and the field).
    """
    arg = str(arg)
    if arg in SCENES:
        return SceneSource(arg, arg)
    path = Path(arg).expanduser()
    if not path.is_file():
        hint = f"no scene file {arg!r}; " if arg.endswith((".yaml", ".yml")) or "/" in arg \
            else f"unknown scene {arg!r}; "
        raise UnknownSceneError(f"{hint}known scenes: {', '.join(SCENES)} (or a scene YAML "
                                "file, e.g. examples/scenes/tabletop.yaml)")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SceneFileWarning)
        objects = load_scene_file(path)
    notes = [str(w.message) for w in caught if issubclass(w.category, SceneFileWarning)]
    return SceneSource(arg, path.stem, path, objects, notes, _particles(path))


def _particles(path: Path) -> dict[str, int]:
    """``particles: N`` of the file's entries (pour sources), by label; the file is valid."""
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    out = {}
    for entry in data.get("objects", []):
        n = entry.get("particles")
        if n is not None:
            if not isinstance(n, int) or isinstance(n, bool) or not 0 <= n <= 200:
                raise SceneFileError(f"{path}: object {entry.get('label')!r}: field 'particles' "
                                     f"must be an integer in [0, 200], got {n!r}")
            out[str(entry["label"])] = n
    return out
