r"""Everything taken from the paper (Stan et al., Symmetry 14 (2022) 770): its one home.

* the platform (Section 6, Appendix B) in its two readings, the cases (i)–(iv) and the published
  eigenpulsations;
* the point loads ``F1 F2 F3`` at ``A1 A2 A3`` (eq. 27), the loads of eq. 29 and the seven load cases
  (Section 6.9), the attachment points used as outputs and as actuator sites;
* the parameter studies of Figures 7–10 (Sections 6.5–6.8).

Generic code (mechanics, system, analysis, controllers, fmu) takes explicit objects built here.

Three chains ``A_i B_i C_i`` 120° apart about Z: spherical joint at ``A_i`` (on the solid), prismatic
joint at ``B_i`` sliding along ``B_i C_i``, ``C_i`` clamped to the base.

* ``reading="consistent"`` (default): bar stiffnesses use the geometric lengths (``2l`` and ``l``).
* ``reading="published"``: the stiffness lengths are swapped (``A_iB_i`` uses ``l``, ``B_iC_i`` uses
  ``2l``), which reproduces the paper's printed eigenpulsations.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, cast

import numpy as np

from ..analysis.sweep import DEFAULT_CHUNK, Sweep, sweep
from ..errors import InputError
from ..mechanics.bars import Bar, Material, Section, check_bar_numbers
from ..mechanics.body import Body
from ..mechanics.chains import Chain
from ..mechanics.joints import Joint
from ..mechanics.platform import Platform
from ..mechanics.screws import Vector, frame_from_x
from ..system import InputLoad, Loads, PointLoad, PointOutput, Sinusoid, finite_number

if TYPE_CHECKING:
    from matplotlib.figure import Figure as MplFigure

READINGS = ("consistent", "published")
SIN30, COS30 = 0.5, np.sqrt(3.0) / 2.0


def _rotz(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def paper_points(l: float) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Points ``(A_i, B_i, C_i)`` for i = 1, 2, 3 (m), Appendix B: ``A1 = (l/2, 0, 0)``,
    ``B1 = A1 + 2l (sin30°, 0, −cos30°)``, ``C1 = B1 + l (−sin30°, 0, −cos30°)``, the others rotated
    by +120° and −120° (i.e. +240°) about Z."""
    A1 = np.array([l / 2, 0.0, 0.0])
    B1 = A1 + 2 * l * np.array([SIN30, 0.0, -COS30])
    C1 = B1 + l * np.array([-SIN30, 0.0, -COS30])
    out = []
    for i in range(3):
        R = _rotz(2 * np.pi * i / 3)
        out.append((R @ A1, R @ B1, R @ C1))
    return out


def paper_inertia(m: float, l: float) -> tuple:
    """Thin equilateral plate of edge ``a = l√3/2``: ``JX = JY = m l²/32``, ``JZ = m l²/16`` (kg·m²)."""
    return (m * l**2 / 32, m * l**2 / 32, m * l**2 / 16)


def _t(v: Vector) -> tuple[float, ...]:
    return tuple(float(x) for x in v)


def _per_chain(value: float | Sequence[float], name: str) -> tuple[float, ...]:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.shape not in ((1,), (3,)):
        raise InputError(name, f"needs 1 value or one per chain (3), got {arr.tolist()}")
    return tuple(float(v) for v in np.broadcast_to(arr, (3,)))


def _check_case(reading: str, rigid_chain: int | None, l: float, m: float) -> None:
    if reading not in READINGS:
        raise InputError("reading", f"must be one of {list(READINGS)}, got {reading!r}")
    if rigid_chain is not None and rigid_chain not in (1, 2, 3):
        raise InputError("rigid_chain", f"must be 1, 2, 3 or None, got {rigid_chain!r}")
    for label, v in (("l", l), ("m", m)):
        if not np.isfinite(v) or v <= 0:
            raise InputError(label, f"must be > 0, got {v}")
        if not 1e-100 <= v <= 1e100:      # squares of lengths and products with the mass stay finite
            raise InputError(label, f"must be within 1e-100 … 1e100 (SI), got {v}")


