r"""A bar with mass: the Euler–Bernoulli beam as one hierarchical p-element.

A bar of density ρ is a continuum beam: axial and bending inertia ``ρA``, torsional inertia
``ρ Ip`` with ``Ip = Iy + Iz``; no rotary inertia of bending and no shear deformation
(Euler–Bernoulli). Along ``ξ ∈ [−1, 1]`` (``s = L (1 + ξ)/2``) each of its four fields — axial
``u``, torsion ``φ``, deflections ``v`` (local y) and ``w`` (local z) — is the exact static
interpolation of its end values (linear for ``u`` and ``φ``, cubic Hermite for ``v`` and ``w``) plus
``n`` internal *bubble* functions that vanish at both ends:

* ``u``, ``φ``: ``a_j(ξ) = ∫₋₁^ξ P_j`` (``j = 1 … n``), so ``a_j′ = P_j``;
* ``v``, ``w``: ``b_j(ξ) = ∫₋₁^ξ ∫₋₁^η P_j`` (``j = 2 … n+1``), so ``b_j″ = P_j`` (and ``b_j′`` vanishes
  at the ends too);

``P_j`` the Legendre polynomials. The strains (``u′``, ``φ′``, ``v″``, ``w″``) are then Legendre series
whose coefficients are the element's coordinates, so the stiffness is diagonal in the bubbles
(orthogonal, perfectly conditioned) and the end-value part is exactly the cantilever stiffness of
eqs. (6)–(9) (the bubbles are energy-orthogonal to it): a bar with mass has the same static
stiffness as the massless one. The mass matrices are integrated exactly by Gauss–Legendre
quadrature. The error falls faster than any power of ``1/n`` (p-convergence), so a few bubbles per
wavelength give eigenvalues to 1e-10.

Local coordinates of an element, in order: the start node's ``[θx θy θz δx δy δz]`` (local axes, at
the start point), the end node's, then ``n`` bubbles each of ``u``, ``φ``, ``v``, ``w`` (each bubble
scaled to a unit mean square on ``[−1, 1]``, so that its mass is of the order of the bar's).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre

#: local index of each node quantity in a node's 6 coordinates
_TX, _TY, _TZ, _DX, _DY, _DZ = range(6)


@dataclass(frozen=True)
class BeamElement:
    """Local matrices of one p-element (SI units).

    Attributes
    ----------
    stiffness : ndarray (12 + 4n, 12 + 4n)
        Strain-energy matrix in the local coordinates (N/m, N, N·m/rad …).
    mass : ndarray (12 + 4n, 12 + 4n)
        Kinetic-energy matrix (kg, kg·m, kg·m²).
    factor : ndarray (12 + 4n, 6 + 4n)
        ``stiffness = factor @ factor.T``: each column a strain mode scaled by the square root of its
        energy weight (exact, from the Legendre orthogonality).
    bubbles : int
        ``n``, the number of bubble functions per field.
    inertia : tuple of two ndarray
        ``mass`` split by the density that carries it: ``(ρA part, ρIp part)`` (axial and bending
        fields, torsion field), so that a parametric build scales each by its own coefficient.
    """

    stiffness: np.ndarray
    mass: np.ndarray
    factor: np.ndarray
    bubbles: int
    inertia: tuple[np.ndarray, np.ndarray] = (np.zeros((0, 0)), np.zeros((0, 0)))


def _bubbles_first(x: np.ndarray, n: int) -> np.ndarray:
    """``a_j(x) = (P_{j+1} − P_{j−1})/(2j + 1)`` for ``j = 1 … n`` at the points ``x``, shape ``(len(x), n)``."""
    P = legendre.legvander(x, n + 1)
    j = np.arange(1, n + 1)
    return (P[:, j + 1] - P[:, j - 1]) / (2 * j + 1)


def _bubbles_second(x: np.ndarray, n: int) -> np.ndarray:
    """``b_j(x) = ∫∫P_j`` for ``j = 2 … n + 1``: ``[(P_{j+2} − P_j)/(2j+3) − (P_j − P_{j−2})/(2j−1)]/(2j+1)``."""
    P = legendre.legvander(x, n + 3)
    j = np.arange(2, n + 2)
    return ((P[:, j + 2] - P[:, j]) / (2 * j + 3) - (P[:, j] - P[:, j - 2]) / (2 * j - 1)) / (2 * j + 1)


def _hermite(x: np.ndarray) -> np.ndarray:
    """Cubic Hermite functions on ``[−1, 1]``: value at −1, slope at −1, value at +1, slope at +1
    (slopes per unit ``ξ``), shape ``(len(x), 4)``."""
    return np.stack([(2 - 3 * x + x**3) / 4, (1 - x - x**2 + x**3) / 4,
                     (2 + 3 * x - x**3) / 4, (-1 - x + x**2 + x**3) / 4], axis=-1)


def _field_indices(n: int) -> dict[str, list[int]]:
    """Local coordinate indices of each field's shape functions (end values then bubbles)."""
    base = 12
    bub = {f: list(range(base + k * n, base + (k + 1) * n)) for k, f in enumerate("upvw")}
    return {
        "u": [_DX, 6 + _DX] + bub["u"],
        "p": [_TX, 6 + _TX] + bub["p"],
        "v": [_DY, _TZ, 6 + _DY, 6 + _TZ] + bub["v"],
        "w": [_DZ, _TY, 6 + _DZ, 6 + _TY] + bub["w"],
    }


