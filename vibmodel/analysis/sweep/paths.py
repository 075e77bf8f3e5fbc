r"""Parameter paths of a sweep: which field of the platform a value sets, and setting it (pure).

A *parameter path* addresses a field of the platform-file schema (design.md, ``vibmodel/1``):

==========================================  ==============================================  ========
path                                        sets                                            unit
==========================================  ==============================================  ========
``chains[i].bars[j].section.circle``        solid circular section of diameter ``d``         m
``chains[i].bars[j].section.A|Ix|Iy|Iz``    one explicit section property                    m², m⁴
``chains[i].bars[j].stiffness_length``      the stiffness length ``L`` (published reading)   m
``materials.<name>.E`` / ``.G``             modulus of every bar whose material is ``<name>`` Pa
``body.mass``                               the shell mass ``m``                             kg
``body.inertia[k]``                         the diagonal entry ``J_kk`` (``[*]``: all three) kg·m²
``body.centre[k]``                          a coordinate of the centre of mass               m
``chains[i].rigid``                         0 or 1 (structural: solved one by one)           —
``geometry.scale``                          uniform scale of every point and length          —
==========================================  ==============================================  ========

``i``/``j`` may be ``*`` (every chain / bar). ``geometry.scale`` is not a file field: it scales the
whole platform (points, stiffness lengths, centre; inertia by ``s²`` at fixed mass), which is how the
paper's length ``l`` acts (``A_1 = (l/2, 0, 0)``, ``J ∝ m l²``). Options: ``keep_poisson`` scales ``G``
with ``E`` (and ``E`` with ``G``), i.e. ``G = E/(2(1+ν))`` with ``ν`` from the data; ``scale_inertia``
scales the inertia with the mass (fixed radii of gyration, as in the paper's ``J = m l²/32``).
"""
from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ...config import path_indices
from ...errors import InputError
from ...mechanics.bars import Bar, Material, Section
from ...mechanics.platform import Platform
from .. import batched

_BAR = re.compile(r"^chains\[(\d+|\*)\]\.bars\[(\d+|\*)\]\.(section\.(?:circle|A|Ix|Iy|Iz)|stiffness_length)$")
_RIGID = re.compile(r"^chains\[(\d+|\*)\]\.rigid$")
_MATERIAL = re.compile(r"^materials\.([^.\[\]]+)\.(E|G)$")
_INERTIA = re.compile(r"^body\.inertia\[([0-2]|\*)\]$")
_CENTRE = re.compile(r"^body\.centre\[([0-2])\]$")

KNOWN_PATHS = ("chains[i].bars[j].section.circle", "chains[i].bars[j].section.A|Ix|Iy|Iz",
               "chains[i].bars[j].stiffness_length", "materials.<name>.E", "materials.<name>.G",
               "body.mass", "body.inertia[k]", "body.centre[k]", "chains[i].rigid", "geometry.scale")



@dataclass(frozen=True)
class Target:
    """A resolved parameter path.

    Attributes
    ----------
    path : str
        The path as given.
    kind : str
        ``"circle"``, ``"A"``, ``"Ix"``, ``"Iy"``, ``"Iz"``, ``"stiffness_length"``, ``"E"``, ``"G"``,
        ``"mass"``, ``"inertia"``, ``"centre"``, ``"rigid"`` or ``"scale"``.
    bars : tuple of (int, int)
        ``(chain, bar)`` pairs addressed (bar and material paths).
    index : tuple of int
        Components (inertia, centre) or chain indices (rigid).
    factor : float
        The value applied is ``factor × swept value`` (linked parameters).
    """

    path: str
    kind: str
    bars: tuple[tuple[int, int], ...] = ()
    index: tuple[int, ...] = ()
    factor: float = 1.0

    @property
    def structural(self) -> bool:
        """Whether the path changes the structure (then configurations are solved one by one)."""
        return self.kind == "rigid"

    @property
    def positive(self) -> bool:
        """Whether values must be > 0."""
        return self.kind not in ("centre", "rigid")


