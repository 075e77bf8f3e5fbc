r"""The paper's platform (Section 6, Appendix B; method.md §6–7) in its two readings.

Three chains ``A_i B_i C_i`` 120° apart about Z: spherical joint at ``A_i`` (on the solid), prismatic
joint at ``B_i`` sliding along ``B_i C_i``, ``C_i`` clamped to the base.

* ``reading="consistent"`` (default): bar stiffnesses use the geometric lengths (``2l`` and ``l``).
* ``reading="published"``: the stiffness lengths are swapped (``A_iB_i`` uses ``l``, ``B_iC_i`` uses
  ``2l``), which reproduces the paper's printed eigenpulsations.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..mechanics.bars import Bar, Material, Section, check_bar_numbers
from ..mechanics.body import Body
from ..mechanics.chains import Chain
from ..mechanics.joints import Joint
from ..mechanics.platform import Platform
from ..mechanics.screws import frame_from_x

READINGS = ("consistent", "published")
SIN30, COS30 = 0.5, np.sqrt(3.0) / 2.0


def _rotz(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def paper_points(l: float):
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


def _t(v) -> tuple:
    return tuple(float(x) for x in v)


def _per_chain(value, name: str) -> tuple:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.shape not in ((1,), (3,)):
        raise InputError(name, f"needs 1 value or one per chain (3), got {arr.tolist()}")
    return tuple(float(v) for v in np.broadcast_to(arr, (3,)))


def paper_platform(l: float = 0.2, d=(0.01, 0.01, 0.01), rigid_chain=None, reading: str = "consistent",
                   m: float = 10.0, E=2.1e11, G=8e10) -> Platform:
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
        Which reading of the paper (method.md §7).
    m : float
        Shell mass, kg.
    E, G : float or 3 floats
        Young's and shear moduli per chain, Pa.
    """
    if reading not in READINGS:
        raise InputError("reading", f"must be one of {list(READINGS)}, got {reading!r}")
    if rigid_chain is not None and rigid_chain not in (1, 2, 3):
        raise InputError("rigid_chain", f"must be 1, 2, 3 or None, got {rigid_chain!r}")
    for label, v in (("l", l), ("m", m)):
        if not np.isfinite(v) or v <= 0:
            raise InputError(label, f"must be > 0, got {v}")
    ds, Es, Gs = _per_chain(d, "d"), _per_chain(E, "E"), _per_chain(G, "G")
    for label, vals in (("d", ds), ("E", Es), ("G", Gs)):
        for i, v in enumerate(vals):
            if not np.isfinite(v) or v <= 0:
                raise InputError(f"{label}[{i}]", f"must be > 0, got {v}")
    published = reading == "published"
    chains = []
    for i, (A, B, C) in enumerate(paper_points(l)):
        A, B, C = (np.array([float(v) for v in P]) for P in (A, B, C))
        same = len(set(Es)) == 1 and len(set(Gs)) == 1
        mat = Material(Es[i], Gs[i], name="steel" if same else f"steel{i + 1}")
        try:
            sec = Section.circle(ds[i])
        except OverflowError:
            raise InputError(f"d[{i}]", f"is too large, got {ds[i]}") from None
        RA = frame_from_x(B - A)
        bars = (
            Bar(_t(A), _t(B), mat, sec, stiffness_length=l if published else None),
            Bar(_t(B), _t(C), mat, sec, stiffness_length=2 * l if published else None),
        )
        joints = (
            Joint("spherical", _t(A), tuple(_t(a) for a in RA.T), name=f"A{i + 1}"),
            Joint("prismatic", _t(B), (_t((C - B) / np.linalg.norm(C - B)),), name=f"B{i + 1}"),
        )
        for j, bar in enumerate(bars):
            check_bar_numbers(bar, f"chains[{i}].bars[{j}]")
        chains.append(Chain(f"A{i + 1}B{i + 1}C{i + 1}", bars, joints, rigid=(rigid_chain == i + 1)))
    body = Body.from_principal(m, paper_inertia(m, l))
    ds_txt = ", ".join(f"{v:g}" for v in ds)
    situ = "all elastic" if rigid_chain is None else f"chain {rigid_chain} rigid"
    return Platform(body, tuple(chains), name=f"paper l={l:g} d=({ds_txt}) {situ}", reading=reading)


#: method.md §7 — the paper's published eigenpulsations (1/s, descending)
PUBLISHED = {
    "i": dict(l=0.2, d=(0.01, 0.01, 0.01),
              a=(30.27, 25.36, 25.36, 10.51, 8.87, 8.87), b=(25.83, 13.49, 12.54, 8.96)),
    "ii": dict(l=0.5, d=(0.01, 0.01, 0.01),
               a=(7.66, 6.42, 6.42, 2.66, 2.24, 2.24), b=(6.53, 3.41, 3.17, 2.27)),
    "iii": dict(l=0.2, d=(0.03, 0.01, 0.01),
                a=(189.55, 177.01, 25.83, 13.42, 12.49, 8.94), b=(25.83, 13.49, 12.54, 8.96)),
    "iv": dict(l=0.2, d=(0.03, 0.01, 0.02),
               a=(194.39, 184.60, 80.14, 45.66, 14.66, 10.82), b=(80.86, 48.64, 14.69, 10.86)),
}
