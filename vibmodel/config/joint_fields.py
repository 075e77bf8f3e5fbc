"""Joints of the platform file: type, point, axes, name, and the springs and dampers on their freedoms."""
from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np

from ..errors import InputError, quote
from ..mechanics.joints import JOINT_TYPES, Joint
from .fields import MAX_COEFFICIENT, bounded, no_unknown, number, require, shared_point, string, table, vector

#: joint type -> the field of its axes (None: it has none) and the numbers of axes it takes
AXES_FIELD = {"spherical": ("axes", (0, 3)), "universal": ("axes", (2,)), "flexure": ("axes", (0, 1, 2)),
              "revolute": ("axis", (1,)), "prismatic": ("axis", (1,)), "cylindrical": ("axis", (1,)),
              "planar": ("normal", (1,)), "clamped": (None, (0,))}
#: joint type -> the fields its table may have
JOINT_FIELDS = {jt: frozenset({"type", "at", "name", "stiffness", "damping"} | ({key} if key else set()))
                for jt, (key, _) in AXES_FIELD.items()}
SYMMETRY_RTOL = 1e-9        # relative asymmetry a flexure's 6×6 stiffness or damping may have


def joint(d: Any, path: str, points: tuple = ()) -> Joint:
    """The joint of table ``d`` (``chains[i].joints[k]``); at one of its chain's bar ``points``, its tuple."""
    table(d, path)
    jt = require(d, "type", path)
    if not isinstance(jt, str) or jt not in JOINT_TYPES:
        raise InputError(f"{path}.type", f"unknown joint type {quote(jt)}; expected one of {sorted(JOINT_TYPES)}")
    key, counts = AXES_FIELD[jt]
    no_unknown(d, JOINT_FIELDS[jt], path)
    at = shared_point(vector(require(d, "at", path), f"{path}.at"), points)
    if key == "axis" or key == "normal":
        axes: tuple = (vector(require(d, key, path), f"{path}.{key}", nonzero=True),)
    elif key == "axes" and (key in d or 0 not in counts):
        axes = joint_axes(require(d, key, path), f"{path}.axes", jt, counts)
    else:
        axes = ()
    name = string(d["name"], f"{path}.name") if "name" in d else None
    n = sum(JOINT_TYPES[jt])
    if jt == "flexure" and "stiffness" not in d:
        raise InputError(f"{path}.stiffness", "missing required field (a flexure is held by its stiffness: "
                                              "6 numbers or a 6×6 matrix)")
    stiffness = coefficients(d["stiffness"], f"{path}.stiffness", jt, n) if "stiffness" in d else ()
    damping = coefficients(d["damping"], f"{path}.damping", jt, n) if "damping" in d else ()
    return Joint(sys.intern(str(jt)), at, axes, name, stiffness, damping)     # (one type string in memory)


def joint_axes(v: Any, path: str, jt: str, counts: tuple[int, ...]) -> tuple:
    """The axes of a spherical (3), universal (2) or flexure (1 or 2: its axis, a hint for its y) joint."""
    given = [c for c in counts if c]
    if not isinstance(v, list) or len(v) not in given:
        form = " or ".join(map(str, given))
        raise InputError(path, f"must be a list of {form} axes, got {quote(v)}")
    axes = tuple(vector(a, f"{path}[{i}]", nonzero=True) for i, a in enumerate(v))
    if len(axes) == 1:
        return axes
    a, b, *rest = [tuple(x / math.hypot(*ax) for x in ax) for ax in axes]
    ab = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    # volume (3 axes: triple product) or area (2 axes) spanned by the unit axes: zero when dependent
    size = abs(sum(x * y for x, y in zip(ab, rest[0], strict=True))) if rest else math.hypot(*ab)
    if size < 1e-9:
        what = "the flexure axis and its y hint must not be parallel" if jt == "flexure" else \
            "must be linearly independent"
        raise InputError(path, f"{what}, got {quote(v)}")
    return axes


def coefficients(v: Any, path: str, jt: str, n: int) -> tuple:
    """A joint's ``stiffness`` or ``damping``: ``(k,)`` of one number (the same on every freedom), one
    number per freedom, or (flexure) six rows of six, symmetric and positive semi-definite (SI)."""
    if jt == "clamped":
        raise InputError(path, f"a clamped joint releases no freedom, so it takes no spring or damper, got {quote(v)}")
    if isinstance(v, list) and v and all(isinstance(r, list) for r in v):
        if jt != "flexure":
            raise InputError(path, f"a matrix is for a flexure only; give one number or {n} numbers, got {quote(v)}")
        return matrix6(v, path)
    if not isinstance(v, list):
        if jt == "flexure":
            raise InputError(path, f"must be 6 numbers or a 6×6 matrix for a flexure, got {quote(v)}")
        return (bounded(v, path),)
    if len(v) != n:
        shape = "6 numbers or a 6×6 matrix" if jt == "flexure" else f"one number or a list of {n} (one per freedom)"
        raise InputError(path, f"must be {shape}, got {len(v)} items: {quote(v)}")
    return tuple(bounded(x, f"{path}[{i}]") for i, x in enumerate(v))


def matrix6(v: list, path: str) -> tuple:
    """A symmetric positive semi-definite 6×6 matrix of finite numbers within ±MAX_COEFFICIENT."""
    if len(v) != 6 or any(len(r) != 6 for r in v):
        raise InputError(path, f"must be a 6×6 matrix (6 lists of 6 numbers), got {quote(v)}")
    rows = tuple(tuple(number(x, f"{path}[{i}][{j}]") for j, x in enumerate(r)) for i, r in enumerate(v))
    a = np.array(rows)
    big = float(np.max(np.abs(a)))
    if big > MAX_COEFFICIENT:
        raise InputError(path, f"entries must be at most {MAX_COEFFICIENT:g} in size, got {quote(v)}")
    if np.any(np.abs(a - a.T) > SYMMETRY_RTOL * big):
        raise InputError(path, f"must be symmetric (relative {SYMMETRY_RTOL:g}), got {quote(v)}")
    # of a / max|a|: the eigenvalues of a well-scaled matrix, rounding ~1e-15 of its largest one
    if big > 0 and float(np.linalg.eigvalsh(0.5 * (a + a.T) / big)[0]) < -1e-12:
        raise InputError(path, f"must be positive semi-definite, got {quote(v)}")
    return rows
