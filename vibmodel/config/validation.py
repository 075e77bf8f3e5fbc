"""The one validator of a parsed platform file (schema ``vibmodel/1``, docs/file-format.md): a
document (nested dicts and lists) in, a :class:`~vibmodel.mechanics.platform.Platform` out, or an
:class:`~vibmodel.errors.InputError` naming the path of the first bad field."""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InputError, quote
from ..mechanics.bars import Bar, Material, Section, check_bar_numbers
from ..mechanics.body import Body
from ..mechanics.chains import Chain, signal_name
from ..mechanics.platform import Platform
from . import fields as limits
from .fields import bounded, key_path, listed, no_unknown, number, require, shared_point, string, table, vector
from .joint_fields import joint

SCHEMA = "vibmodel/1"
#: bars connect end to end when their points agree to this fraction of the bar's scale
CONNECT_RTOL = 1e-9
TOP_FIELDS = frozenset({"schema", "name", "reading", "strut_order", "body", "materials", "chains"})
CHAIN_FIELDS = frozenset({"name", "rigid", "joints", "bars"})
BAR_FIELDS = frozenset({"from", "to", "material", "section", "stiffness_length"})
READINGS = ("consistent", "published", "custom")
#: the admissible polynomial orders of the beam p-elements of bars with mass
STRUT_ORDERS = (2, 64)


def from_dict(doc: Any) -> Platform:
    """Validate a parsed platform file and build the :class:`~vibmodel.mechanics.platform.Platform`;
    an :class:`~vibmodel.errors.InputError` names the first invalid field by its path."""
    if not isinstance(doc, dict):
        raise InputError("", "a platform file must be a TOML table")
    schema = require(doc, "schema", "")
    if schema != SCHEMA:
        raise InputError("schema", f"must be {quote(SCHEMA)}, got {quote(schema)}")
    no_unknown(doc, TOP_FIELDS, "")
    name = string(doc.get("name", "platform"), "name")
    reading = doc.get("reading", "custom")
    if reading not in READINGS:
        raise InputError("reading", f"must be 'consistent', 'published' or 'custom', got {quote(reading)}")
    order = strut_order(doc["strut_order"]) if "strut_order" in doc else None
    body_ = body(table(require(doc, "body", ""), "body"))
    materials_ = materials(doc.get("materials", {}), "materials")
    chains_d = require(doc, "chains", "")
    if not isinstance(chains_d, list) or not chains_d:
        raise InputError("chains", "must list at least one chain")
    listed(chains_d, "chains", limits.MAX_CHAINS, "chains")
    sections: dict[str, Section] = {}
    chains_ = tuple(chain(c, f"chains[{i}]", materials_, i, sections) for i, c in enumerate(chains_d))
    check_names(chains_)
    return Platform(body_, chains_, name, reading, strut_order=order)


def strut_order(v: Any) -> int:
    """The ``strut_order`` field: an integer within :data:`STRUT_ORDERS`."""
    if isinstance(v, bool) or not isinstance(v, int) or not STRUT_ORDERS[0] <= v <= STRUT_ORDERS[1]:
        raise InputError("strut_order", "must be an integer 2 … 64 (the polynomial order of the bars with mass), "
                                        f"got {quote(v)}")
    return v


def body(d: dict, path: str = "body") -> Body:
    """The rigid body: mass (kg), inertia about its centre of mass (kg·m², principal moments or a
    3×3 matrix), centre of mass (m)."""
    no_unknown(d, {"mass", "inertia", "centre"}, path)
    m = number(require(d, "mass", path), f"{path}.mass", positive=True)
    lo, hi = limits.MASS_RANGE
    if not lo <= m <= hi:
        raise InputError(f"{path}.mass", f"must be within {lo:g} … {hi:g} kg, got {m!r}")
    J = require(d, "inertia", path)
    Jm = inertia(J, f"{path}.inertia")
    c = vector(d.get("centre", [0.0, 0.0, 0.0]), f"{path}.centre")
    # the entries of ηM = [[J + m(|c|² I − c cᵀ), m S], [−m S, m I]], checked without building it
    cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
    entries = [Jm[i][j] + m * ((cc if i == j else 0.0) - c[i] * c[j]) for i in range(3) for j in range(3)]
    if not all(map(math.isfinite, entries + [m * v for v in c])):
        raise InputError(f"{path}.centre", f"gives a non-finite mass matrix, got {quote(d.get('centre'))}")
    return Body(m, Jm, c)


