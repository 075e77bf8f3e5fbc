r"""The parameter-path grammar: which fields of a platform a path names (one grammar, one set of errors).

The sweeps (:mod:`vibmodel.analysis.sweep`), the parametric FMU (:mod:`vibmodel.system.parametric`)
and the reports built on them read parameter paths through :func:`resolve_path` alone. A path names
fields of the platform-file schema (``vibmodel/1``, docs/platform-file.md):

=================================================  ==============================================  ===========
path                                               fields                                          unit
=================================================  ==============================================  ===========
``chains[i].bars[j].section.circle``               solid circular section of diameter ``d``        m
``chains[i].bars[j].section.tube``                 tube: outer and inner diameters (2 numbers)     m
``chains[i].bars[j].section.A|Ix|Iy|Iz``           one explicit section property                   m², m⁴
``chains[i].bars[j].stiffness_length``             the stiffness length ``L`` (published reading)  m
``materials.<name>.E|G|density``                   the material of every elastic bar using it      Pa, kg/m³
``chains[i].material.E|G|density``                 the material of every elastic bar of chain i    Pa, kg/m³
``chains[i].bars[j].material.E|G|density``         the material of one bar                         Pa, kg/m³
``chains[i].joints[j].stiffness``                  the joint's springs, one number on every        N·m/rad,
                                                   released freedom (``stiffness[k]``: one entry)  N/m
``chains[i].joints[j].damping``                    its dashpots, likewise (``damping[k]``)         N·m·s/rad
``body.mass``                                      the mass ``m`` of the solid                     kg
``body.inertia`` / ``body.inertia[k]``             the 3×3 central tensor / a diagonal entry       kg·m²
``body.centre`` / ``body.centre[k]``               the centre of mass / one coordinate             m
``chains[i].rigid``                                0 or 1 (structural)                             1
``geometry.scale``                                 uniform scale of every point and length         1
``damping.zeta|alpha|beta``                        modal ratio, Rayleigh coefficients              1, 1/s, s
=================================================  ==============================================  ===========

``i``, ``j`` and ``k`` may be ``*``: every chain, bar, joint or entry, linked into one parameter. A
wildcard skips what has no such field (rigid bars, clamped joints; for the FMU, whose build holds no
rigid chain's compliance, the bars of rigid chains too); naming one of them explicitly is an error. Each user varies a subset (:data:`LIMITS`): a sweep varies one
number of the platform, the parametric FMU the fields its symbolic build holds; what a user cannot vary
is refused with that user's one message, and every other error (unknown path, index out of range,
rigid bar, unused material) is this module's, the same for all users.
"""
from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

from ..errors import InputError
from ..mechanics.platform import Platform

#: the path forms, as the error message of an unknown path lists them
KNOWN = ("body.mass", "body.inertia", "body.inertia[k]", "body.centre", "body.centre[k]",
         "chains[i].bars[j].section.circle|tube|A|Ix|Iy|Iz", "chains[i].bars[j].stiffness_length",
         "chains[i].bars[j].material.E|G|density", "chains[i].material.E|G|density", "materials.<name>.E|G|density",
         "chains[i].joints[j].stiffness[k]", "chains[i].joints[j].damping[k]", "chains[i].rigid", "geometry.scale",
         "damping.zeta", "damping.alpha", "damping.beta")

_IDX = r"(\d+|\*)"
_BAR = re.compile(rf"^chains\[{_IDX}\]\.bars\[{_IDX}\]\.(?:section\.(circle|tube|A|Ix|Iy|Iz)|(stiffness_length)"
                  r"|material\.(E|G|density))$")
_CHAIN_MATERIAL = re.compile(rf"^chains\[{_IDX}\]\.material\.(E|G|density)$")
_MATERIAL = re.compile(r"^materials\.([^.\[\]]+)\.(E|G|density)$")
_JOINT = re.compile(rf"^chains\[{_IDX}\]\.joints\[{_IDX}\]\.(stiffness|damping)(?:\[{_IDX}\])?$")
_RIGID = re.compile(rf"^chains\[{_IDX}\]\.rigid$")
_INERTIA = re.compile(r"^body\.inertia(?:\[([0-2]|\*)\])?$")
_CENTRE = re.compile(r"^body\.centre(?:\[([0-2])\])?$")
_NAMED = re.compile(r"^(body\.mass|geometry\.scale|damping\.(?:zeta|alpha|beta))$")
#: fields of the file no parameter can vary: the geometry, the joints' layout, names
_FIXED = re.compile(rf"^(chains\[{_IDX}\]\.(joints(\[{_IDX}\]\.(at|axes|type|name))?|bars\[{_IDX}\]\.(from|to|rigid)"
                    r"|name)|geometry\..*|body\.name|name)$")

