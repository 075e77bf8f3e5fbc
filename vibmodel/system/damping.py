r"""Viscous damping of the model: modal ratios ζ_k or Rayleigh ``C = α M + β K``.

Both are classical (they keep the undamped modes), so the modal coefficients ``c_k`` of
:func:`modal_damping` and the matrix of :func:`damping_matrix` describe the same damping.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..mechanics.platform import Model


@dataclass(frozen=True)
class Damping:
    """Viscous damping description.

    Attributes
    ----------
    kind : {"none", "modal", "rayleigh"}
    zeta : tuple
        Modal damping ratios (one value for all modes, or one per mode, descending order).
    alpha, beta : float
        Rayleigh coefficients: ``C = α M + β K`` (1/s and s).
    """

    kind: str = "none"
    zeta: tuple[float, ...] = ()
    alpha: float = 0.0
    beta: float = 0.0


#: what ``damping=`` accepts: ``None`` (undamped), one ζ, one ζ per mode, ``("rayleigh", α, β)``,
#: ``{"zeta": …}`` / ``{"alpha": …, "beta": …}`` or a :class:`Damping`
DampingSpec = float | Sequence[float] | np.ndarray | tuple | Mapping[str, object] | Damping | None


def parse_damping(damping: DampingSpec) -> Damping:
    """Normalise ``damping``: ``None``, a float ζ, a sequence of ζ, ``("rayleigh", α, β)``, a dict or a Damping."""
    if damping is None:
        return Damping()
    d = _as_damping(damping)
    for i, zi in enumerate(d.zeta):
        if not np.isfinite(zi) or zi < 0:
            raise InputError(f"damping.zeta[{i}]", f"must be finite and >= 0, got {zi}")
    for name in ("alpha", "beta"):
        v = getattr(d, name)
        if not np.isfinite(v) or v < 0:
            raise InputError(f"damping.{name}", f"must be finite and >= 0, got {v}")
    return d


def _as_damping(damping: DampingSpec) -> Damping:
    """The :class:`Damping` a non-None ``damping`` describes (not yet checked)."""
    if isinstance(damping, Damping):
        return damping
    if isinstance(damping, dict):
        if "alpha" in damping or "beta" in damping:
            return Damping("rayleigh", (), float(damping.get("alpha", 0.0)), float(damping.get("beta", 0.0)))
        return Damping("modal", tuple(np.atleast_1d(np.asarray(damping.get("zeta", 0.0), dtype=float))))
    if isinstance(damping, tuple) and len(damping) == 3 and damping[0] == "rayleigh":
        return Damping("rayleigh", (), float(damping[1]), float(damping[2]))
    return Damping("modal", tuple(float(v) for v in np.atleast_1d(np.asarray(damping, dtype=float))))


def damping_matrix(model: Model, damping: DampingSpec) -> np.ndarray:
    r"""Symmetric damping matrix ``C`` in the generalised coordinates: the joints' own dampers (real
    struts) plus the structural damping of ``damping``.

    Modal: ``C = M Φ diag(2 ζ_k p_k) Φᵀ M`` with mass-normalised ``Φ`` (so mode k has ratio ζ_k);
    Rayleigh: ``C = α M + β K``.
    """
    joints = 0.0 if model.struts is None else np.asarray(model.struts.damping)
    return joints + structural_damping(model, damping)


def structural_damping(model: Model, damping: DampingSpec) -> np.ndarray:
    r""":func:`damping_matrix` without the joints' own dampers: modal ``C = M Φ diag(2 ζ_k p_k) Φᵀ M`` or
    Rayleigh ``C = α M + β K``."""
    d = parse_damping(damping)
    n = model.dof
    if d.kind == "none":
        return np.zeros((n, n))
    if d.kind == "rayleigh":
        return d.alpha * model.mass + d.beta * model.stiffness
    md = model.modes()
    z = modal_ratios(d, n)
    MPhi = model.mass @ md.shapes
    C = MPhi @ np.diag(2 * z * md.eigenpulsations) @ MPhi.T
    return 0.5 * (C + C.T)


def modal_damping(damping: DampingSpec, p: np.ndarray) -> np.ndarray:
    """Modal damping coefficients ``c_k`` (1/s) of ``η̈_k + c_k η̇_k + p_k² η_k``: ``2 ζ_k p_k`` or ``α + β p_k²``.

    Parameters
    ----------
    damping : None, float, sequence, dict or Damping
        As :func:`parse_damping` accepts.
    p : ndarray (n,)
        Eigenpulsations, 1/s.
    """
    d = parse_damping(damping)
    n = p.size
    if d.kind == "none":
        return np.zeros(n)
    if d.kind == "rayleigh":
        return d.alpha + d.beta * p**2
    return 2 * modal_ratios(d, n) * p


def modal_ratios(d: Damping, n: int) -> np.ndarray:
    """The ``n`` modal ratios ζ_k of a modal :class:`Damping` (one value is shared by every mode)."""
    z = np.asarray(d.zeta, dtype=float)
    if z.size == 1:
        z = np.full(n, z[0])
    if z.size != n:
        raise InputError("damping.zeta", f"needs 1 or {n} values (one per mode), got {z.size}")
    return z