def inertia(J: Any, path: str) -> tuple:
    """The inertia (rows) of 3 principal moments or a symmetric 3×3: positive definite, entries at most
    MASS_RANGE[1], the moments obeying the triangle inequality."""
    if isinstance(J, list) and len(J) == 3 and all(isinstance(r, list) for r in J):
        Jm = symmetric3(J, path)
    else:
        diag = vector(J, path)
        Jm = [[diag[i] if i == j else 0.0 for j in range(3)] for i in range(3)]
    big = max(abs(x) for row in Jm for x in row)
    if big > limits.MASS_RANGE[1]:
        raise InputError(path, f"entries must be at most {limits.MASS_RANGE[1]:g} kg·m², got {quote(J)}")
    if Jm[0][1] == Jm[0][2] == Jm[1][2] == 0.0:        # principal axes given: the moments themselves
        ev = sorted((Jm[0][0], Jm[1][1], Jm[2][2]))
    else:   # of J / max|J|: LAPACK's eigensolver fails to converge on entries near 1e308
        ev = [float(v) * big for v in np.linalg.eigvalsh(np.array(Jm) / big)]
    if ev[0] <= 0:
        raise InputError(path, f"must be positive definite, got {quote(J)}")
    if ev[2] > ev[0] + ev[1] + 1e-12 * ev[2]:
        raise InputError(path, f"violates the triangle inequality of principal moments, got {quote(J)}")
    return tuple(map(tuple, Jm))


def symmetric3(J: list, path: str) -> list[list[float]]:
    """The 3×3 matrix of rows ``J``, symmetric to rounding, symmetrised."""
    Jm = [list(vector(r, f"{path}[{i}]")) for i, r in enumerate(J)]
    atol = 1e-15 * max(abs(x) for row in Jm for x in row)
    if any(abs(Jm[i][j] - Jm[j][i]) > atol + 1e-12 * abs(Jm[j][i]) for i in range(3) for j in range(3)):
        raise InputError(path, f"must be symmetric, got {quote(J)}")
    return [[0.5 * (Jm[i][j] + Jm[j][i]) for j in range(3)] for i in range(3)]


def materials(d: Any, path: str) -> dict[str, Material]:
    """The named materials: ``E`` (Pa), ``G`` (Pa) or ``nu``, optional ``density`` (kg/m³)."""
    table(d, path, "a table of named materials")
    if len(d) > limits.MAX_MATERIALS:
        raise InputError(path, f"defines {len(d)} materials; at most {limits.MAX_MATERIALS} are supported")
    out = {}
    for name, m in d.items():
        p = key_path(path, name)
        if len(name) > limits.MAX_NAME_CHARS:
            raise InputError(p, f"material name must be at most {limits.MAX_NAME_CHARS} characters, got {len(name)}")
        table(m, p, "a table with E and G (or nu)")
        no_unknown(m, {"E", "G", "nu", "density"}, p)
        E = number(require(m, "E", p), f"{p}.E", positive=True)
        if "G" in m and "nu" in m:
            raise InputError(p, "give G or nu, not both")
        if "G" in m:
            G = number(m["G"], f"{p}.G", positive=True)
        elif "nu" in m:
            nu = number(m["nu"], f"{p}.nu")
            if not -1.0 < nu < 0.5:
                raise InputError(f"{p}.nu", f"must be in (-1, 0.5), got {quote(m['nu'])}")
            G = E / (2 * (1 + nu))
        else:
            raise InputError(f"{p}.G", "missing required field (or give nu)")
        rho = bounded(m["density"], f"{p}.density") if "density" in m else 0.0
        out[name] = Material(E, G, name, rho)
    return out


