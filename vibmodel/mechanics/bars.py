r"""Bars: materials, cross-sections and the cantilever stiffness/flexibility of Appendix A (eqs. 6–9).

A bar's local frame has its origin at the bar's loaded (body-side) end ``start``, ``x`` along the
bar towards ``end``; the cantilever is clamped at ``x = +L``. ``L`` is the distance between the ends
unless ``stiffness_length`` overrides it (the paper's *published reading*).

Everything here works on the *symmetric* forms: the bar compliance ``c = h η`` maps ``η F = [m; f]``
to ``Δ = [θ; δ]``; in global coordinates ``C = T c Tᵀ`` (because ``T⁻¹ = η Tᵀ η``), the congruent
form of eq. (9) ``K⁻¹ = T h T⁻¹``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from .screws import Vector, frame_axes, frame_from_x, screw_transform


@dataclass(frozen=True)
class Material:
    """Isotropic elastic material.

    Attributes
    ----------
    E : float
        Young's modulus, Pa.
    G : float
        Shear modulus, Pa (isotropic: ``G = E / (2 (1 + ν))``).
    name : str
        Label used in platform files.
    density : float
        Mass density ρ, kg/m³; 0 (the default): massless bars, the paper's idealisation.
    """

    E: float
    G: float
    name: str = "material"
    density: float = 0.0

    @classmethod
    def from_poisson(cls, E: float, nu: float, name: str = "material") -> Material:
        """Material with ``G = E / (2 (1 + ν))``."""
        return cls(E=E, G=E / (2.0 * (1.0 + nu)), name=name)


def circle_properties(d: Any) -> tuple[Any, Any, Any, Any]:
    """``(A, Ix, Iy, Iz)`` of a solid circle of diameter ``d`` (m): ``πd²/4``, ``πd⁴/32``, ``πd⁴/64``, ``πd⁴/64``
    (m², m⁴). Plain products, so a float or a symbolic (CasADi) scalar passes through (the parametric FMU)."""
    return np.pi * d**2 / 4, np.pi * d**4 / 32, np.pi * d**4 / 64, np.pi * d**4 / 64


def tube_properties(d_out: Any, d_in: Any) -> tuple[Any, Any, Any, Any]:
    """``(A, Ix, Iy, Iz)`` of a circular tube (diameters in m): ``A = π(D²−d²)/4``, ``I = π(D⁴−d⁴)/64``,
    ``Ix = 2I`` (m², m⁴); floats or symbolic scalars, as :func:`circle_properties`."""
    i = np.pi * (d_out**4 - d_in**4) / 64
    return np.pi * (d_out**2 - d_in**2) / 4, 2 * i, i, i


@dataclass(frozen=True)
class Section:
    """Cross-section properties of a bar.

    Attributes
    ----------
    A : float
        Area, m².
    Ix : float
        Torsion constant, m⁴.
    Iy, Iz : float
        Second moments about the local y and z axes, m⁴.
    y : tuple or None
        Hint for the local y axis (projected orthogonal to the bar); ``None``: ``e_Z × x``.
    shape : tuple
        How the section was given, for round-trips: ``("circle", d)``, ``("tube", D, d)``,
        ``("rectangle", b, h)`` or ``("explicit",)``.
    """

    A: float
    Ix: float
    Iy: float
    Iz: float
    y: tuple | None = None
    shape: tuple = ("explicit",)

    @classmethod
    def circle(cls, d: float) -> Section:
        """Solid circle of diameter ``d``: ``A = πd²/4``, ``Iy = Iz = πd⁴/64``, ``Ix = πd⁴/32``."""
        return cls(*circle_properties(d), shape=("circle", float(d)))

    @classmethod
    def tube(cls, d_out: float, d_in: float) -> Section:
        """Circular tube: ``A = π(D²−d²)/4``, ``I = π(D⁴−d⁴)/64``, ``Ix = 2I``."""
        return cls(*tube_properties(d_out, d_in), shape=("tube", float(d_out), float(d_in)))

    @classmethod
    def rectangle(cls, b: float, h: float, y: Vector | None = None) -> Section:
        """Rectangle, ``b`` along local y and ``h`` along local z.

        ``Iz = h b³/12``, ``Iy = b h³/12``; torsion constant by the Saint-Venant/Roark
        approximation ``Ix = a c³ (1/3 − 0.21 (c/a)(1 − c⁴/(12 a⁴)))``, ``a = max(b, h)``, ``c = min``.
        """
        a, c = max(b, h), min(b, h)
        ix = a * c**3 * (1.0 / 3.0 - 0.21 * (c / a) * (1.0 - c**4 / (12.0 * a**4)))
        return cls(b * h, ix, b * h**3 / 12, h * b**3 / 12, y=None if y is None else tuple(map(float, y)),
                   shape=("rectangle", float(b), float(h)))


#: where the eight compliance coefficients of :func:`compliance_coefficients` stand in the local
#: compliance (eq. 7), and their signs: torsion, two bendings, axial, two deflections, two couplings
COMPLIANCE_ENTRIES = ((0, 0), (1, 1), (2, 2), (3, 3), (4, 4), (5, 5), (1, 5), (2, 4))
COMPLIANCE_SIGNS = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0)
_SIGNS = np.array(COMPLIANCE_SIGNS)
_FLAT_IJ = np.array([6 * i + j for i, j in COMPLIANCE_ENTRIES])
_FLAT_JI = np.array([6 * j + i for i, j in COMPLIANCE_ENTRIES])


def compliance_coefficients(E: Any, G: Any, A: Any, Ix: Any, Iy: Any, Iz: Any, L: Any) -> tuple[Any, ...]:
    r"""The eight distinct entries of a bar's local compliance (eqs. 6–7), all positive.

    ``L/(G Ix)``, ``L/(E Iy)``, ``L/(E Iz)``, ``L/(E A)``, ``L³/(3 E Iz)``, ``L³/(3 E Iy)``,
    ``L²/(2 E Iy)``, ``L²/(2 E Iz)``: rad/(N·m), m/N, 1/N. Arguments are floats or broadcasting
    arrays (SI units); written with plain products and quotients, so symbolic scalars pass through.

    Examples
    --------
    >>> [round(v, 12) for v in compliance_coefficients(2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)]
    [1.0, 0.5, 0.5, 0.5, 0.166666666667, 0.166666666667, 0.25, 0.25]
    """
    EIy, EIz = E * Iy, E * Iz
    L2, L3 = L * L, L * L * L
    return (L / (G * Ix), L / EIy, L / EIz, L / (E * A), L3 / (3 * EIz), L3 / (3 * EIy), L2 / (2 * EIy),
            L2 / (2 * EIz))


def rigidities(E: Any, G: Any, A: Any, Ix: Any, Iy: Any, Iz: Any, rho: Any = 0.0) -> dict[str, Any]:
    """The coefficients that scale a bar's energy terms (the strut assembly's tags): ``EA``, ``GJ = G Ix``,
    ``EIy``, ``EIz`` (N, N·m²) and ``rhoA``, ``rhoIp = ρ (Iy + Iz)`` (kg/m, kg·m). Plain products, so floats
    or symbolic (CasADi) scalars pass through."""
    return {"EA": E * A, "GJ": G * Ix, "EIy": E * Iy, "EIz": E * Iz, "rhoA": rho * A, "rhoIp": rho * (Iy + Iz)}


def compliance_patterns() -> np.ndarray:
    """The eight 6×6 patterns ``P_k`` with ``c = Σ_k f_k P_k`` (``f_k`` of :func:`compliance_coefficients`), (8, 6, 6)."""
    P = np.zeros((len(COMPLIANCE_ENTRIES), 6, 6))
    for k, ((i, j), sign) in enumerate(zip(COMPLIANCE_ENTRIES, COMPLIANCE_SIGNS, strict=True)):
        P[k, i, j] = P[k, j, i] = sign
    return P


def local_compliance(E: ArrayLike, G: ArrayLike, A: ArrayLike, Ix: ArrayLike, Iy: ArrayLike, Iz: ArrayLike,
                     L: ArrayLike) -> np.ndarray:
    r"""Symmetric local compliance ``c = h η`` of a cantilever clamped at ``x = +L`` (eqs. 6–7).

    The closed-form inverse of the stiffness of eq. 6, so no matrix is inverted. All arguments
    broadcast (SI units); returns shape ``(..., 6, 6)`` mapping ``[mx my mz fx fy fz]`` to
    ``[θx θy θz δx δy δz]``: ``x–z`` and ``x–y`` bending couple rotation and deflection.
    """
    args = (E, G, A, Ix, Iy, Iz, L)
    scalars = [float(v) for v in args if isinstance(v, (float, int))]
    if len(scalars) == len(args):                          # one bar (the assembly path): no array overhead
        f = np.array(compliance_coefficients(*scalars))
    else:
        f = np.stack(compliance_coefficients(*np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in args))), -1)
    v = f * _SIGNS
    c = np.zeros(v.shape[:-1] + (36,))
    c[..., _FLAT_IJ] = v
    c[..., _FLAT_JI] = v
    return c.reshape(v.shape[:-1] + (6, 6))


def local_stiffness(E: ArrayLike, G: ArrayLike, A: ArrayLike, Ix: ArrayLike, Iy: ArrayLike, Iz: ArrayLike,
                    L: ArrayLike) -> np.ndarray:
    """Local stiffness ``k`` of eq. (6) (maps ``[θ; δ]`` to ``[f; m]``), as printed in the paper."""
    E, G, A, Ix, Iy, Iz, L = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (E, G, A, Ix, Iy, Iz, L)))
    k = np.zeros(E.shape + (6, 6))
    EIy, EIz = E * Iy, E * Iz
    k[..., 3, 0] = G * Ix / L                    # mx ← θx
    k[..., 0, 3] = E * A / L                     # fx ← δx
    k[..., 1, 4] = 12 * EIz / L**3               # fy ← δy
    k[..., 1, 2] = 6 * EIz / L**2                # fy ← θz
    k[..., 5, 4] = 6 * EIz / L**2                # mz ← δy
    k[..., 5, 2] = 4 * EIz / L                   # mz ← θz
    k[..., 2, 5] = 12 * EIy / L**3               # fz ← δz
    k[..., 2, 1] = -6 * EIy / L**2               # fz ← θy
    k[..., 4, 5] = -6 * EIy / L**2               # my ← δz
    k[..., 4, 1] = 4 * EIy / L                   # my ← θy
    return k


@dataclass(frozen=True, slots=True)
class Bar:
    """A massless straight bar from ``start`` (body side, loaded end) to ``end`` (base side).

    Attributes
    ----------
    start, end : tuple of 3 floats
        End points in OXYZ, m.
    material : Material or None
        ``None`` only for a rigid bar.
    section : Section or None
        ``None`` only for a rigid bar.
    stiffness_length : float or None
        Length used in the stiffness (m); ``None``: the geometric length.
    rigid : bool
        A rigid bar has zero compliance.
    """

    start: tuple
    end: tuple
    material: Material | None = None
    section: Section | None = None
    stiffness_length: float | None = None
    rigid: bool = False

    @property
    def length(self) -> float:
        """Geometric length ``|end − start|``, m."""
        return math.dist(self.end, self.start)

    @property
    def effective_length(self) -> float:
        """Length used by the stiffness, m (``stiffness_length`` or the geometric length)."""
        return self.length if self.stiffness_length is None else float(self.stiffness_length)

    def rotation(self) -> np.ndarray:
        """Local axes ``R = [x y z]`` (columns), ``x`` from ``start`` to ``end``."""
        hint = None if self.section is None else self.section.y
        return frame_from_x(np.subtract(self.end, self.start), hint)

    def frame(self) -> tuple:
        """The unit axes ``(x, y, z)`` of the bar's local frame as three 3-tuples of floats
        (:func:`~vibmodel.mechanics.screws.frame_axes` of ``end − start`` with the section's y hint);
        raises ``ValueError`` naming the bar axis when the ends coincide or are not finite."""
        s, e = self.start, self.end
        return frame_axes((e[0] - s[0], e[1] - s[1], e[2] - s[2]), None if self.section is None else self.section.y)

    def screw_columns(self) -> list:
        """The six columns of :meth:`transform` as 6-tuples of floats (its local unit screws at O):
        ``[a; r × a]`` for the rotations and ``[0; a]`` for the translations along the axes ``a`` of
        :meth:`frame` (docs/method.md §2), ``r`` the bar's start, m."""
        r0, r1, r2 = (float(v) for v in self.start)
        axes = self.frame()
        out = [(a0, a1, a2, r1 * a2 - r2 * a1, r2 * a0 - r0 * a2, r0 * a1 - r1 * a0) for a0, a1, a2 in axes]
        return out + [(0.0, 0.0, 0.0, a0, a1, a2) for a0, a1, a2 in axes]

    def transform(self) -> np.ndarray:
        """Screw transform ``T`` of the bar's local frame (origin ``start``; eq. 9)."""
        return screw_transform(self.rotation(), self.start)

    def local_compliance(self) -> np.ndarray:
        """Symmetric local compliance ``h η`` (eq. 7), zero for a rigid bar."""
        if self.rigid:
            return np.zeros((6, 6))
        return local_compliance(*self.stiffness_properties())

    def stiffness_properties(self) -> tuple[float, float, float, float, float, float, float]:
        """``(E, G, A, Ix, Iy, Iz, L)`` of an elastic bar (Pa, Pa, m², m⁴, m⁴, m⁴, m), the arguments of
        :func:`compliance_coefficients`; ``L`` is the effective (stiffness) length."""
        m, s = self.material, self.section
        if m is None or s is None:
            raise InputError("bar", "a bar without material or section has no stiffness (mark it rigid)")
        return m.E, m.G, s.A, s.Ix, s.Iy, s.Iz, self.effective_length

    def compliance(self) -> np.ndarray:
        """Symmetric global compliance ``K⁻¹ η = T (h η) Tᵀ`` at O (eq. 9)."""
        T = self.transform()
        return T @ self.local_compliance() @ T.T


def check_bar_numbers(bar: Bar, path: str) -> None:
    """Raise :class:`~vibmodel.errors.InputError` at ``path`` unless the elastic bar's section
    properties and compliance entries (eq. 7) are finite and positive (catches under/overflow)."""
    E, G, A, Ix, Iy, Iz, L = bar.stiffness_properties()
    for name, v in (("A", A), ("Ix", Ix), ("Iy", Iy), ("Iz", Iz)):
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"{path}.section", f"gives {name} = {v!r}: not a finite positive number")
    try:
        d = compliance_coefficients(E, G, A, Ix, Iy, Iz, L)
    except (ZeroDivisionError, OverflowError):
        d = (math.inf,)
    if not all(math.isfinite(v) and v > 0 and math.isfinite(1.0 / v) for v in d):
        raise InputError(path, "material, section and length give a non-finite or zero compliance "
                               f"(E·A = {E * A!r}, length = {L!r})")