#: ``kind → (unit, rule, shape)``; rule ``positive`` (> 0), ``nonnegative``, ``finite`` or ``binary`` (0 or 1)
QUANTITIES: dict[str, tuple[str, str, tuple[int, ...]]] = {
    "circle": ("m", "positive", ()), "tube": ("m", "nonnegative", (2,)),
    "A": ("m2", "positive", ()), "Ix": ("m4", "positive", ()), "Iy": ("m4", "positive", ()),
    "Iz": ("m4", "positive", ()), "stiffness_length": ("m", "positive", ()),
    "E": ("Pa", "positive", ()), "G": ("Pa", "positive", ()), "density": ("kg/m3", "nonnegative", ()),
    "joint_stiffness": ("", "nonnegative", ()), "joint_damping": ("", "nonnegative", ()),
    "mass": ("kg", "positive", ()), "inertia": ("kg.m2", "positive", ()),
    "inertia_tensor": ("kg.m2", "finite", (3, 3)), "centre": ("m", "finite", ()),
    "centre_vector": ("m", "finite", (3,)), "rigid": ("1", "binary", ()), "scale": ("1", "positive", ()),
    "zeta": ("1", "nonnegative", ()), "alpha": ("1/s", "nonnegative", ()), "beta": ("s", "nonnegative", ()),
}
#: SI units of a joint freedom's spring and dashpot: rotations (``theta…``), translations (``delta…``)
_JOINT_UNITS = {("joint_stiffness", True): "N.m/rad", ("joint_stiffness", False): "N/m",
                ("joint_damping", True): "N.m.s/rad", ("joint_damping", False): "N.s/m"}

_STRUCTURAL = ("is a structural parameter (it changes the platform's geometry, joints or rigid chains): it cannot "
               "be tuned inside an FMU; re-export for each value")
_VECTOR = "sets {n} numbers: a sweep varies one number (sweep one component, e.g. body.centre[0])"
#: what each user of the grammar cannot vary, ``kind → message`` (every other path means the same to all)
LIMITS: dict[str, dict[str, str]] = {
    "sweep": {
        "tube": _VECTOR.format(n=2), "inertia_tensor": _VECTOR.format(n=9), "centre_vector": _VECTOR.format(n=3),
        **dict.fromkeys(("zeta", "alpha", "beta"), "is the damping of a parametric FMU, not a field of the "
                                                   "platform: a sweep varies the platform's fields"),
    },
    "fmu": {
        "rigid": _STRUCTURAL, "scale": _STRUCTURAL,
        "joint_damping": "cannot be tuned inside a parametric FMU (its damping is modal; joint dashpots make it "
                         "non-proportional): export one FMU per value",
    },
}