def _paper_chain(i: int, points: Sequence[Vector], mat: Material, d: float, published_l: float | None,
                 rigid: bool) -> Chain:
    """Chain ``A_iB_iC_i`` (0-based ``i``): a spherical joint at A, a prismatic one at B along BC, two bars
    of diameter ``d`` (m); with ``published_l`` the published stiffness lengths ``l`` and ``2l`` (m)."""
    A, B, C = (np.array([float(v) for v in P]) for P in points)
    try:
        sec = Section.circle(d)
    except OverflowError:
        raise InputError(f"d[{i}]", f"is too large, got {d}") from None
    RA = frame_from_x(B - A)
    bars = (
        Bar(_t(A), _t(B), mat, sec, stiffness_length=published_l),
        Bar(_t(B), _t(C), mat, sec, stiffness_length=None if published_l is None else 2 * published_l),
    )
    joints = (
        Joint("spherical", _t(A), tuple(_t(a) for a in RA.T), name=f"A{i + 1}"),
        Joint("prismatic", _t(B), (_t((C - B) / np.linalg.norm(C - B)),), name=f"B{i + 1}"),
    )
    for j, bar in enumerate(bars):
        check_bar_numbers(bar, f"chains[{i}].bars[{j}]")
    return Chain(f"A{i + 1}B{i + 1}C{i + 1}", bars, joints, rigid=rigid)


def paper_platform(l: float = 0.2, d: float | Sequence[float] = (0.01, 0.01, 0.01), rigid_chain: int | None = None,
                   reading: str = "consistent", m: float = 10.0, E: float | Sequence[float] = 2.1e11,
                   G: float | Sequence[float] = 8e10) -> Platform:
    """The paper's platform.

    Parameters
    ----------
    l : float
        Characteristic length, m (``A1 = (l/2, 0, 0)``; ``|A_iB_i| = 2l``, ``|B_iC_i| = l``).
    d : float or 3 floats
        Bar diameters of chains 1, 2, 3, m (both bars of a chain share it).
    rigid_chain : int or None
        1-based index of the rigid chain (1 is ``A1B1C1``), or ``None`` (all elastic).
    reading : {"consistent", "published"}
        Which reading of the paper (see the module docstring).
    m : float
        Shell mass, kg.
    E, G : float or 3 floats
        Young's and shear moduli per chain, Pa.

    Examples
    --------
    >>> p = paper_platform(0.2, d=(0.03, 0.01, 0.02), rigid_chain=1, reading="published")
    >>> p.name, [c.rigid for c in p.chains]
    ('paper l=0.2 d=(0.03, 0.01, 0.02) chain 1 rigid', [True, False, False])
    >>> [round(float(w), 2) for w in p.model().modes().eigenpulsations]      # case (iv)(b), 1/s
    [80.87, 48.64, 14.69, 10.85]

    (the paper prints 80.86, 48.64, 14.69, 10.86: agreement to its last printed digit).
    """
    _check_case(reading, rigid_chain, l, m)
    ds, Es, Gs = _per_chain(d, "d"), _per_chain(E, "E"), _per_chain(G, "G")
    for label, vals in (("d", ds), ("E", Es), ("G", Gs)):
        for i, v in enumerate(vals):
            if not np.isfinite(v) or v <= 0:
                raise InputError(f"{label}[{i}]", f"must be > 0, got {v}")
    same = len(set(Es)) == 1 and len(set(Gs)) == 1
    chains = []
    for i, points in enumerate(paper_points(l)):
        mat = Material(Es[i], Gs[i], name="steel" if same else f"steel{i + 1}")
        chains.append(_paper_chain(i, points, mat, ds[i], l if reading == "published" else None, rigid_chain == i + 1))
    body = Body.from_principal(m, paper_inertia(m, l))
    ds_txt = ", ".join(f"{v:g}" for v in ds)
    situ = "all elastic" if rigid_chain is None else f"chain {rigid_chain} rigid"
    return Platform(body, tuple(chains), name=f"paper l={l:g} d=({ds_txt}) {situ}", reading=reading)


