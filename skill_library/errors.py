"""The one exception the library raises for bad files and bad requests."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["LibraryError"]


class LibraryError(ValueError):
    """A library file is unreadable or invalid, or a request cannot be met.

    The message always reads ``"{file}: field {field}: {detail}"``.

    Attributes
    ----------
    file : Path
        The file (or directory) at fault.
    field : str
        The field at fault, dotted / indexed (``model``, ``demos[2]``, ``schema.skill_name``).
    detail : str
        What is wrong.
    """

    def __init__(self, file: str | os.PathLike, field: str, detail: str) -> None:
        self.file = Path(file)
        self.field = field
        self.detail = detail
        super().__init__(f"{file}: field {field}: {detail}")
