"""The layers of DESIGN.md: nothing under core/ or skill_library/ imports the UI libraries."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
UI = ("textual", "rich", "clasp_tui")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("package", ["core", "skill_library"])
def test_core_and_library_import_no_ui(package):
    found = {str(f.relative_to(ROOT)): sorted(_imports(f) & set(UI))
             for f in sorted((ROOT / package).rglob("*.py"))}
    assert not {f: names for f, names in found.items() if names}