#: the paper's Section 6 cases: characteristic length l (m) and bar diameters of chains 1–3 (m)
PAPER_CASES = {
    "i": dict(l=0.2, d=(0.01, 0.01, 0.01)),
    "ii": dict(l=0.5, d=(0.01, 0.01, 0.01)),
    "iii": dict(l=0.2, d=(0.03, 0.01, 0.01)),
    "iv": dict(l=0.2, d=(0.03, 0.01, 0.02)),
}

#: the paper's published eigenpulsations (1/s, descending): (a) all chains elastic, (b) chain 1 rigid
PUBLISHED = {
    "i": dict(**PAPER_CASES["i"], a=(30.27, 25.36, 25.36, 10.51, 8.87, 8.87), b=(25.83, 13.49, 12.54, 8.96)),
    "ii": dict(**PAPER_CASES["ii"], a=(7.66, 6.42, 6.42, 2.66, 2.24, 2.24), b=(6.53, 3.41, 3.17, 2.27)),
    "iii": dict(**PAPER_CASES["iii"], a=(189.55, 177.01, 25.83, 13.42, 12.49, 8.94), b=(25.83, 13.49, 12.54, 8.96)),
    "iv": dict(**PAPER_CASES["iv"], a=(194.39, 184.60, 80.14, 45.66, 14.66, 10.82), b=(80.86, 48.64, 14.69, 10.86)),
}


# ------------------------------------------------------------------ attachment points, point loads
#: eq. 27: ``F1`` along X at A1, ``F2`` along Y at A2, ``F3`` along Z at A3
PAPER_LOAD_DIRECTIONS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def point_loads_at(points: Iterable[Vector]) -> tuple[PointLoad, ...]:
    """The loads ``F1, F2, F3`` of eq. 27 at three points of the solid (m), along X, Y and Z."""
    return tuple(PointLoad(f"F{i + 1}", tuple(float(v) for v in P), PAPER_LOAD_DIRECTIONS[i])
                 for i, P in enumerate(points))


def paper_point_loads(l: float) -> tuple[PointLoad, ...]:
    """The paper's three point loads (eq. 27) at ``A1, A2, A3`` of the platform of length ``l`` (m).

    Examples
    --------
    >>> [(f.name, f.direction) for f in paper_point_loads(0.2)]
    [('F1', (1.0, 0.0, 0.0)), ('F2', (0.0, 1.0, 0.0)), ('F3', (0.0, 0.0, 1.0))]
    """
    return point_loads_at(A for A, _, _ in paper_points(l))


def platform_load_points(platform: Platform) -> list[tuple[float, ...]]:
    """The body points (m) of the first three chains, where the paper's loads act on any platform."""
    if len(platform.chains) < 3:
        raise InputError("--inputs", f"paper-points needs at least 3 chains, the platform has {len(platform.chains)}")
    return [c.bars[0].start for c in platform.chains[:3]]


def platform_point_loads(platform: Platform) -> tuple[PointLoad, ...]:
    """The paper's point loads carried over to any platform with ≥ 3 chains (eq. 27): ``F1`` along X at
    chain 1's body point, ``F2`` along Y at chain 2's, ``F3`` along Z at chain 3's (the paper's own
    platform gives :func:`paper_point_loads`)."""
    return point_loads_at(platform_load_points(platform))


def output_points_at(points: Iterable[Vector]) -> tuple[PointOutput, ...]:
    """``PointOutput`` ``A1, A2, …`` at the given points of the solid (m): its motion in metres there."""
    return tuple(PointOutput(f"A{i + 1}", tuple(float(v) for v in A)) for i, A in enumerate(points))


def paper_output_points(l: float) -> tuple[PointOutput, ...]:
    """``PointOutput`` at the attachment points ``A1 A2 A3`` (m): the platform's motion in metres."""
    return output_points_at(A for A, _, _ in paper_points(l))


