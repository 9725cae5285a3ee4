"""Regenerate the shipped seed skills from scripted demonstrations.

    python -m core.assistant.seeds [--out skill_library/seeds] [--demos 4] [--seed 0]
                                   [--style human|scripted]
    python -m core.assistant.seeds --retrain [--out skill_library/seeds]

Each seed skill is learned exactly as a user's would be: the demonstrator records human-style
demonstrations (a person's variation; object poses randomised between them; each checked), the
raw recordings are written first, then the embedded reasoner writes the schema and the TP-KMP
is trained. ``--retrain`` keeps each shipped skill's recordings and schema and trains its TP-KMP
again with the current learning (what a change to the learning, not to the demonstrator, needs).
"""

from __future__ import annotations

import argparse
import dataclasses
import shutil
import tempfile
from pathlib import Path

from core.assistant.learn import fit_model, learn_skill
from core.robot.demonstrator import demonstration_set
from core.vlm.reasoner import make_reasoner
from skill_library.library import SEEDS_DIR, SkillLibrary, load_skill_dir

__all__ = ["SEEDS", "make_seeds", "retrain_seeds"]

SEEDS = {
    # skill name: (scripted task, objects by demonstrator role, base seed)
    "pick_and_place": ("pick_and_place", {"pick": "apple", "place": "plate"}, 100),
    "pick_and_pour": ("pick_and_pour", {"source": "potted_meat_can", "target": "cracker_box"}, 200),
}


def make_seeds(out: Path = SEEDS_DIR, n_demos: int = 4, seed: int = 0,
               only: list[str] | None = None, style: str = "human") -> list[str]:
    """Record, learn and write the seed skills into ``out`` (one skill directory each)."""
    reasoner = make_reasoner("embedded")
    made = []
    with tempfile.TemporaryDirectory() as tmp:
        lib = SkillLibrary(Path(tmp) / "lib")
        for name, (task, objects, base) in SEEDS.items():
            if only and name not in only:
                continue
            recs = demonstration_set(task, n=n_demos, seed=base + seed, style=style, **objects)
            skill = learn_skill(recs, lib, reasoner, name_hint=name, scene=f"{style}:{task}")
            _replace(lib.path(skill.name), Path(out) / name)
            made.append(skill.name)
    return made


def retrain_seeds(out: Path = SEEDS_DIR, only: list[str] | None = None) -> list[str]:
    """Train the TP-KMP of each seed skill in ``out`` again from its own recordings and schema
    (with its recorded hyperparameters over the current learning defaults); the recordings,
    schema and provenance stay as they are."""
    made = []
    with tempfile.TemporaryDirectory() as tmp:
        lib = SkillLibrary(Path(tmp) / "lib")
        for name in SEEDS:
            if only and name not in only:
                continue
            shipped = load_skill_dir(Path(out) / name, name)
            hyper = shipped.provenance.get("hyperparameters") or {}
            model = fit_model(shipped.recordings, shipped.schema, **hyper)
            lib.add(dataclasses.replace(shipped, model=model))
            _replace(lib.path(name), Path(out) / name)
            made.append(name)
    return made


def _replace(source: Path, target: Path) -> None:
    """Copy the skill directory ``source`` over ``target`` (staged next to it, then renamed)."""
    staging = target.parent / f".{target.name}.new"
    shutil.rmtree(staging, ignore_errors=True)
    shutil.copytree(source, staging)
    if target.exists():
        shutil.rmtree(target)
    staging.rename(target)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(SEEDS_DIR))
    ap.add_argument("--demos", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--style", choices=("human", "scripted"), default="human")
    ap.add_argument("--retrain", action="store_true",
                    help="keep the recordings and schemas; train the models again")
    args = ap.parse_args(argv)
    if args.retrain:
        for name in retrain_seeds(Path(args.out), args.only):
            print(f"retrained seed skill {name} -> {Path(args.out) / name}")
        return 0
    for name in make_seeds(Path(args.out), args.demos, args.seed, args.only, args.style):
        print(f"wrote seed skill {name} -> {Path(args.out) / name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
