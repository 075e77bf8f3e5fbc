"""Exceptions of vibmodel.

Every input problem is an :class:`InputError` carrying the *path* of the offending field
(as written in a platform file, e.g. ``chains[1].bars[0].section.circle``) and the value,
so that the CLI can print one line and exit with status 2.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

#: at most this many characters of a value are quoted in an error message
QUOTE_LIMIT = 80


def quote(value: Any, limit: int = QUOTE_LIMIT) -> str:
    """``repr(value)`` cut to at most ``limit`` characters (``…`` and the full length marked).

    Error messages quote the offending value; a 10 MB string or a list of a million numbers must
    not be echoed whole. Long containers are not even fully converted: only their head is.
    """
    if isinstance(value, (list, tuple)) and len(value) > limit:
        head = repr(type(value)(value[:limit]))
        text = f"{head[:-1]}, … ({len(value)} items){head[-1]}"
    elif isinstance(value, dict) and len(value) > limit:
        text = f"{{… {len(value)} entries}}"
    elif isinstance(value, str) and len(value) > 4 * limit:
        text = repr(value[: 4 * limit])
    else:
        text = repr(value)
    if len(text) <= limit:
        return text
    full = f" ({len(value)} characters)" if isinstance(value, str) else ""
    return text[: limit - 1] + "…" + full


class VibmodelError(Exception):
    """Base class of all errors raised by vibmodel."""


class InputError(VibmodelError, ValueError):
    """A field of the input is invalid.

    Parameters
    ----------
    path : str
        Location of the field, e.g. ``"chains[0].bars[1].section.circle"``.
    message : str
        What is wrong, e.g. ``"must be > 0, got -0.01"``.
    """

    def __init__(self, path: str, message: str):
        self.path = path
        self.message = message
        super().__init__(f"{path}: {message}" if path else message)


class MechanismError(VibmodelError):
    """A static problem has zero-stiffness (free) motions, so it has no unique solution."""

    def __init__(self, message: str, free_motions: np.ndarray | None = None):
        self.free_motions = free_motions
        super().__init__(message)


class LockedError(VibmodelError):
    """The rigid chains leave the solid no admissible motion at all."""