def beam_element(E: float, G: float, A: float, Ix: float, Iy: float, Iz: float, rho: float, L: float,
                 bubbles: int) -> BeamElement:
    r"""The p-element of a bar of length ``L`` (m) with ``bubbles`` internal functions per field.

    ``E``, ``G`` (Pa), ``A`` (m²), ``Ix`` torsion constant, ``Iy``, ``Iz`` second moments about the local
    y and z axes (m⁴), ``ρ`` (kg/m³). Strain energy ``½∫(EA u′² + G Ix φ′² + E Iz v″² + E Iy w″²) ds``,
    kinetic energy ``½∫(ρA (u̇² + v̇² + ẇ²) + ρ(Iy + Iz) φ̇²) ds``; slopes ``v′ = θz``, ``w′ = −θy``.
    """
    n = int(bubbles)
    size = 12 + 4 * n
    idx = _field_indices(n)
    x, wq = legendre.leggauss(n + 5)                  # exact for the mass integrands (degree ≤ 2n + 6)
    jac = L / 2.0
    lin = np.stack([(1 - x) / 2, (1 + x) / 2], axis=-1)
    her = _hermite(x) * np.array([1.0, jac, 1.0, jac])  # slopes per unit s
    shapes = {"u": np.hstack([lin, _bubbles_first(x, n)]), "p": np.hstack([lin, _bubbles_first(x, n)]),
              "v": np.hstack([her, _bubbles_second(x, n)])}
    shapes["w"] = shapes["v"] * np.concatenate([[1.0, -1.0, 1.0, -1.0], np.ones(n)])   # w′ = −θy
    # each bubble scaled to unit mean square on [−1, 1]: the higher ones would otherwise carry masses
    # down to ~1e-6 of the nodes' and spoil the pencil's conditioning (the model is the same)
    unit = {f: np.concatenate([np.ones(N.shape[1] - n), 1.0 / np.sqrt(0.5 * (N[:, N.shape[1] - n:] ** 2).T @ wq)])
            for f, N in shapes.items()}
    density = {"u": rho * A, "p": rho * (Iy + Iz), "v": rho * A, "w": rho * A}
    parts = {"A": np.zeros((size, size)), "p": np.zeros((size, size))}
    for f, N in shapes.items():
        ii = idx[f]
        Nu = N * unit[f][None, :]
        parts["p" if f == "p" else "A"][np.ix_(ii, ii)] += density[f] * jac * (Nu.T * wq) @ Nu
    mass = parts["A"] + parts["p"]
    factor = _strain_factor(E * A, G * Ix, E * Iz, E * Iy, L, n, idx, size)
    for f in shapes:
        factor[idx[f]] *= unit[f][:, None]
    stiffness = factor @ factor.T
    sym = lambda X: 0.5 * (X + X.T)  # noqa: E731
    return BeamElement(sym(stiffness), sym(mass), factor, n, (sym(parts["A"]), sym(parts["p"])))


