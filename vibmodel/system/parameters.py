r"""The tunable parameters of a parametric FMU: a parameter path (:mod:`vibmodel.system.paths`, the one
grammar the sweeps share) with its start value, unit, admissible values and the model fields it sets.

A parameter sets *field keys*: ``(chain, bar, f)`` for a bar property ``f`` in ``E G A Ix Iy Iz L``,
``(chain, bar, "rho")`` a bar's density, ``("joint", chain, joint, freedom)`` a joint spring,
``("m",)`` the mass, ``("J", i, j)`` an inertia entry, ``("c", k)`` a centre coordinate and
``("zeta",)``, ``("alpha",)``, ``("beta",)`` the damping; linked fields (``*``) share one parameter,
so they must share one start value.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..mechanics.bars import Bar
from ..mechanics.platform import Platform
from .damping import parse_damping
from .paths import ParameterPath, resolve_path


@dataclass(frozen=True)
class ParameterInfo:
    """One tunable parameter of a parametric model (mirrors ``fmu.Parameter``; vibmodel.system
    does not import fmu).

    Attributes
    ----------
    name : str
        The path, e.g. ``"body.mass"``; the FMI variable's name root.
    shape : tuple of int
        ``()`` scalar, ``(2,)``, ``(3,)`` or ``(3, 3)``.
    start : tuple of float
        The platform's values, row-major.
    unit : str
        FMI unit name (``"kg"``, ``"kg.m2"``, ``"m"``, ``"m2"``, ``"m4"``, ``"Pa"``, ``"1"``, ``"1/s"``, ``"s"``).
    description : str
    rule : str
        ``"positive"``, ``"nonnegative"`` or ``"finite"`` (each scalar is always also finite).
    """

    name: str
    shape: tuple[int, ...]
    start: tuple[float, ...]
    unit: str
    description: str
    rule: str = "positive"

    @property
    def size(self) -> int:
        """Number of scalars."""
        return int(np.prod(self.shape)) if self.shape else 1


@dataclass(frozen=True)
class TunableParameter:
    """A resolved parameter: its metadata and the model fields it sets.

    Attributes
    ----------
    info : ParameterInfo
    kind : str
        How its value becomes field values: ``"scalar"`` (every key gets it), ``"circle"``, ``"tube"``
        (a diameter, or two, give A, Ix, Iy, Iz), ``"mass"``, ``"inertia"``, ``"centre"`` (one key per
        entry, row-major) or ``"damping"``.
    targets : tuple
        The field keys (module documentation).
    """

    info: ParameterInfo
    kind: str
    targets: tuple = ()


def _same(values: Sequence[float], path: str, what: str) -> float:
    """The one value of linked fields; refuse linking fields whose values differ."""
    v0 = float(values[0])
    if any(float(v) != v0 for v in values):
        raise InputError(path, f"links {what} with different values {sorted(set(map(float, values)))}: "
                               "a linked parameter needs one start value")
    return v0


def _info(a: ParameterPath, starts: tuple[float, ...], description: str) -> ParameterInfo:
    return ParameterInfo(a.path, a.shape, starts, a.unit, description, rule=a.rule)


def _bars(platform: Platform, a: ParameterPath) -> list[Bar]:
    return [platform.chains[ci].bars[bi] for ci, bi in a.bars]


def _bar_keys(a: ParameterPath, fields: Sequence[str]) -> tuple:
    return tuple((ci, bi, f) for ci, bi in a.bars for f in fields)


def _modulus(platform: Platform, a: ParameterPath) -> TunableParameter:
    start = _same([getattr(b.material, a.kind) for b in _bars(platform, a)], a.path, f"moduli {a.kind}")
    what = "Young" if a.kind == "E" else "shear"
    return TunableParameter(_info(a, (start,), f"{what} modulus {a.kind}"), "scalar", _bar_keys(a, (a.kind,)))


def _length(platform: Platform, a: ParameterPath) -> TunableParameter:
    start = _same([b.effective_length for b in _bars(platform, a)], a.path, "stiffness lengths")
    return TunableParameter(_info(a, (start,), "stiffness length L of the bar(s)"), "scalar", _bar_keys(a, ("L",)))


def _section_property(platform: Platform, a: ParameterPath) -> TunableParameter:
    start = _same([getattr(b.section, a.kind) for b in _bars(platform, a)], a.path, f"section properties {a.kind}")
    return TunableParameter(_info(a, (start,), f"section property {a.kind}"), "scalar", _bar_keys(a, (a.kind,)))


def _round_section(platform: Platform, a: ParameterPath) -> TunableParameter:
    """A circle's diameter or a tube's two: every bar named must have that section (its start value)."""
    shapes = [b.section.shape for b in _bars(platform, a) if b.section is not None]
    for (ci, bi), s in zip(a.bars, shapes, strict=True):
        if s[0] != a.kind:
            raise InputError(a.path, f"chains[{ci}].bars[{bi}] has a {s[0]} section, not a {a.kind}: "
                                     "tune its own section fields")
    if a.kind == "circle":
        starts: tuple[float, ...] = (_same([s[1] for s in shapes], a.path, "diameters"),)
        info = _info(a, starts, "diameter of the solid circular section(s)")
    else:
        starts = (_same([s[1] for s in shapes], a.path, "outer diameters"),
                  _same([s[2] for s in shapes], a.path, "inner diameters"))
        info = _info(a, starts, "outer and inner diameters of the tube section(s)")
    return TunableParameter(info, a.kind, _bar_keys(a, ("A", "Ix", "Iy", "Iz")))


def _mass(platform: Platform, a: ParameterPath) -> TunableParameter:
    return TunableParameter(_info(a, (float(platform.body.mass),), "mass of the solid"), "mass", (("m",),))


def _inertia_tensor(platform: Platform, a: ParameterPath) -> TunableParameter:
    J = [[float(v) for v in row] for row in platform.body.inertia]
    info = _info(a, tuple(v for row in J for v in row), "central inertia tensor of the solid (axes of OXYZ)")
    return TunableParameter(info, "inertia", tuple(("J", i, j) for i in range(3) for j in range(3)))


def _inertia_diagonal(platform: Platform, a: ParameterPath) -> TunableParameter:
    ks = a.index
    start = _same([float(platform.body.inertia[k][k]) for k in ks], a.path, "moments of inertia")
    info = _info(a, (start,), "diagonal entr" + ("ies" if len(ks) > 1 else "y") + " of the central inertia tensor")
    return TunableParameter(info, "scalar", tuple(("J", k, k) for k in ks))


def _centre_vector(platform: Platform, a: ParameterPath) -> TunableParameter:
    info = _info(a, tuple(float(v) for v in platform.body.centre), "centre of mass of the solid in OXYZ")
    return TunableParameter(info, "centre", tuple(("c", k) for k in range(3)))


def _centre(platform: Platform, a: ParameterPath) -> TunableParameter:
    k = a.index[0]
    info = _info(a, (float(platform.body.centre[k]),), f"coordinate {'XYZ'[k]} of the centre of mass")
    return TunableParameter(info, "scalar", (("c", k),))


def _density(platform: Platform, a: ParameterPath) -> TunableParameter:
    bars = _bars(platform, a)
    start = _same([b.material.density for b in bars if b.material is not None], a.path, "densities")
    if start <= 0.0:
        raise InputError(a.path, "is 0 (massless bars, the paper's model): a parametric FMU tunes the density of "
                                 "bars that have mass; give the material a density in the platform file")
    info = ParameterInfo(a.path, a.shape, (start,), a.unit, "mass density of the bar(s)", rule="positive")
    return TunableParameter(info, "scalar", _bar_keys(a, ("rho",)))


def _joint_stiffness(platform: Platform, a: ParameterPath) -> TunableParameter:
    """A joint spring: every freedom named must be sprung in the file (a released freedom is structural)."""
    keys, starts = [], []
    for ci, ji in a.joints:
        S = platform.chains[ci].joints[ji].spring_matrix()
        for k in (a.index or range(S.shape[0])):
            if S[k, k] <= 0.0:
                raise InputError(a.path, f"chains[{ci}].joints[{ji}] freedom {k} has no spring (a released freedom, "
                                         "structural): give it a stiffness in the platform file to tune it")
            keys.append(("joint", ci, ji, k))
            starts.append(float(S[k, k]))
    start = _same(starts, a.path, "joint stiffnesses")
    info = ParameterInfo(a.path, a.shape, (start,), a.unit, "joint spring stiffness", rule="positive")
    return TunableParameter(info, "scalar", tuple(keys))


def _damping(a: ParameterPath, damping: Any) -> TunableParameter:
    d = parse_damping(damping)
    if a.kind == "zeta":
        if d.kind == "rayleigh":
            raise InputError(a.path, "the damping is Rayleigh (alpha, beta): tune damping.alpha / damping.beta")
        z = d.zeta or (0.0,)
        start = _same(list(z), a.path, "modal damping ratios") if len(z) > 1 else float(z[0])
        info = _info(a, (start,), "modal damping ratio of every mode")
    else:
        if d.kind == "modal" and any(d.zeta):
            raise InputError(a.path, "the damping is modal (zeta): tune damping.zeta")
        what = "mass-proportional" if a.kind == "alpha" else "stiffness-proportional"
        info = _info(a, (float(getattr(d, a.kind)),), f"Rayleigh {what} damping coefficient")
    return TunableParameter(info, "damping", ((a.kind,),))


_BUILDERS: dict[str, Callable[[Platform, ParameterPath], TunableParameter]] = {
    "E": _modulus, "G": _modulus, "stiffness_length": _length, "circle": _round_section, "tube": _round_section,
    "A": _section_property, "Ix": _section_property, "Iy": _section_property, "Iz": _section_property,
    "mass": _mass, "inertia_tensor": _inertia_tensor, "inertia": _inertia_diagonal,
    "centre_vector": _centre_vector, "centre": _centre, "density": _density, "joint_stiffness": _joint_stiffness,
}


def resolve_parameter(platform: Platform, path: str, damping: Any = None) -> TunableParameter:
    """Resolve one parameter path; raises :class:`InputError` naming it (unknown, structural, or a field
    the FMU cannot tune)."""
    a = resolve_path(platform, path, "fmu")
    if a.kind in ("zeta", "alpha", "beta"):
        return _damping(a, damping)
    return _BUILDERS[a.kind](platform, a)


def resolve_parameters(platform: Platform, paths: Sequence[str], damping: Any = None) -> tuple[TunableParameter, ...]:
    """Resolve every path; refuse duplicates and two parameters that set the same field."""
    params = tuple(resolve_parameter(platform, p, damping) for p in paths)
    owner: dict = {}
    for prm in params:
        for key in prm.targets:
            if key in owner:
                raise InputError(prm.info.name, f"sets a field that {owner[key]} also sets")
            owner[key] = prm.info.name
    return params                       # (a circle and an A of one bar overlap through the keys A, Ix, Iy, Iz)
