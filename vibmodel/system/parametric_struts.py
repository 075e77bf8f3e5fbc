r"""The parametric build of a platform with real struts: bar mass, joint springs (:mod:`vibmodel.mechanics.struts`).

The strut assembly's energy is a sum of terms, each a constant matrix times one coefficient of the
platform's fields: a beam's strain columns scale with ``√(EA)``, ``√(G Ix)``, ``√(E Iz)``, ``√(E Iy)``, its
inertia with ``ρA`` and ``ρ(Iy + Iz)``, a joint spring's column with ``√k`` (the tags of
:class:`~vibmodel.mechanics.struts.EnergyTerm`). Which coordinates carry mass does not depend on the
values (a sum of semi-definite terms with positive weights has the null space of their intersection),
so the kept coordinates ``x = B q`` and the massless directions ``Z`` are fixed at export, and

* the mass is ``M(p) = Bᵀ ηM(p) B + Σ r_k(p) M_k`` (``r_k = c_k(p)/c_k``, the coefficient's ratio to its
  nominal value, ``M_k`` the nominal part);
* the condensed stiffness is ``K = G_b Π G_bᵀ`` with ``G = [G_b; G_z] = G₀ diag(√r)`` the strain factor in
  the kept and massless rows and ``Π`` the projector onto the null space of ``G_z`` (the massless
  directions take the state of least strain energy). With ``N`` an orthonormal basis of the null
  space of the nominal ``G_z₀``, the null space of ``G_z`` is ``diag(1/√r) N``, so

  ``K = (G_b₀ N) (Nᵀ diag(1/r) N)⁻¹ (G_b₀ N)ᵀ = F Fᵀ``,  ``F = G_b₀ N L⁻ᵀ``,  ``L Lᵀ = Nᵀ diag(1/r) N``:

  a compliance sum and its Cholesky factor, as eq. 12 of the massless chains. Columns that touch no
  massless direction give ``F`` columns ``G_b₀ √r`` directly; the others are split into independent
  groups (the columns that share massless directions: in practice one per chain), each with its own
  small Cholesky factor. At the nominal values ``r = 1`` and ``L = I``.

The coefficients must stay positive (a zero density or spring would change which coordinates carry
mass, or release a freedom): the parameters' rule is ``positive``.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError
from ..mechanics.bars import rigidities
from ..mechanics.platform import STRUT_BAND, Model, Platform
from ..mechanics.strut_condensation import null_basis, strain_groups
from ..mechanics.struts import compact, damped_joints, has_bar_mass, platform_pulsation_max, strut_structure
from .symbolic import cholesky, forward, sparse_constant


def strut_matrices(ca: Any, model: Model, vals: dict, checks: list, labels: list,
                   body_mass: Any) -> tuple[Any, Any, Any]:
    """``(M, F, B_b)`` (SX; ``K = F Fᵀ``, ``B_b`` the base-motion inertia ``Pᵀ M R``, n × 6) of a strut model
    in its own coordinates, from the field values ``vals`` (floats or SX, keyed as
    :mod:`vibmodel.system.parameters` keys them); ``body_mass`` the body's ``ηM`` at O (6×6 SX). Appends
    the Cholesky pivots (each must be > 0) to ``checks``."""
    platform = model.platform
    dampers = damped_joints(platform.chains)
    if dampers:
        raise InputError(f"{dampers[0]}.damping", "the parametric model has modal damping only (FMU parameters, "
                         "calibration, live report); the joint's dashpots make the damping non-proportional: "
                         "export a plain FMU, or replace them by a damping ratio")
    structure = strut_structure(platform, *_discretisation(platform, model))
    kept, free = structure.kept, structure.free
    n = kept.shape[1]
    Bb = ca.mtimes(sparse_constant(ca, kept[:6].T), body_mass)      # the body moves rigidly with Δ_b at O
    M = ca.mtimes(Bb, sparse_constant(ca, kept[:6]))
    M0 = np.zeros((n, n))
    R0 = np.zeros((n, 6))
    cols_b, cols_z, ratios = [], [], []
    for term in structure.terms:
        cols, A = compact(term)
        Ab, Az = A @ kept[cols], A @ free[cols]
        if term.kind == "M" and term.tags:
            for key, nominal, part in term.tags:
                Mk, Rk = Ab.T @ part @ Ab, Ab.T @ part @ term.rigid
                r = _ratio(key, nominal, platform, vals)
                if r is None:
                    M0 += Mk
                    R0 += Rk
                else:
                    M = M + r * sparse_constant(ca, 0.5 * (Mk + Mk.T))
                    Bb = Bb + r * sparse_constant(ca, Rk)
        elif term.kind == "K":
            cols_b.append(Ab.T @ term.factor)
            cols_z.append(Az.T @ term.factor)
            ratios += [_ratio(key, nominal, platform, vals) for key, nominal in term.tags]
    M = M + sparse_constant(ca, 0.5 * (M0 + M0.T))
    Bb = Bb + sparse_constant(ca, R0)
    Gb = np.hstack(cols_b) if cols_b else np.zeros((n, 0))
    Gz = np.hstack(cols_z) if cols_z else np.zeros((free.shape[1], 0))
    return M, _stiffness_factor(ca, Gb, Gz, ratios, checks, labels), Bb


def _discretisation(platform: Platform, model: Model) -> tuple[float | None, int | None, bool]:
    """``(omega_max, order, massless)`` with which :func:`~vibmodel.mechanics.platform.strut_model` built
    ``model``: the same bubbles per bar, hence the same coordinates."""
    if not has_bar_mass(platform.chains):
        return None, None, True
    if platform.strut_order is not None:
        return None, platform.strut_order, False
    assert model.quasi_static is not None and model.quasi_static.struts is not None
    return STRUT_BAND * platform_pulsation_max(model.quasi_static.struts), None, False


def _ratio(key: tuple | None, nominal: float, platform: Platform, vals: dict) -> Any:
    """``c(p)/c_nominal`` of a tagged coefficient as SX, or None when no tunable field enters it."""
    if key is None:
        return None
    if key[0] == "joint":
        v = vals.get(key)
        return None if v is None else v / nominal
    _, ci, bi, what = key
    bar = platform.chains[ci].bars[bi]
    assert bar.material is not None
    nominal_fields = (*bar.stiffness_properties()[:6], bar.material.density)
    x = [vals.get((ci, bi, f), v) for f, v in zip(("E", "G", "A", "Ix", "Iy", "Iz", "rho"), nominal_fields, strict=True)]
    value = rigidities(*x)[what]
    return None if isinstance(value, (float, int)) else value / nominal    # floats: no tunable field enters it


def _stiffness_factor(ca: Any, Gb: np.ndarray, Gz: np.ndarray, ratios: list, checks: list, labels: list) -> Any:
    """``F`` (SX, n × r) of the condensed stiffness (module docstring)."""
    pure, groups = strain_groups(Gz, np.sqrt((Gb**2).sum(axis=0) + (Gz**2).sum(axis=0)))
    blocks = []
    scaled = [j for j in pure if ratios[j] is not None]
    fixed = [j for j in pure if ratios[j] is None]
    if fixed:
        blocks.append(sparse_constant(ca, Gb[:, fixed]))
    if scaled:
        blocks.append(ca.mtimes(sparse_constant(ca, Gb[:, scaled]), ca.diag(ca.vertcat(*[ca.sqrt(ratios[j]) for j in scaled]))))
    for g in groups:
        N = null_basis(Gz[:, g])
        if N.shape[1] == 0:
            continue
        W = Gb[:, g] @ N
        if all(ratios[j] is None for j in g):
            blocks.append(sparse_constant(ca, W))
            continue
        inv_r = ca.vertcat(*[1.0 if ratios[j] is None else 1.0 / ratios[j] for j in g])
        Y = ca.mtimes(ca.mtimes(sparse_constant(ca, N.T), ca.diag(inv_r)), sparse_constant(ca, N))
        L, pivots = cholesky(ca, 0.5 * (Y + Y.T), N.shape[1])
        blocks.append(forward(ca, L, sparse_constant(ca, W.T), N.shape[1]).T)     # W L⁻ᵀ
        checks += pivots
        labels += ["the joint springs and bars of a chain give no positive definite compliance"] * len(pivots)
    n = Gb.shape[0]
    return ca.horzcat(*blocks) if blocks else ca.SX(n, 0)