def factor_fields(n: int) -> list[str]:
    """The rigidity that scales each column of :attr:`BeamElement.factor` (``n`` bubbles): ``EA``
    (axial), ``GJ`` (torsion, ``G Ix``), ``EIz`` (bending in local y), ``EIy`` (bending in local z);
    each column is ``√(rigidity)`` times a function of the length alone."""
    return ["EA"] * (1 + n) + ["GJ"] * (1 + n) + ["EIz"] * (2 + n) + ["EIy"] * (2 + n)


def _strain_factor(EA: float, GJ: float, EIz: float, EIy: float, L: float, n: int, idx: dict, size: int) -> np.ndarray:
    r"""Columns ``g`` with ``k = Σ g gᵀ``: the Legendre coefficients of each strain, weighted.

    Axial (torsion alike): ``u′ = (u_b − u_a)/L + (2/L) Σ c_j P_j``, energy
    ``EA/L (u_b − u_a)² + Σ 4 EA c_j² / (L (2j+1))`` (twice the strain energy). Bending: ``d²v/dξ² = α + β ξ + Σ d_j P_j`` with
    ``α = (L/4)(θ_b − θ_a)``, ``β = (3/2)(v_a − v_b) + (3L/4)(θ_a + θ_b)``, energy
    ``(16 EI / L³)(α² + β²/3 + Σ d_j²/(2j+1))`` (twice the strain energy, as for the axial part).
    """
    cols = []
    for stiff, f in ((EA, "u"), (GJ, "p")):
        a, b, *bub = idx[f]
        g = np.zeros(size)
        g[a], g[b] = -1.0, 1.0
        cols.append(g * math.sqrt(stiff / L))
        for j, k in enumerate(bub, start=1):
            g = np.zeros(size)
            g[k] = math.sqrt(4.0 * stiff / (L * (2 * j + 1)))
            cols.append(g)
    for stiff, f, s in ((EIz, "v", 1.0), (EIy, "w", -1.0)):
        va, ta, vb, tb, *bub = idx[f]
        w = math.sqrt(16.0 * stiff / L**3)
        g = np.zeros(size)
        g[ta], g[tb] = -s * L / 4, s * L / 4
        cols.append(g * w)
        g = np.zeros(size)
        g[va], g[vb], g[ta], g[tb] = 1.5, -1.5, s * 0.75 * L, s * 0.75 * L
        cols.append(g * w / math.sqrt(3.0))
        for j, k in enumerate(bub, start=2):
            g = np.zeros(size)
            g[k] = w / math.sqrt(2 * j + 1)
            cols.append(g)
    return np.array(cols).T


def bubbles_for(E: float, G: float, A: float, Ix: float, Iy: float, Iz: float, rho: float, L: float,
                omega_max: float) -> int:
    r"""Bubbles per field that resolve every wave of the bar up to the pulsation ``ω_max`` (1/s).

    The largest of the phase angles ``κL`` of the axial (``κ = ω √(ρ/E)``), torsional
    (``κ = ω √(ρ Ip / (G Ix))``) and bending (``κ = (ω² ρA / (E I))^{1/4}``) waves at ``ω_max`` sets
    ``n = ⌈κL⌉ + 3`` (4 … 60): the measured p-convergence of single bars (docs/model.md) puts every
    eigenvalue with ``κL`` within the range to better than 1e-9 relative.
    """
    Ip = Iy + Iz
    kl = max(omega_max * math.sqrt(rho / E), omega_max * math.sqrt(rho * Ip / (G * Ix)),
             (omega_max**2 * rho * A / (E * min(Iy, Iz))) ** 0.25) * L
    return int(min(60, max(4, math.ceil(kl) + 3)))
