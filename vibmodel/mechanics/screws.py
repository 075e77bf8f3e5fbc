r"""Screw algebra: skew matrices, the screw transform ``T`` and the reciprocal-product matrix ``η``.

Conventions (stated once, asserted in the tests):

* a small **displacement screw** at a point is ``Δ = [θX θY θZ δX δY δZ]`` — rotation first (rad, m);
* a **wrench** at a point is ``F = [FX FY FZ MX MY MZ]`` — force first (N, N·m);
* the work of ``F`` on ``Δ`` is ``Fᵀ η Δ`` with ``η = [[0, I3], [I3, 0]]``;
* a local frame with origin ``r`` and axes the columns of ``R`` maps local screws (either kind)
  to global ones at ``O`` by ``T = [[R, 0], [skew(r) R, R]]``.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

#: a vector (3 or 6 components, or a stack of them) as a sequence of floats or an array, SI units
Vector = Sequence[float] | np.ndarray

#: names and SI units of the components of a displacement screw (rotation first) and of a wrench (force first)
DELTA_LABELS = ("theta_X", "theta_Y", "theta_Z", "delta_X", "delta_Y", "delta_Z")
DELTA_UNITS = ("rad", "rad", "rad", "m", "m", "m")
WRENCH_LABELS = ("F_X", "F_Y", "F_Z", "M_X", "M_Y", "M_Z")
WRENCH_UNITS = ("N", "N", "N", "N.m", "N.m", "N.m")

ETA = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])
ETA.setflags(write=False)
#: the 6×6 identity, read-only: the ``U`` and ``Q`` every all-elastic model centred at O shares
IDENTITY6 = np.eye(6)
IDENTITY6.setflags(write=False)


def cross3(a: Vector, b: Vector) -> np.ndarray:
    """``a × b`` for two 3-vectors (a lean ``np.cross`` for the hot assembly path)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], dtype=float)


def skew(r: Vector) -> np.ndarray:
    """Return ``G = skew(r)`` such that ``G @ v == np.cross(r, v)``; ``r`` may be stacked ``(..., 3)``.

    Examples
    --------
    >>> skew([1.0, 2.0, 3.0]) @ [0.0, 0.0, 1.0]        # r × e_z
    array([ 2., -1.,  0.])
    """
    r = np.asarray(r, dtype=float)
    if r.shape == (3,):
        x, y, z = r
        return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    z = np.zeros_like(r[..., 0])
    return np.stack(
        [
            np.stack([z, -r[..., 2], r[..., 1]], axis=-1),
            np.stack([r[..., 2], z, -r[..., 0]], axis=-1),
            np.stack([-r[..., 1], r[..., 0], z], axis=-1),
        ],
        axis=-2,
    )


def screw_transform(R: Vector, r: Vector) -> np.ndarray:
    """Screw transform ``T = [[R, 0], [skew(r) R, R]]`` of a frame at ``r`` with axes ``R``.

    Maps a screw written in the local frame (rotation/force first) to the same screw at the global
    origin ``O``. Works on stacks: ``R`` of shape ``(..., 3, 3)``, ``r`` of shape ``(..., 3)``.

    Examples
    --------
    A unit force along Z applied at ``(1, 0, 0)`` (local frame translated there) is, at O, the same
    force plus the moment ``r × f = (0, −1, 0)`` N·m:

    >>> screw_transform(np.eye(3), [1.0, 0.0, 0.0]) @ [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    array([ 0.,  0.,  1.,  0., -1.,  0.])
    """
    R = np.asarray(R, dtype=float)
    r = np.asarray(r, dtype=float)
    GR = skew(r) @ R
    if R.shape == (3, 3):
        T = np.zeros((6, 6))
        T[:3, :3] = R
        T[3:, :3] = GR
        T[3:, 3:] = R
        return T
    Z = np.zeros_like(R)
    top = np.concatenate([R, Z], axis=-1)
    bottom = np.concatenate([GR, R], axis=-1)
    return np.concatenate([top, bottom], axis=-2)