def resolve(platform: Platform, path: str, factor: float = 1.0) -> Target:
    """Resolve a parameter path against ``platform``; raises :class:`InputError` naming the path."""
    if not isinstance(path, str):
        raise InputError("parameter", f"must be a string path, got {path!r}")
    if not (np.isfinite(factor) and factor != 0):
        raise InputError(path, f"factor must be finite and non-zero, got {factor}")
    p = path.strip()
    nch = len(platform.chains)
    if m := _BAR.match(p):
        chains = path_indices(m.group(1), nch, "chain", p)
        kind = m.group(3).removeprefix("section.")
        pairs: list[tuple[int, int]] = []
        for ci in chains:
            nb = len(platform.chains[ci].bars)
            for bi in path_indices(m.group(2), nb, "bar", p):
                bar = platform.chains[ci].bars[bi]
                if kind != "stiffness_length" and (bar.rigid or bar.section is None):
                    raise InputError(p, f"chains[{ci}].bars[{bi}] is a rigid bar: it has no section")
                pairs.append((ci, bi))
        return Target(p, kind, tuple(pairs), (), float(factor))
    if m := _RIGID.match(p):
        return Target(p, "rigid", (), path_indices(m.group(1), nch, "chain", p), float(factor))
    if m := _MATERIAL.match(p):
        name = m.group(1)
        mat_pairs = tuple((ci, bi) for ci, c in enumerate(platform.chains) for bi, b in enumerate(c.bars)
                      if b.material is not None and b.material.name == name)
        if not mat_pairs:
            names = sorted({b.material.name for c in platform.chains for b in c.bars if b.material is not None})
            raise InputError(p, f"no bar uses material {name!r}; materials: {names}")
        return Target(p, m.group(2), mat_pairs, (), float(factor))
    if p == "body.mass":
        return Target(p, "mass", factor=float(factor))
    if m := _INERTIA.match(p):
        return Target(p, "inertia", (), (0, 1, 2) if m.group(1) == "*" else (int(m.group(1)),), float(factor))
    if m := _CENTRE.match(p):
        return Target(p, "centre", (), (int(m.group(1)),), float(factor))
    if p == "geometry.scale":
        return Target(p, "scale", factor=float(factor))
    raise InputError(p, f"unknown parameter path; expected one of {', '.join(KNOWN_PATHS)}")


def resolve_all(platform: Platform, parameter: str | Mapping[str, float]) -> tuple[Target, ...]:
    """Targets of ``parameter``: a path, or a mapping ``{path: factor}`` of linked paths."""
    if isinstance(parameter, Mapping):
        if not parameter:
            raise InputError("parameter", "no parameter path given")
        return tuple(resolve(platform, k, float(f)) for k, f in parameter.items())
    return (resolve(platform, parameter),)


def check_values(target: Target, values: np.ndarray) -> None:
    """Raise :class:`InputError` if ``factor × values`` is not admissible for ``target``."""
    v = target.factor * np.asarray(values, dtype=float)
    bad = ~np.isfinite(v)
    if bad.any():
        raise InputError(target.path, f"values must be finite, got {v[bad][0]}")
    if target.positive and np.any(v <= 0):
        raise InputError(target.path, f"must be > 0, got {v[v <= 0][0]:g}")
    if target.kind == "rigid" and not np.all((v == 0) | (v == 1)):
        raise InputError(target.path, f"must be 0 or 1, got {v[(v != 0) & (v != 1)][0]:g}")


def as_values(values: ArrayLike, name: str = "values") -> np.ndarray:
    """``values`` as a 1-D float array; raises :class:`InputError` if empty or not finite."""
    try:
        v = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(name, f"must be numbers, got {values!r}") from None
    if v.size == 0:
        raise InputError(name, "empty range: no values to sweep")
    if not np.all(np.isfinite(v)):
        raise InputError(name, f"must be finite, got {v[~np.isfinite(v)][0]}")
    return v


# ------------------------------------------------------------------ applying values (pure)
def _elastic(b: Bar) -> tuple[Material, Section]:
    """Material and section of a bar that :func:`resolve` found elastic."""
    if b.material is None or b.section is None:  # pragma: no cover - resolve() rejects rigid bars
        raise InputError("bar", "a rigid bar has no material or section to set")
    return b.material, b.section


def _replace_bars(platform: Platform, pairs: Iterable[tuple[int, int]], fn: Callable[[Bar], Bar]) -> Platform:
    todo: dict[int, set[int]] = {}
    for ci, bi in pairs:
        todo.setdefault(ci, set()).add(bi)
    chains = list(platform.chains)
    for ci, bis in todo.items():
        c = chains[ci]
        bars = tuple(fn(b) if k in bis else b for k, b in enumerate(c.bars))
        chains[ci] = replace(c, bars=bars)
    return replace(platform, chains=tuple(chains))