ActuatorSite = tuple[str, tuple[float, ...], tuple[float, ...]]


def actuator_points_at(points: Iterable[Vector]) -> tuple[ActuatorSite, ...]:
    """Six point-force sites ``(name, point m, unit direction)``: at each point ``A_i`` one vertical (Z)
    and one tangential (horizontal, ⟂ OA_i) force — together they span every wrench."""
    out: list[ActuatorSite] = []
    for i, A in enumerate(points):
        t = np.cross([0.0, 0.0, 1.0], A)
        out.append((f"P{i + 1}Z", _t(A), (0.0, 0.0, 1.0)))
        out.append((f"P{i + 1}T", _t(A), _t(t / np.linalg.norm(t))))
    return tuple(out)


def paper_actuator_points(l: float) -> tuple[ActuatorSite, ...]:
    """:func:`actuator_points_at` the attachment points ``A1 A2 A3`` of the paper's platform."""
    return actuator_points_at(A for A, _, _ in paper_points(l))


# ------------------------------------------------------------------------- loads (eq. 29), cases
#: eq. 29 default data: amplitudes (N) and pulsations (1/s)
PAPER_F0 = (1.0, 2.0, 3.0)
PAPER_OMEGA = (20 * np.pi, 30 * np.pi, 40 * np.pi, 50 * np.pi)

#: geometry of the seven load cases: (l in m, (d1, d2, d3) in m, ω1..ω4 in 1/s).
#: Cases 1–4 are the paper's Section 6 cases (i)–(iv); 6 is case (i) with ω1 = … = ω4 = 20π; 7 is
#: l = 0.5, d = (0.03, 0.01, 0.02) (Section 6.9). Case 5 is not spelt out: we take
#: l = 0.2, d = (0.03, 0.02, 0.02), a diameter family of the paper's parameter studies (Sections 6.5–6.8).
@dataclass(frozen=True)
class LoadCaseSpec:
    """Geometry and pulsations of one load case: ``l`` (m), ``d`` (m, chains 1–3), ``ω1 … ω4`` (1/s)."""

    l: float
    d: tuple[float, float, float]
    omega: tuple[float, ...]
    source: str


def _case_geometry(case: str) -> tuple[float, tuple[float, float, float]]:
    spec = PAPER_CASES[case]
    return cast(float, spec["l"]), cast(tuple[float, float, float], spec["d"])


PAPER_LOAD_CASES = {
    1: LoadCaseSpec(*_case_geometry("i"), PAPER_OMEGA, "Section 6 case (i)"),
    2: LoadCaseSpec(*_case_geometry("ii"), PAPER_OMEGA, "Section 6 case (ii)"),
    3: LoadCaseSpec(*_case_geometry("iii"), PAPER_OMEGA, "Section 6 case (iii)"),
    4: LoadCaseSpec(*_case_geometry("iv"), PAPER_OMEGA, "Section 6 case (iv)"),
    5: LoadCaseSpec(0.2, (0.03, 0.02, 0.02), PAPER_OMEGA,
                    "decision: d family (0.03, 0.02, 0.02) of Sections 6.6-6.8, l = 0.2"),
    6: LoadCaseSpec(*_case_geometry("i"), (20 * np.pi,) * 4, "case (i), all ω = 20π"),
    7: LoadCaseSpec(0.5, (0.03, 0.01, 0.02), PAPER_OMEGA, "l = 0.5, d = (0.03, 0.01, 0.02)"),
}