def screw_transform_inverse(R: Vector, r: Vector) -> np.ndarray:
    """Inverse of :func:`screw_transform`, ``T⁻¹ = [[Rᵀ, 0], [-Rᵀ skew(r), Rᵀ]]`` (closed form, no solve)."""
    R = np.asarray(R, dtype=float)
    Rt = np.swapaxes(R, -1, -2)
    Z = np.zeros_like(Rt)
    top = np.concatenate([Rt, Z], axis=-1)
    bottom = np.concatenate([-Rt @ skew(r), Rt], axis=-1)
    return np.concatenate([top, bottom], axis=-2)


def point_wrench(force: Vector, point: Vector, moment: Vector | None = None) -> np.ndarray:
    """Wrench at O of a force applied at ``point`` (plus an optional couple): ``[f; P × f + c]`` (eq. 27).

    Examples
    --------
    >>> point_wrench([0.0, 0.0, 1.0], [1.0, 0.0, 0.0])    # 1 N along Z at (1, 0, 0) m
    array([ 0.,  0.,  1.,  0., -1.,  0.])
    """
    f = np.asarray(force, dtype=float)
    m = cross3(np.asarray(point, dtype=float), f)
    if moment is not None:
        m = m + np.asarray(moment, dtype=float)
    return np.concatenate([f, m])


def unit_floats(v: Vector, name: str) -> tuple[float, float, float]:
    """``v`` normalised, as three Python floats (the assembly's hot path avoids tiny numpy calls)."""
    try:
        a, b, c = (float(t) for t in v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite non-zero 3-vector, got {v!r}") from None
    n = math.sqrt(a * a + b * b + c * c)
    if not math.isfinite(n) or n == 0.0:
        raise ValueError(f"{name} must be a finite non-zero 3-vector, got {[a, b, c]}")
    return a / n, b / n, c / n


def unit(v: Vector, name: str = "vector") -> np.ndarray:
    """Normalise ``v``; raise ``ValueError`` naming ``name`` if it is zero or not finite."""
    return np.array(unit_floats(np.asarray(v, dtype=float).reshape(3), name))


def frame_from_x(x: Vector, y_hint: Vector | None = None) -> np.ndarray:
    """Right-handed rotation ``R = [x y z]`` with first axis along ``x``.

    ``y`` is ``y_hint`` projected orthogonal to ``x``; without a hint it is ``e_Z × x`` (horizontal,
    so a sloping bar gets a horizontal local y), or ``e_Y`` projected when ``x ∥ e_Z``.
    """
    (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = frame_axes(x, y_hint)
    return np.array([[x0, y0, z0], [x1, y1, z1], [x2, y2, z2]])


def frame_axes(x: Vector, y_hint: Vector | None = None) -> tuple:
    """The unit axes ``(x, y, z)`` of :func:`frame_from_x` as three 3-tuples of floats (no arrays:
    the assembly's hot path)."""
    x0, x1, x2 = unit_floats(x, "bar axis")
    if y_hint is None:
        y0, y1, y2 = -x1, x0, 0.0                 # e_Z × x
        if math.sqrt(y0 * y0 + y1 * y1) < 1e-12:
            y0, y1, y2 = -x1 * x0, 1.0 - x1 * x1, -x1 * x2
    else:
        h0, h1, h2 = (float(t) for t in y_hint)
        d = h0 * x0 + h1 * x1 + h2 * x2
        y0, y1, y2 = h0 - d * x0, h1 - d * x1, h2 - d * x2
        if math.sqrt(y0 * y0 + y1 * y1 + y2 * y2) < 1e-12 * math.sqrt(h0 * h0 + h1 * h1 + h2 * h2):
            raise ValueError(f"local y axis {[h0, h1, h2]} is parallel to the bar axis {[x0, x1, x2]}")
    n = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    y0, y1, y2 = y0 / n, y1 / n, y2 / n
    z0, z1, z2 = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0
    return (x0, x1, x2), (y0, y1, y2), (z0, z1, z2)