def apply_value(platform: Platform, target: Target, value: float, keep_poisson: bool = False,
                scale_inertia: bool = False) -> Platform:
    """A new :class:`~vibmodel.mechanics.platform.Platform` with ``target`` set to ``factor × value``.

    Pure: frozen dataclasses are rebuilt with :func:`dataclasses.replace`, nothing is mutated.
    """
    v = float(target.factor * value)
    k = target.kind
    if k == "circle":
        return _replace_bars(platform, target.bars,
                             lambda b: replace(b, section=replace(Section.circle(v), y=_elastic(b)[1].y)))
    if k in ("A", "Ix", "Iy", "Iz"):
        explicit: dict[str, Any] = {k: v, "shape": ("explicit",)}
        return _replace_bars(platform, target.bars, lambda b: replace(b, section=replace(_elastic(b)[1], **explicit)))
    if k == "stiffness_length":
        return _replace_bars(platform, target.bars, lambda b: replace(b, stiffness_length=v))
    if k in ("E", "G"):
        other = "G" if k == "E" else "E"

        def setmod(b: Bar) -> Bar:
            m = _elastic(b)[0]
            upd: dict[str, Any] = {k: v}
            if keep_poisson:
                upd[other] = getattr(m, other) * v / getattr(m, k)
            return replace(b, material=replace(m, **upd))
        return _replace_bars(platform, target.bars, setmod)
    body = platform.body
    if k == "mass":
        J = np.asarray(body.inertia, dtype=float) * (v / body.mass if scale_inertia else 1.0)
        return replace(platform, body=replace(body, mass=v, inertia=tuple(map(tuple, J))))
    if k == "inertia":
        J = np.array(body.inertia, dtype=float)
        for i in target.index:
            J[i, i] = v
        return replace(platform, body=replace(body, inertia=tuple(map(tuple, J))))
    if k == "centre":
        c = list(body.centre)
        c[target.index[0]] = v
        return replace(platform, body=replace(body, centre=tuple(map(float, c))))
    if k == "rigid":
        chains = tuple(replace(c, rigid=bool(v)) if i in target.index else c for i, c in enumerate(platform.chains))
        return replace(platform, chains=chains)
    if k == "scale":
        def sc(p: Sequence[float]) -> tuple[float, ...]:
            return tuple(float(v * x) for x in p)

        def scale_bar(b: Bar) -> Bar:
            return replace(b, start=sc(b.start), end=sc(b.end),
                           stiffness_length=None if b.stiffness_length is None else v * b.stiffness_length)
        chains = tuple(replace(c, bars=tuple(scale_bar(b) for b in c.bars),
                               joints=tuple(replace(j, at=sc(j.at)) for j in c.joints)) for c in platform.chains)
        J = np.asarray(body.inertia, dtype=float) * v**2
        return replace(platform, chains=chains,
                       body=replace(body, centre=sc(body.centre), inertia=tuple(map(tuple, J))))
    raise InputError(target.path, f"cannot apply parameter kind {k!r}")  # pragma: no cover


def apply_values_state(state: batched.State, kernel: batched.Kernel, target: Target, values: ArrayLike,
                       keep_poisson: bool = False, scale_inertia: bool = False) -> batched.State:
    """Stacked counterpart of :func:`apply_value`: ``N`` values → a :class:`~batched.State` of size N."""
    v = target.factor * np.asarray(values, dtype=float).reshape(-1)
    n = v.size
    st = state.broadcast(max(n, state.size)) if state.size in (1, n) else state
    k = target.kind
    cols = np.array([kernel.bar_index.index(pb) for pb in target.bars], dtype=int)
    col = v[:, None]
    upd = {}
    if k == "circle":
        upd = dict(A=np.pi * col**2 / 4, Ix=np.pi * col**4 / 32, Iy=np.pi * col**4 / 64, Iz=np.pi * col**4 / 64)
    elif k in ("A", "Ix", "Iy", "Iz"):
        upd = {k: col}
    elif k == "stiffness_length":
        upd = dict(L=col)
    elif k in ("E", "G"):
        other = "G" if k == "E" else "E"
        upd = {k: col}
        if keep_poisson:
            upd[other] = getattr(st, other)[:, cols] * col / getattr(st, k)[:, cols]
    new = {}
    for name, val in upd.items():
        arr = np.array(getattr(st, name), dtype=float)
        arr[:, cols] = val
        new[name] = arr
    if k == "mass":
        new["mass"] = v.copy()
        if scale_inertia:
            new["inertia"] = st.inertia * (v / st.mass)[:, None, None]
    elif k == "inertia":
        J = np.array(st.inertia, dtype=float)
        for i in target.index:
            J[:, i, i] = v
        new["inertia"] = J
    elif k == "centre":
        c = np.array(st.centre, dtype=float)
        c[:, target.index[0]] = v
        new["centre"] = c
    elif k == "scale":
        new = dict(scale=st.scale * v, L=st.L * v[:, None], centre=st.centre * v[:, None],
                   inertia=st.inertia * (v**2)[:, None, None])
    elif k == "rigid":
        raise InputError(target.path, "structural parameter: cannot be batched")
    return replace(st, **new)


def path_unit(path: str) -> str:
    """SI unit of the values of a parameter path (``"1"`` for a pure number)."""
    if path.endswith("section.circle") or path.endswith("stiffness_length") or "centre" in path:
        return "m"
    if path.endswith(".A"):
        return "m2"
    if path.endswith((".Ix", ".Iy", ".Iz")):
        return "m4"
    if path.endswith((".E", ".G")):
        return "Pa"
    if path == "body.mass":
        return "kg"
    if "inertia" in path:
        return "kg.m2"
    return "1"



def parse_range(text: str, log: bool = False) -> np.ndarray:
    """``"START:STOP:N"`` → ``N`` values from START to STOP (linear, or geometric with ``log``)."""
    parts = str(text).split(":")
    if len(parts) != 3:
        raise InputError("--values", f"expected START:STOP:N, got {text!r}")
    try:
        a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise InputError("--values", f"expected START:STOP:N with numbers, got {text!r}") from None
    if n < 1:
        raise InputError("--values", f"empty range: N must be >= 1, got {n}")
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InputError("--values", f"START and STOP must be finite, got {text!r}")
    if log:
        if a <= 0 or b <= 0:
            raise InputError("--values", f"--log needs START, STOP > 0, got {text!r}")
        return np.geomspace(a, b, n)
    return np.linspace(a, b, n)