def section(d: Any, path: str, bar_axis: Sequence[float]) -> Section:
    """The cross-section of a bar: ``circle = d``, ``tube = [d_out, d_in]``, ``rectangle = [b, h]`` (m)
    or ``A``, ``Ix``, ``Iy``, ``Iz`` (m², m⁴); optional hint ``y`` for the local y axis."""
    table(d, path, "a table such as { circle = 0.01 }")
    y = None
    if "y" in d:
        y = vector(d["y"], f"{path}.y", nonzero=True)
        ax = np.asarray(bar_axis) / np.linalg.norm(bar_axis)
        if np.linalg.norm(np.asarray(y) - np.dot(y, ax) * ax) < 1e-12 * np.linalg.norm(y):
            raise InputError(f"{path}.y", f"is parallel to the bar axis, got {quote(list(d['y']))}")
    kinds = [k for k in ("circle", "tube", "rectangle", "A") if k in d]
    if len(kinds) != 1:
        raise InputError(path, "must give exactly one of circle, tube, rectangle or A/Ix/Iy/Iz, "
                               f"got {quote(sorted(map(str, d)))}")
    try:
        sec = section_of_kind(d, kinds[0], path, y)
    except (OverflowError, ZeroDivisionError):      # a power or quotient of the sizes leaves the doubles
        raise InputError(path, f"section size under- or overflows, got {quote(d)}") from None
    for name, v in (("A", sec.A), ("Ix", sec.Ix), ("Iy", sec.Iy), ("Iz", sec.Iz)):
        if not (math.isfinite(v) and v > 0):
            raise InputError(path, f"gives {name} = {v!r}: not a finite positive number (its sizes under- or "
                                   f"overflow), got {quote(d)}")
    return sec


def section_of_kind(d: dict, kind: str, path: str, y: tuple[float, ...] | None) -> Section:
    """The section of one ``kind`` of table ``d`` (fields checked)."""
    if kind == "circle":
        no_unknown(d, {"circle", "y"}, path)
        return Section.circle(number(d["circle"], f"{path}.circle", positive=True))
    if kind == "tube":
        do, di = number_pair(d, "tube", "[d_out, d_in]", path, second_may_be_zero=True)
        if di >= do:
            raise InputError(f"{path}.tube", f"inner diameter must be < outer diameter, got {quote(d['tube'])}")
        return Section.tube(do, di)
    if kind == "rectangle":
        b, h = number_pair(d, "rectangle", "[b, h]", path)
        return Section.rectangle(b, h, y=y)
    no_unknown(d, {"A", "Ix", "Iy", "Iz", "y"}, path)
    A, Ix, Iy, Iz = (number(require(d, k, path), f"{path}.{k}", positive=True) for k in ("A", "Ix", "Iy", "Iz"))
    return Section(A, Ix, Iy, Iz, y=y)


def number_pair(d: dict, key: str, form: str, path: str, second_may_be_zero: bool = False) -> tuple[float, float]:
    """The two numbers of a ``tube`` / ``rectangle`` entry (m): > 0 (the second >= 0 if it may be zero)."""
    no_unknown(d, {key, "y"}, path)
    v = d[key]
    if not isinstance(v, list) or len(v) != 2:
        raise InputError(f"{path}.{key}", f"must be {form}, got {quote(v)}")
    first = number(v[0], f"{path}.{key}[0]", positive=True)
    second = number(v[1], f"{path}.{key}[1]", positive=not second_may_be_zero, nonneg=second_may_be_zero)
    return first, second


def points_match(a: Sequence[float], b: Sequence[float], scale: float) -> bool:
    """Two points agree to CONNECT_RTOL of ``scale`` (m)."""
    return math.dist(a, b) <= CONNECT_RTOL * max(scale, 1e-12)


def chain(d: Any, path: str, materials_: dict, index: int, sections: dict) -> Chain:
    """The chain of table ``d``: name, rigid flag, joints and bars (body side first); ``sections``: the
    file's sections by their table's ``repr`` (several bars of one cross-section share one object)."""
    table(d, path)
    no_unknown(d, CHAIN_FIELDS, path)
    name = string(d.get("name", f"chain{index + 1}"), f"{path}.name")
    rigid = d.get("rigid", False)
    if not isinstance(rigid, bool):
        raise InputError(f"{path}.rigid", f"must be true or false, got {quote(rigid)}")
    bars_d = require(d, "bars", path)
    if not isinstance(bars_d, list) or not bars_d:
        raise InputError(f"{path}.bars", "must list at least one bar (a chain must reach the base)")
    listed(bars_d, f"{path}.bars", limits.MAX_BARS_PER_CHAIN, "bars")
    joints_d = listed(d.get("joints", []), f"{path}.joints", limits.MAX_JOINTS_PER_CHAIN, "joints")
    bars: list[Bar] = []
    for i, b in enumerate(bars_d):
        bars.append(bar(b, f"{path}.bars[{i}]", materials_, rigid, bars[-1].end if bars else None, sections))
    points = (bars[0].start,) + tuple(b.end for b in bars)
    joints = tuple(joint(j, f"{path}.joints[{i}]", points) for i, j in enumerate(joints_d))
    return Chain(name, tuple(bars), joints, rigid)