def eq29_loads(l: float, F0: Sequence[float] = PAPER_F0, omega: Sequence[float] = PAPER_OMEGA,
               name: str = "eq. 29", point_loads: Sequence[PointLoad] | None = None) -> Loads:
    r"""The paper's loads (eq. 29) as point loads ``F1, F2, F3`` at ``A1, A2, A3`` (eq. 27).

    ``F1 = F01 sin ω1 t`` (X at A1), ``F2 = F02 (1 + sin ω2 t)`` (Y at A2),
    ``F3 = F03 (1 + sin ω3 t + sin ω4 t)`` (Z at A3).

    Parameters
    ----------
    l : float
        Characteristic length of the paper's platform, m (places A1, A2, A3).
    F0 : 3 floats
        ``F01, F02, F03`` in N.
    omega : 4 floats
        ``ω1 … ω4`` in 1/s.
    point_loads : 3 PointLoad, optional
        Where F1, F2, F3 act (default ``paper_point_loads(l)``; e.g. ``platform_point_loads(platform)``).
    """
    F0 = tuple(finite_number(v, f"F0[{i}]") for i, v in enumerate(F0))
    if len(F0) != 3:
        raise InputError("F0", f"needs 3 values, got {len(F0)}")
    w = tuple(finite_number(v, f"omega[{i}]") for i, v in enumerate(omega))
    if len(w) != 4:
        raise InputError("omega", f"needs 4 values, got {len(w)}")
    ins = (
        InputLoad("F1", 0.0, (Sinusoid(F0[0], w[0]),)),
        InputLoad("F2", F0[1], (Sinusoid(F0[1], w[1]),)),
        InputLoad("F3", F0[2], (Sinusoid(F0[2], w[2]), Sinusoid(F0[2], w[3]))),
    )
    return Loads(ins, name=name, point_loads=paper_point_loads(l) if point_loads is None else tuple(point_loads))


@dataclass(frozen=True)
class PaperLoadCase:
    """One of the paper's seven forced-vibration cases (Section 6.9).

    Attributes
    ----------
    case : int
        1 … 7.
    l : float
        m.
    d : tuple
        Bar diameters of chains 1–3, m.
    loads : Loads
    source : str
        Where the geometry comes from (the paper or our documented decision).
    """

    case: int
    l: float
    d: tuple
    loads: Loads
    source: str = ""

    def platform(self, rigid_chain: int | None = None, reading: str = "consistent") -> Platform:
        """The paper's platform of this case (``rigid_chain=1`` for situation (b))."""
        return paper_platform(self.l, self.d, rigid_chain=rigid_chain, reading=reading)

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        return {"case": self.case, "l": self.l, "d": list(self.d), "source": self.source,
                "loads": self.loads.to_dict()}


def paper_case(case: int | str) -> PaperLoadCase:
    """The paper's load case ``case`` (1 … 7) with its geometry; see :data:`PAPER_LOAD_CASES`."""
    try:
        k = int(case)
    except (TypeError, ValueError):
        raise InputError("loads.case", f"must be an integer 1..7, got {case!r}") from None
    if k not in PAPER_LOAD_CASES or str(case).strip() != str(k):
        raise InputError("loads.case", f"unknown paper load case {case!r}; expected one of 1..7")
    spec = PAPER_LOAD_CASES[k]
    loads = eq29_loads(spec.l, omega=spec.omega, name=f"paper load case {k}")
    return PaperLoadCase(k, spec.l, spec.d, loads, spec.source)


def paper_loads(case: int | str) -> Loads:
    """The loads (eq. 29) of the paper's load case ``case`` (1 … 7), as point loads F1, F2, F3.

    Examples
    --------
    >>> import numpy as np
    >>> loads = paper_loads(1)
    >>> loads.input_names, [round(float(w / np.pi)) for w in loads.frequencies]      # ω in units of π/s
    (('F1', 'F2', 'F3'), [20, 30, 40, 50])
    >>> loads.evaluate([0.0]).ravel().tolist()                                        # N at t = 0
    [0.0, 2.0, 3.0]
    """
    return paper_case(case).loads


def parse_loads_spec(spec: str) -> PaperLoadCase:
    """Parse a CLI ``--loads`` value ``paper:N``."""
    if not isinstance(spec, str) or not spec.startswith("paper:"):
        raise InputError("--loads", f"expected 'paper:N' with N in 1..7, got {spec!r}")
    return paper_case(spec.split(":", 1)[1])