@dataclass(frozen=True)
class ParameterPath:
    """A parameter path resolved against a platform: the fields it names.

    Attributes
    ----------
    path : str
        The path as given (stripped).
    kind : str
        A key of :data:`QUANTITIES`: ``"circle"``, ``"tube"``, ``"A"``…``"Iz"``, ``"stiffness_length"``,
        ``"E"``, ``"G"``, ``"density"``, ``"joint_stiffness"``, ``"joint_damping"``, ``"mass"``,
        ``"inertia"`` (diagonal entries), ``"inertia_tensor"``, ``"centre"`` (one coordinate),
        ``"centre_vector"``, ``"rigid"``, ``"scale"``, ``"zeta"``, ``"alpha"`` or ``"beta"``.
    bars : tuple of (int, int)
        ``(chain, bar)`` of every elastic bar named (section, length and material paths).
    joints : tuple of (int, int)
        ``(chain, joint)`` of every joint named (joint paths).
    chains : tuple of int
        The chains named (``rigid``).
    index : tuple of int
        Components: diagonal entries of the inertia, a centre coordinate, a joint freedom (``()``:
        the whole field, for a joint one number on every freedom).
    unit : str
        SI unit of the values (FMI unit syntax, ``"1"`` for a pure number).
    """

    path: str
    kind: str
    bars: tuple[tuple[int, int], ...] = ()
    joints: tuple[tuple[int, int], ...] = ()
    chains: tuple[int, ...] = ()
    index: tuple[int, ...] = ()
    unit: str = ""

    @property
    def rule(self) -> str:
        """``"positive"``, ``"nonnegative"``, ``"finite"`` or ``"binary"``: the admissible values."""
        return QUANTITIES[self.kind][1]

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of one value: ``()`` a number, ``(2,)``, ``(3,)`` or ``(3, 3)``."""
        return QUANTITIES[self.kind][2]


def path_indices(token: str, n: int, what: str, path: str) -> tuple[int, ...]:
    """The indices an index token selects among ``n`` items: ``*`` all of them, else the one given;
    an index beyond them is an :class:`~vibmodel.errors.InputError` at ``path``."""
    if token == "*":
        return tuple(range(n))
    i = int(token)
    if i >= n:
        raise InputError(path, f"{what} index {i} out of range ({n} {what}s)")
    return (i,)


def _text(path: object) -> str:
    if not isinstance(path, str) or not path.strip():
        raise InputError("parameter", f"a parameter must be a non-empty path string, got {path!r}")
    return path.strip()


def _is_elastic(platform: Platform, ci: int, bi: int, use: str | None) -> bool:
    """Whether a bar has stiffness fields; for the FMU (whose build holds no rigid chain's compliance)
    the bars of a rigid chain count as rigid."""
    chain = platform.chains[ci]
    bar = chain.bars[bi]
    return not ((chain.rigid and use == "fmu") or bar.rigid or bar.material is None or bar.section is None)


def _elastic(platform: Platform, path: str, pairs: list[tuple[int, int]], wildcard: bool,
             use: str | None) -> tuple[tuple[int, int], ...]:
    """The elastic bars of ``pairs``: a wildcard skips the others, naming one of them is an error."""
    for ci, bi in pairs:
        if not (wildcard or _is_elastic(platform, ci, bi, use)):
            raise InputError(path, f"chains[{ci}].bars[{bi}] is rigid (or in a rigid chain): it has no stiffness "
                                   "to tune")
    kept = tuple((ci, bi) for ci, bi in pairs if _is_elastic(platform, ci, bi, use))
    if not kept:
        raise InputError(path, "addresses no elastic bar")
    return kept


def _bars(platform: Platform, path: str, m: re.Match, use: str | None) -> ParameterPath:
    chain_tok, bar_tok, section, length, modulus = m.groups()
    pairs = [(ci, bi) for ci in path_indices(chain_tok, len(platform.chains), "chain", path)
             for bi in path_indices(bar_tok, len(platform.chains[ci].bars), "bar", path)]
    kind = section or length or modulus
    bars = _elastic(platform, path, pairs, "*" in (chain_tok, bar_tok), use)
    return ParameterPath(path, kind, bars=bars, unit=QUANTITIES[kind][0])


def _chain_material(platform: Platform, path: str, m: re.Match, use: str | None) -> ParameterPath:
    chain_tok, kind = m.groups()
    pairs = [(ci, bi) for ci in path_indices(chain_tok, len(platform.chains), "chain", path)
             for bi in range(len(platform.chains[ci].bars))]
    return ParameterPath(path, kind, bars=_elastic(platform, path, pairs, True, use), unit=QUANTITIES[kind][0])


def _material(platform: Platform, path: str, m: re.Match, use: str | None) -> ParameterPath:
    name, kind = m.groups()
    pairs = tuple((ci, bi) for ci, c in enumerate(platform.chains) for bi, b in enumerate(c.bars)
                  if b.material is not None and b.material.name == name and _is_elastic(platform, ci, bi, use))
    if not pairs:
        names = sorted({b.material.name for c in platform.chains for b in c.bars if b.material is not None})
        raise InputError(path, f"no elastic bar uses material {name!r}; materials: {names}")
    return ParameterPath(path, kind, bars=pairs, unit=QUANTITIES[kind][0])


def _joint_entries(platform: Platform, path: str, ci: int, ji: int, field: str, entry: str | None) -> list[bool]:
    """Whether each freedom a joint path names is a rotation; refuses a joint whose field is a matrix."""
    joint = platform.chains[ci].joints[ji]
    labels = joint.coordinate_labels()
    n = len(labels)
    if any(isinstance(v, (tuple, list)) for v in getattr(joint, field)):
        raise InputError(path, f"chains[{ci}].joints[{ji}].{field} is a {n}×{n} matrix: a parameter sets one "
                               f"number per freedom (give the joint {n} numbers)")
    ks = range(n) if entry in (None, "*") else path_indices(str(entry), n, "freedom", path)
    return [labels[k].startswith("theta") for k in ks]


def _joints(platform: Platform, path: str, m: re.Match, use: str | None) -> ParameterPath:
    chain_tok, joint_tok, field, entry = m.groups()
    pairs = [(ci, ji) for ci in path_indices(chain_tok, len(platform.chains), "chain", path)
             for ji in path_indices(joint_tok, len(platform.chains[ci].joints), "joint", path)]
    for ci, ji in pairs:
        if joint_tok != "*" and chain_tok != "*" and not platform.chains[ci].joints[ji].coordinate_labels():
            raise InputError(path, f"chains[{ci}].joints[{ji}] is clamped: it has no freedom to hold")
    pairs = [(ci, ji) for ci, ji in pairs if platform.chains[ci].joints[ji].coordinate_labels()]
    if not pairs:
        raise InputError(path, "addresses no joint with a released freedom")
    kind = f"joint_{field}"
    rotations = {r for ci, ji in pairs for r in _joint_entries(platform, path, ci, ji, field, entry)}
    unit = ", ".join(_JOINT_UNITS[(kind, r)] for r in sorted(rotations, reverse=True))
    index = () if entry in (None, "*") else (int(entry),)
    return ParameterPath(path, kind, joints=tuple(pairs), index=index, unit=unit)


def _rigid(platform: Platform, path: str, m: re.Match, use: str | None) -> ParameterPath:
    return ParameterPath(path, "rigid", chains=path_indices(m.group(1), len(platform.chains), "chain", path), unit="1")


def _inertia(platform: Platform, path: str, m: re.Match, use: str | None) -> ParameterPath:
    if m.group(1) is None:
        return ParameterPath(path, "inertia_tensor", unit="kg.m2")
    return ParameterPath(path, "inertia", index=(0, 1, 2) if m.group(1) == "*" else (int(m.group(1)),), unit="kg.m2")


def _centre(platform: Platform, path: str, m: re.Match, use: str | None) -> ParameterPath:
    if m.group(1) is None:
        return ParameterPath(path, "centre_vector", unit="m")
    return ParameterPath(path, "centre", index=(int(m.group(1)),), unit="m")


def _named(platform: Platform, path: str, m: re.Match, use: str | None) -> ParameterPath:
    kind = path.rsplit(".", 1)[1]
    return ParameterPath(path, kind, unit=QUANTITIES[kind][0])


def _fixed(platform: Platform, path: str, m: re.Match, use: str | None) -> ParameterPath:
    raise InputError(path, "is a structural field (the geometry, the joints' layout or a name): no parameter can "
                           "vary it; change it in the platform file")


_RULES: tuple[tuple[re.Pattern, Callable[[Platform, str, re.Match, str | None], ParameterPath]], ...] = (
    (_BAR, _bars), (_CHAIN_MATERIAL, _chain_material), (_MATERIAL, _material), (_JOINT, _joints),
    (_RIGID, _rigid), (_INERTIA, _inertia), (_CENTRE, _centre), (_NAMED, _named), (_FIXED, _fixed),
)


def resolve_path(platform: Platform, path: str, use: str | None = None) -> ParameterPath:
    """The fields of ``platform`` that ``path`` names.

    Parameters
    ----------
    platform : Platform
    path : str
        A parameter path (module documentation).
    use : {"sweep", "fmu"}, optional
        Refuse, with that user's message, a path the user cannot vary (:data:`LIMITS`).

    Returns
    -------
    ParameterPath

    Raises
    ------
    InputError
        At the path: unknown or structural path, index out of range, a rigid bar, clamped joint or
        matrix-valued joint field named, a material no elastic bar uses, or a kind ``use`` cannot vary.

    Examples
    --------
    >>> import vibmodel
    >>> from vibmodel.system.paths import resolve_path
    >>> p = resolve_path(vibmodel.paper_platform(0.2), "chains[1].bars[*].section.circle")
    >>> p.kind, p.bars, p.unit
    ('circle', ((1, 0), (1, 1)), 'm')
    """
    p = _text(path)
    for pattern, build in _RULES:
        if m := pattern.match(p):
            address = build(platform, p, m, use)
            break
    else:
        raise InputError(p, f"unknown parameter path; expected one of {', '.join(KNOWN)}")
    if use is not None and address.kind in LIMITS[use]:
        raise InputError(p, LIMITS[use][address.kind])
    return address


def path_unit(path: str, platform: Platform | None = None) -> str:
    """SI unit (FMI syntax) of the values of a parameter path, ``"1"`` for a pure number; a joint
    path's unit needs the ``platform`` (rotation or translation), without it ``"N.m/rad, N/m"``-style
    pairs are given."""
    if platform is not None:
        return resolve_path(platform, path).unit
    p = _text(path)
    if m := _JOINT.match(p):
        return ", ".join(_JOINT_UNITS[(f"joint_{m.group(3)}", r)] for r in (True, False))
    kind = _kind_of(p)
    return QUANTITIES[kind][0] if kind else "1"


def _kind_of(path: str) -> str | None:
    """The kind of a path from its text alone (no platform: the unit of a stored sweep)."""
    for pattern in (_BAR, _CHAIN_MATERIAL, _MATERIAL):
        if m := pattern.match(path):
            return next(g for g in reversed(m.groups()) if g is not None)
    if m := _INERTIA.match(path):
        return "inertia" if m.group(1) else "inertia_tensor"
    if m := _CENTRE.match(path):
        return "centre" if m.group(1) else "centre_vector"
    if _RIGID.match(path):
        return "rigid"
    return path.rsplit(".", 1)[1] if _NAMED.match(path) else None
