"""Skills (TP-KMP + schema + raw demonstrations + provenance) and the on-disk skill library."""

from skill_library.errors import LibraryError
from skill_library.library import SEEDS_DIR, Problem, SkillLibrary, load_skill_dir, renamed
from skill_library.skill import Skill, make_provenance, validate_name

__all__ = [
    "SEEDS_DIR",
    "LibraryError",
    "Problem",
    "Skill",
    "SkillLibrary",
    "load_skill_dir",
    "make_provenance",
    "renamed",
    "validate_name",
]