# -------------------------------------------------------------------- the paper's Figures 7–10
_DIAMETER_FAMILIES = (("d = (0.01, 0.01, 0.01)", (0.01, 0.01, 0.01)),
                      ("d = (0.02, 0.01, 0.01)", (0.02, 0.01, 0.01)),
                      ("d = (0.03, 0.02, 0.02)", (0.03, 0.02, 0.02)),
                      ("d = (0.03, 0.01, 0.02)", (0.03, 0.01, 0.02)))

@dataclass(frozen=True)
class FigureSpec:
    """One parameter study: title, axis label, value range (SI) and the families ``(name, data)``."""

    title: str
    label: str
    range: tuple[float, float]
    families: tuple[tuple[str, tuple[float, ...]], ...]


#: Sections 6.5–6.8: the four parameter studies (ranges, families)
FIGURES = {
    7: FigureSpec("eigenpulsations vs bar diameter d1", "d1 (m)", (0.001, 0.05),
                  (("d2 = d3 = d1", (1.0, 1.0)), ("d2 = d3 = d1/2", (0.5, 0.5)),
                   ("d2 = d3 = d1/4", (0.25, 0.25)), ("d2 = d1/5, d3 = d1/10", (0.2, 0.1)))),
    8: FigureSpec("eigenpulsations vs length l", "l (m)", (0.01, 1.0), _DIAMETER_FAMILIES),
    9: FigureSpec("eigenpulsations vs shell mass m", "m (kg)", (1.0, 100.0), _DIAMETER_FAMILIES),
    10: FigureSpec("eigenpulsations vs Young's modulus E1 (G scaled alike)", "E1 (Pa)", (1e8, 3e11),
                   (("E1 = E2 = E3", (1.0, 1.0)), ("E2 = E3 = E1/2", (0.5, 0.5)),
                    ("E2 = E3 = E1/4", (0.25, 0.25)), ("E2 = E1/2, E3 = E1/5", (0.5, 0.2)))),
}
SITUATIONS = (("a", None, "(a) all chains elastic"), ("b", 1, "(b) chain A1B1C1 rigid"))


def figure_case(figure: int, family: tuple[str, tuple[float, ...]], rigid_chain: int | None,
                reading: str) -> tuple[Platform, str | dict[str, float], dict[str, bool]]:
    """Base platform, parameter spec and options of one panel of the paper's Figure ``figure``."""
    fam = family[1]
    if figure == 7:
        base = paper_platform(0.2, (0.01, 0.01, 0.01), rigid_chain=rigid_chain, reading=reading)
        spec = {"chains[0].bars[*].section.circle": 1.0, "chains[1].bars[*].section.circle": fam[0],
                "chains[2].bars[*].section.circle": fam[1]}
        return base, spec, {}
    if figure == 8:   # at l = 1 the geometric scale factor equals l
        return paper_platform(1.0, fam, rigid_chain=rigid_chain, reading=reading), "geometry.scale", {}
    if figure == 9:
        return (paper_platform(0.2, fam, rigid_chain=rigid_chain, reading=reading), "body.mass",
                {"scale_inertia": True})
    base = chain_materials(paper_platform(0.2, (0.01, 0.01, 0.01), rigid_chain=rigid_chain, reading=reading))
    spec = {"materials.steel1.E": 1.0, "materials.steel2.E": fam[0], "materials.steel3.E": fam[1]}
    return base, spec, {"keep_poisson": True}


def chain_materials(platform: Platform) -> Platform:
    """``platform`` with the material of chain ``i`` renamed ``steel<i+1>`` (one modulus per chain)."""
    chains = tuple(replace(c, bars=tuple(replace(b, material=replace(b.material, name=f"steel{i + 1}"))
                                         for b in c.bars)) for i, c in enumerate(platform.chains))
    return replace(platform, chains=chains)