def bar(b: Any, p: str, materials_: dict, rigid: bool, previous_end: tuple | None, sections: dict) -> Bar:
    """The bar of table ``b``: ends (m), material, section, optional ``stiffness_length`` (m)."""
    table(b, p)
    no_unknown(b, BAR_FIELDS, p)
    start = vector(require(b, "from", p), f"{p}.from")
    end = vector(require(b, "to", p), f"{p}.to")
    axis = (end[0] - start[0], end[1] - start[1], end[2] - start[2])
    L = math.hypot(*axis)
    scale = max(math.hypot(*start), math.hypot(*end), L)
    if L <= 1e-12 * max(scale, 1e-300):
        raise InputError(f"{p}.to", f"coincides with 'from' (zero-length bar), got {quote(list(end))}")
    if previous_end is not None and not points_match(previous_end, start, scale):
        raise InputError(f"{p}.from", f"must equal the previous bar's 'to' {quote(list(previous_end))} "
                                      f"(bars must connect end to end towards the base), got {quote(list(start))}")
    start = start if previous_end is None else shared_point(start, (previous_end,))
    Ls = number(b["stiffness_length"], f"{p}.stiffness_length", positive=True) if "stiffness_length" in b else None
    mat = bar_material(b, p, materials_, rigid)
    if Ls is not None and mat is not None and mat.density > 0:
        raise InputError(f"{p}.stiffness_length", f"cannot be combined with a material density (material "
                                                  f"{quote(b['material'])} has density {mat.density!r} kg/m³)")
    sec = bar_section(b, p, rigid, axis, sections)
    out = Bar(start, end, mat, sec, stiffness_length=Ls)
    if not rigid:
        check_bar_numbers(out, p)
    return out


def bar_section(b: dict, p: str, rigid: bool, axis: tuple, sections: dict) -> Section | None:
    """The section of a bar (optional in a rigid chain): the one made before for an equal table."""
    d = b.get("section") if rigid else require(b, "section", p)
    key = repr(d) if isinstance(d, dict) and "y" not in d else None     # (y: checked against each bar's axis)
    if key not in sections:
        if d is None:
            return None
        sec = section(d, f"{p}.section", axis)
        if key is None:
            return sec
        sections[key] = sec
    return sections[key]


def bar_material(b: dict, p: str, materials_: dict, rigid: bool) -> Material | None:
    """The material a bar names (optional for a bar of a rigid chain)."""
    name = b.get("material") if rigid else require(b, "material", p)
    if name is not None and (not isinstance(name, str) or name not in materials_):
        raise InputError(f"{p}.material", f"unknown material {quote(name)}; defined: {quote(sorted(materials_))}")
    return None if name is None else materials_[name]


def check_names(chains: Sequence[Chain]) -> None:
    """Chain names and their signal names distinct, and each chain's coordinate names distinct."""
    seen: dict[str, int] = {}
    signals: dict[str, int] = {}
    for i, c in enumerate(chains):
        if c.name in seen:
            raise InputError(f"chains[{i}].name", f"duplicate chain name {quote(c.name)}")
        s = signal_name(c.name)
        if s in signals:
            raise InputError(f"chains[{i}].name", f"{quote(c.name)} and {quote(chains[signals[s]].name)} give the "
                                                  f"same signal name {quote(s)}; rename one")
        seen[c.name], signals[s] = i, i
    for i, c in enumerate(chains):
        labels = c.coordinate_labels()
        if len(set(labels)) != len(labels):
            raise InputError(f"chains[{i}].joints", f"joint names give duplicate coordinate names {labels}; "
                                                    "name the joints distinctly (letters, digits, _)")
