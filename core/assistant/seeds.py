"""Regenerate the shipped seed skills from scripted demonstrations.

    python -m core.assistant.seeds [--out skill_library/seeds] [--demos 4] [--seed 0]
                                   [--style human|scripted]

Each seed skill is learned exactly as a user's would be: the demonstrator records human-style
demonstrations (a person's variation; object poses randomised between them; each checked), the
raw recordings are written first, then the embedded reasoner writes the schema and the TP-KMP
is trained.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

from core.assistant.learn import learn_skill
from core.robot.demonstrator import demonstration_set
from core.vlm.reasoner import make_reasoner
from skill_library.library import SEEDS_DIR, SkillLibrary

__all__ = ["SEEDS", "make_seeds"]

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
            target = Path(out) / name
            staging = Path(out) / f".{name}.new"
            shutil.rmtree(staging, ignore_errors=True)
            shutil.copytree(lib.path(skill.name), staging)
            if target.exists():
                shutil.rmtree(target)
            staging.rename(target)
            made.append(skill.name)
    return made


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(SEEDS_DIR))
    ap.add_argument("--demos", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--style", choices=("human", "scripted"), default="human")
    args = ap.parse_args(argv)
    for name in make_seeds(Path(args.out), args.demos, args.seed, args.only, args.style):
        print(f"wrote seed skill {name} -> {Path(args.out) / name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