@dataclass(frozen=True)
class FigureStudy:
    """One of the paper's Figures 7–10 (all four families, situations (a) and (b), one reading).

    Attributes
    ----------
    figure : int
    reading : str
    title, label : str
    families : tuple of str
    sweeps : dict
        ``{(family, situation): Sweep}``, situation ``"a"`` or ``"b"``.
    """

    figure: int
    reading: str
    title: str
    label: str
    families: tuple
    sweeps: dict[tuple[str, str], Sweep]

    def to_dict(self) -> dict:
        """JSON-ready: metadata and every panel's :meth:`Sweep.to_dict`."""
        return {"figure": self.figure, "reading": self.reading, "title": self.title, "label": self.label,
                "source": "Stan et al., Symmetry 14 (2022) 770, Sections 6.5-6.8",
                "families": list(self.families),
                "panels": [dict(family=f, panel=s, **sw.to_dict()) for (f, s), sw in self.sweeps.items()]}

    def to_csv(self) -> str:
        """Long CSV: ``family, situation, value, p1 … p6`` (1/s, sorted descending)."""
        n = max(sw.n_modes for sw in self.sweeps.values())
        lines = [",".join(["family", "situation", "value"] + [f"p{j + 1}" for j in range(n)])]
        for (f, s), sw in self.sweeps.items():
            for x, row in zip(sw.values, sw.eigenpulsations, strict=True):
                cells = [repr(float(v)) for v in row] + [""] * (n - len(row))
                lines.append(",".join([f'"{f}"', s, repr(float(x))] + cells))
        return "\n".join(lines) + "\n"

    def plot(self, tracked: bool | None = None) -> MplFigure:
        """2 × 4 panels (situations × families), curves coloured by mode index; returns the Figure."""
        from matplotlib.figure import Figure
        fig = Figure(figsize=(16, 7.5), layout="constrained")
        axes = fig.subplots(2, len(self.families), sharex=True)
        for j, fam in enumerate(self.families):
            for i, (s, _, title) in enumerate(SITUATIONS):
                ax = axes[i, j]
                self.sweeps[(fam, s)].plot(ax=ax, tracked=tracked, legend=(j == 0))
                ax.set_title(f"{fam}\n{title}", fontsize="medium")
                if i == 0:
                    ax.set_xlabel("")
        fig.suptitle(f"Figure {self.figure}: {self.title} ({self.reading} reading)")
        return fig


def paper_figure(figure: int, reading: str = "consistent", points: int = 200, *, executor: Executor | None = None,
                 tracking: str = "sorted", chunk_size: int = DEFAULT_CHUNK) -> FigureStudy:
    """Regenerate the paper's Figure 7, 8, 9 or 10 (Sections 6.5–6.8) in one reading.

    Parameters
    ----------
    figure : {7, 8, 9, 10}
        7: diameter ``d1`` 0.001–0.05 m (four diameter families); 8: length ``l`` 0.01–1 m;
        9: shell mass ``m`` 1–100 kg (``J ∝ m``); 10: ``E1`` 1e8–3e11 Pa (four modulus families,
        ``G`` scaled alike, ``ν`` from the data).
    reading : {"consistent", "published"}
    points : int
        Values per curve (geometrically spaced over the range).
    """
    if figure not in FIGURES:
        raise InputError("figure", f"must be one of {sorted(FIGURES)}, got {figure!r}")
    if int(points) < 2:
        raise InputError("points", f"must be >= 2, got {points}")
    spec = FIGURES[figure]
    values = np.geomspace(spec.range[0], spec.range[1], int(points))
    sweeps = {}
    for fam in spec.families:
        for s, rc, _ in SITUATIONS:
            base, param, opts = figure_case(figure, fam, rc, reading)
            sweeps[(fam[0], s)] = sweep(base, param, values, executor=executor, tracking=tracking,
                                        chunk_size=chunk_size, label=spec.label,
                                        keep_poisson=opts.get("keep_poisson", False),
                                        scale_inertia=opts.get("scale_inertia", False))
    return FigureStudy(figure, reading, spec.title, spec.label, tuple(f[0] for f in spec.families), sweeps)
