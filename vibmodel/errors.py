"""Exceptions of vibmodel.

Every input problem is an :class:`InputError` carrying the *path* of the offending field
(as written in a platform file, e.g. ``chains[1].bars[0].section.circle``) and the value,
so that the CLI can print one line and exit with status 2.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np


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
