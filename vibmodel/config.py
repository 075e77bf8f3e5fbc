"""Platform files (TOML, schema ``vibmodel/1``, design.md): load, validate, save, round-trip.

Every problem is raised as :class:`~vibmodel.errors.InputError` with the path of the field in the
file (``chains[1].bars[0].section.circle: must be > 0, got -0.01``).
"""
from __future__ import annotations

import codecs
import dataclasses
import json
import math
import os
import stat
import struct
import threading
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rtoml
import toml_rs

try:
    import resource  # POSIX only
except ImportError:                     # pragma: no cover - Windows
    resource = None  # type: ignore[assignment]

from .errors import QUOTE_LIMIT, InputError, quote
from .io import atomic_write_text
from .mechanics.bars import Bar, Material, Section, check_bar_numbers, circle_properties, tube_properties
from .mechanics.body import Body
from .mechanics.chains import Chain, signal_name
from .mechanics.joints import JOINT_TYPES, Joint
from .mechanics.platform import Platform

SCHEMA = "vibmodel/1"
CONNECT_RTOL = 1e-9
#: input limits (documented in docs/robustness.md): they keep memory and time linear and small
MAX_FILE_BYTES = 8 * 2**20        # a 6-chain platform file is ~5 KB
MAX_CHAINS = 10_000
MAX_BARS_PER_CHAIN = 100
MAX_JOINTS_PER_CHAIN = 100
MAX_MATERIALS = 10_000
MAX_NAME_CHARS = 200
MASS_RANGE = (1e-100, 1e100)                      # kg (and the largest inertia entry, kg·m²)
DIRECTION_MIN, DIRECTION_MAX = 1e-100, 1e100     # length of an axis, normal or local y (only its direction counts)
_TOP_KEYS = {"schema", "name", "reading", "body", "materials", "chains"}
#: bounds within which the compliance coefficients (eq. 7) of any material, section and length are
#: plainly valid (the fast path): with E, G, A, Ix, Iy, Iz and L in [1e-45, 1e45], every coefficient
#: L^p / (k E I) (p ≤ 3, k ≤ 3) lies within about [1e-226, 1e225]: finite, positive and of finite inverse,
#: as check_bar_numbers requires
PLAIN_MIN, PLAIN_MAX = 1e-45, 1e45
_AXES_KEY = {"spherical": "axes", "revolute": "axis", "prismatic": "axis", "cylindrical": "axis",
             "universal": "axes", "planar": "normal", "clamped": None}


# -- small validators ---------------------------------------------------------------------------
def _require(d: Any, key: str, path: str) -> Any:
    if not isinstance(d, dict):
        raise InputError(path, f"must be a table, got {quote(d)}")
    if key not in d:
        raise InputError(f"{path}.{key}" if path else key, "missing required field")
    return d[key]


def _no_unknown(d: dict, allowed: Iterable[str], path: str) -> None:
    for k in d:
        if k not in allowed:
            where = _key_path(path, k)
            raise InputError(where, f"unknown field; expected one of {sorted(allowed)}")


def _number(v: Any, path: str, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(path, f"must be a number, got {quote(v)}")
    x = float(v)
    if not math.isfinite(x):
        raise InputError(path, f"must be finite, got {quote(v)}")
    if positive and x <= 0:
        raise InputError(path, f"must be > 0, got {quote(v)}")
    if nonneg and x < 0:
        raise InputError(path, f"must be >= 0, got {quote(v)}")
    return x


def _vector(v: Any, path: str, nonzero: bool = False) -> tuple[float, ...]:
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise InputError(path, f"must be a list of 3 numbers, got {quote(v)}")
    a, b, c = v
    ta, tb, tc = type(a), type(b), type(c)
    if (ta is float or ta is int) and (tb is float or tb is int) and (tc is float or tc is int):   # fast path
        out: tuple[float, ...] = (float(a), float(b), float(c))
        if not (math.isfinite(out[0]) and math.isfinite(out[1]) and math.isfinite(out[2])):
            out = tuple(_number(x, f"{path}[{i}]") for i, x in enumerate(v))  # raises, naming the item
    else:
        out = tuple(_number(x, f"{path}[{i}]") for i, x in enumerate(v))
    if nonzero and not (DIRECTION_MIN <= math.hypot(*out) <= DIRECTION_MAX):
        # only the direction counts; squares of the components must stay normal doubles
        raise InputError(path, f"must be a non-zero vector (a direction of length {DIRECTION_MIN:g} … {DIRECTION_MAX:g}), "
                               f"got {quote(list(v))}")
    return out


def _string(v: Any, path: str) -> str:
    if not isinstance(v, str) or not v.strip():
        raise InputError(path, f"must be a non-empty string, got {quote(v)}")
    if len(v) > MAX_NAME_CHARS:
        raise InputError(path, f"must be at most {MAX_NAME_CHARS} characters, got {len(v)}: {quote(v)}")
    return v


def _key_path(path: str, key: object) -> str:
    """``path.key`` for an error message, with an over-long (hostile) key cut short."""
    k = str(key)
    k = k if len(k) <= QUOTE_LIMIT else k[: QUOTE_LIMIT - 1] + "…"
    return f"{path}.{k}" if path else k


def _list(v: Any, path: str, limit: int, what: str) -> list:
    if not isinstance(v, list):
        raise InputError(path, f"must be a list, got {quote(v)}")
    if len(v) > limit:
        raise InputError(path, f"lists {len(v)} {what}; at most {limit} are supported")
    return v


# -- sections, materials, body ------------------------------------------------------------------
def _section(d: Any, path: str, bar_axis: Sequence[float]) -> Section:
    if not isinstance(d, dict):
        raise InputError(path, f"must be a table such as {{ circle = 0.01 }}, got {quote(d)}")
    y = None
    if "y" in d:
        y = _vector(d["y"], f"{path}.y", nonzero=True)
        ax = np.asarray(bar_axis) / np.linalg.norm(bar_axis)
        if np.linalg.norm(np.asarray(y) - np.dot(y, ax) * ax) < 1e-12 * np.linalg.norm(y):
            raise InputError(f"{path}.y", f"is parallel to the bar axis, got {quote(list(d['y']))}")
    kinds = [k for k in ("circle", "tube", "rectangle", "A") if k in d]
    if len(kinds) != 1:
        raise InputError(path, f"must give exactly one of circle, tube, rectangle or A/Ix/Iy/Iz, got {quote(sorted(map(str, d)))}")
    kind = kinds[0]
    try:
        return _section_of_kind(d, kind, path, y)
    except OverflowError:
        raise InputError(path, f"section size overflows, got {quote(d)}") from None


def _section_of_kind(d: dict, kind: str, path: str, y: tuple[float, ...] | None) -> Section:
    if kind == "circle":
        _no_unknown(d, {"circle", "y"}, path)
        return Section.circle(_number(d["circle"], f"{path}.circle", positive=True))
    if kind == "tube":
        do, di = _number_pair(d, "tube", "[d_out, d_in]", path, second_may_be_zero=True)
        if di >= do:
            raise InputError(f"{path}.tube", f"inner diameter must be < outer diameter, got {quote(d['tube'])}")
        return Section.tube(do, di)
    if kind == "rectangle":
        b, h = _number_pair(d, "rectangle", "[b, h]", path)
        return Section.rectangle(b, h, y=y)
    _no_unknown(d, {"A", "Ix", "Iy", "Iz", "y"}, path)
    vals = {k: _number(_require(d, k, path), f"{path}.{k}", positive=True) for k in ("A", "Ix", "Iy", "Iz")}
    return Section(vals["A"], vals["Ix"], vals["Iy"], vals["Iz"], y=y)


def _number_pair(d: dict, key: str, form: str, path: str, second_may_be_zero: bool = False) -> tuple[float, float]:
    """The two positive numbers of a ``tube`` / ``rectangle`` section entry (m), fields named."""
    _no_unknown(d, {key, "y"}, path)
    v = d[key]
    if not isinstance(v, list) or len(v) != 2:
        raise InputError(f"{path}.{key}", f"must be {form}, got {quote(v)}")
    first = _number(v[0], f"{path}.{key}[0]", positive=True)
    second = (_number(v[1], f"{path}.{key}[1]", nonneg=True) if second_may_be_zero
              else _number(v[1], f"{path}.{key}[1]", positive=True))
    return first, second


def _materials(d: Any, path: str) -> dict:
    if not isinstance(d, dict):
        raise InputError(path, f"must be a table of named materials, got {quote(d)}")
    if len(d) > MAX_MATERIALS:
        raise InputError(path, f"defines {len(d)} materials; at most {MAX_MATERIALS} are supported")
    out = {}
    for name, m in d.items():
        p = _key_path(path, name)
        if len(name) > MAX_NAME_CHARS:
            raise InputError(p, f"material name must be at most {MAX_NAME_CHARS} characters, got {len(name)}")
        if not isinstance(m, dict):
            raise InputError(p, f"must be a table with E and G (or nu), got {quote(m)}")
        _no_unknown(m, {"E", "G", "nu"}, p)
        E = _number(_require(m, "E", p), f"{p}.E", positive=True)
        if "G" in m and "nu" in m:
            raise InputError(p, "give G or nu, not both")
        if "G" in m:
            G = _number(m["G"], f"{p}.G", positive=True)
        elif "nu" in m:
            nu = _number(m["nu"], f"{p}.nu")
            if not -1.0 < nu < 0.5:
                raise InputError(f"{p}.nu", f"must be in (-1, 0.5), got {quote(m['nu'])}")
            G = E / (2 * (1 + nu))
        else:
            raise InputError(f"{p}.G", "missing required field (or give nu)")
        out[name] = Material(E, G, name=name)
    return out


def _fast_materials(d: Any) -> dict | None:
    """The materials of a plainly valid table (each ``E`` with ``G`` or ``nu``, floats, the moduli within
    :data:`PLAIN_MIN` … :data:`PLAIN_MAX`), else None: the checks of :func:`_materials` as predicates."""
    if type(d) is not dict or len(d) > MAX_MATERIALS:
        return None
    out = {}
    for name, m in d.items():
        if type(name) is not str or len(name) > MAX_NAME_CHARS or type(m) is not dict or len(m) != 2:
            return None
        E = m.get("E")
        if type(E) is not float or not PLAIN_MIN <= E <= PLAIN_MAX:
            return None
        if "G" in m:
            G = m["G"]
            if type(G) is not float or not PLAIN_MIN <= G <= PLAIN_MAX:
                return None
        elif "nu" in m:
            nu = m["nu"]
            if type(nu) is not float or not -1.0 < nu < 0.5:
                return None
            G = E / (2 * (1 + nu))
            if not PLAIN_MIN <= G <= PLAIN_MAX:
                return None
        else:
            return None
        out[name] = Material(E, G, name)
    return out


_BODY_KEYS = frozenset({"mass", "inertia", "centre"})


def _fast_body(d: Any) -> Body | None:
    """The body of a plainly valid table with principal moments (the usual case), else None: the
    checks of :func:`_body` as predicates."""
    if type(d) is not dict or not d.keys() <= _BODY_KEYS:
        return None
    m, J = d.get("mass"), _floats3(d.get("inertia"))
    c = _floats3(d["centre"]) if "centre" in d else (0.0, 0.0, 0.0)
    if type(m) is not float or not MASS_RANGE[0] <= m <= MASS_RANGE[1] or J is None or c is None:
        return None
    j0, j1, j2 = J
    # the largest moment and the other two (in either order: their sum is the same float) for the
    # slow path's triangle test on the sorted moments, without sorted()'s list
    big, e0, e1 = (j0, j1, j2) if j0 >= j1 and j0 >= j2 else (j1, j0, j2) if j1 >= j2 else (j2, j0, j1)
    if not (0.0 < j0 and 0.0 < j1 and 0.0 < j2 and big <= MASS_RANGE[1] and big <= e0 + e1 + 1e-12 * big):
        return None
    c0, c1, c2 = c
    cc = c0 * c0 + c1 * c1 + c2 * c2
    # the entries of ηM (see _body), all of one sign here: diagonal J + m(|c|² − c_i²), off-diagonal
    # −m c_i c_j, and m c; a finite sum of their magnitudes means finite entries
    if not math.isfinite(j0 + m * (cc - c0 * c0) + j1 + m * (cc - c1 * c1) + j2 + m * (cc - c2 * c2)
                         + m * (abs(c0 * c1) + abs(c0 * c2) + abs(c1 * c2) + abs(c0) + abs(c1) + abs(c2))):
        return None
    return Body(m, ((j0, 0.0, 0.0), (0.0, j1, 0.0), (0.0, 0.0, j2)), c)


def _body(d: Any, path: str = "body") -> Body:
    fast = _fast_body(d)
    if fast is not None:
        return fast
    if not isinstance(d, dict):
        raise InputError(path, f"must be a table, got {quote(d)}")
    _no_unknown(d, {"mass", "inertia", "centre"}, path)
    m = _number(_require(d, "mass", path), f"{path}.mass", positive=True)
    if not MASS_RANGE[0] <= m <= MASS_RANGE[1]:
        raise InputError(f"{path}.mass", f"must be within {MASS_RANGE[0]:g} … {MASS_RANGE[1]:g} kg, got {m!r}")
    J = _require(d, "inertia", path)
    if isinstance(J, list) and len(J) == 3 and all(isinstance(r, list) for r in J):
        Jm = [[_number(x, f"{path}.inertia[{i}][{j}]") for j, x in enumerate(_vector(r, f"{path}.inertia[{i}]"))]
              for i, r in enumerate(J)]
        atol = 1e-15 * max(abs(x) for row in Jm for x in row)
        if any(abs(Jm[i][j] - Jm[j][i]) > atol + 1e-12 * abs(Jm[j][i]) for i in range(3) for j in range(3)):
            raise InputError(f"{path}.inertia", f"must be symmetric, got {quote(J)}")
        Jm = [[0.5 * (Jm[i][j] + Jm[j][i]) for j in range(3)] for i in range(3)]
    else:
        diag = _vector(J, f"{path}.inertia")
        Jm = [[diag[i] if i == j else 0.0 for j in range(3)] for i in range(3)]
    big = max(abs(x) for row in Jm for x in row)
    if big > MASS_RANGE[1]:
        raise InputError(f"{path}.inertia", f"entries must be at most {MASS_RANGE[1]:g} kg·m², got {quote(J)}")
    if Jm[0][1] == Jm[0][2] == Jm[1][2] == 0.0:        # principal axes given: the moments themselves
        ev = sorted((Jm[0][0], Jm[1][1], Jm[2][2]))
    else:   # of J / max|J|: LAPACK's eigensolver fails to converge on entries near 1e308
        ev = [float(v) * big for v in np.linalg.eigvalsh(np.array(Jm) / big)]
    if ev[0] <= 0:
        raise InputError(f"{path}.inertia", f"must be positive definite, got {quote(J)}")
    if ev[2] > ev[0] + ev[1] + 1e-12 * ev[2]:
        raise InputError(f"{path}.inertia", f"violates the triangle inequality of principal moments, got {quote(J)}")
    c = _vector(d.get("centre", [0.0, 0.0, 0.0]), f"{path}.centre")
    body = Body(m, tuple(map(tuple, Jm)), c)
    # the entries of ηM = [[J + m(|c|² I − c cᵀ), m S], [−m S, m I]], checked without building it
    cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
    entries = [Jm[i][j] + m * ((cc if i == j else 0.0) - c[i] * c[j]) for i in range(3) for j in range(3)]
    if not all(map(math.isfinite, entries + [m * v for v in c])):
        raise InputError(f"{path}.centre", f"gives a non-finite mass matrix, got {quote(d.get('centre'))}")
    return body


# -- chains -------------------------------------------------------------------------------------
def _joint(d: Any, path: str) -> Joint:
    if not isinstance(d, dict):
        raise InputError(path, f"must be a table, got {quote(d)}")
    jt = _require(d, "type", path)
    if not isinstance(jt, str) or jt not in JOINT_TYPES:
        raise InputError(f"{path}.type", f"unknown joint type {quote(jt)}; expected one of {sorted(JOINT_TYPES)}")
    key = _AXES_KEY[jt]
    _no_unknown(d, {"type", "at", "name"} | ({key} if key else set()), path)
    at = _vector(_require(d, "at", path), f"{path}.at")
    axes: tuple = ()
    if key == "axes":
        if jt == "spherical" and "axes" not in d:
            axes = ()
        else:
            v = _require(d, "axes", path)
            n = 3 if jt == "spherical" else 2
            if not isinstance(v, list) or len(v) != n:
                raise InputError(f"{path}.axes", f"must be a list of {n} axes, got {quote(v)}")
            axes = tuple(_vector(a, f"{path}.axes[{i}]", nonzero=True) for i, a in enumerate(v))
            a, b, *rest = [tuple(x / math.hypot(*ax) for x in ax) for ax in axes]
            ab = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
            # volume (3 axes: triple product) or area (2 axes) spanned by the unit axes: zero when dependent
            size = abs(sum(x * y for x, y in zip(ab, rest[0], strict=True))) if n == 3 else math.hypot(*ab)
            if size < 1e-9:
                raise InputError(f"{path}.axes", f"must be linearly independent, got {quote(v)}")
    elif key is not None:
        axes = (_vector(_require(d, key, path), f"{path}.{key}", nonzero=True),)
    name = _string(d["name"], f"{path}.name") if "name" in d else None
    return Joint(jt, at, axes, name)


# -- the fast path: a valid elastic chain validated without building a single error path -------
# Every check below is one of the slow path's, as a predicate; any doubt returns None and the
# slow path (_chain) validates again and raises its usual, field-named error.
#: joint type -> this module's equal string (a model holds one copy) and the field of its axes
#: (:data:`_AXES_KEY`), for the types :func:`_joint` accepts
_FAST_JOINT_KINDS = {jt: (jt, key) for jt, key in _AXES_KEY.items() if jt in JOINT_TYPES}


# Frozen dataclasses assign each field through ``object.__setattr__`` inside ``__init__``, reached
# through the type's call machinery (~1.0 µs for a Bar); the fast path sets the same fields directly
# (the bars in _fast_bars, the joints in _fast_joint, _new_chain, _new_round_section), every field
# in declaration order, which gives the same object (fields, type, ==, hash, repr). A slotted class's
# fields are set through their slot descriptors' ``__set__`` (what ``object.__setattr__`` finds and
# calls after looking the name up in the type: 0.5 instead of 0.75 µs for a Bar). They never touch
# ``obj.__dict__``: on CPython 3.11 that materialises the instance dictionary and makes every later
# attribute load ~20 ns slower (the assembly reads these objects many times; a chain is the
# exception, see _new_chain). Only for values the fast path has validated exactly as ``__init__``
# would receive them (Joint.__post_init__ checks only the joint type, which the fast path has checked).
_new, _set = object.__new__, object.__setattr__
_PACK3 = struct.Struct("3d").pack


def _slot_setters(cls: type) -> tuple:
    """The ``__set__`` of each field's slot descriptor of the slotted dataclass ``cls``, in field order."""
    return tuple(cls.__dict__[f.name].__set__ for f in dataclasses.fields(cls))


_BAR_SETTERS, _JOINT_SETTERS = _slot_setters(Bar), _slot_setters(Joint)


def _new_chain(name: str, bars: tuple, joints: tuple) -> Chain:
    """``Chain(name, bars, joints, False)``, written into its instance dictionary (a chain has no slots:
    its cached properties — the screws, the SVD bases of a chain without the closed form — live
    there too). Against four ``object.__setattr__`` calls the pipeline time is the same within noise
    (4 interleaved A/B pairs, 2026-12-18)."""
    chain = _new(Chain)
    d = chain.__dict__
    d["name"], d["bars"], d["joints"], d["rigid"] = name, bars, joints, False
    return chain


def _floats3(v: Any) -> tuple[float, float, float] | None:
    """The list ``v`` of three finite floats as a tuple, else None (ints, bools and the rest go the slow way)."""
    if type(v) is not list or len(v) != 3:
        return None
    a, b, c = v
    # a finite sum of floats has no NaN nor infinity among its terms (an overflowing one only sends
    # a valid vector to the slow path)
    if type(a) is float and type(b) is float and type(c) is float and math.isfinite(a + b + c):
        return (a, b, c)
    return None


def _direction3(v: Any) -> tuple[tuple[float, float, float], float] | None:
    """:func:`_floats3` of a direction whose length lies in the admissible range, and that length
    (``math.hypot``, as the slow path computes it), else None."""
    if type(v) is not list or len(v) != 3:
        return None
    a, b, c = v
    if type(a) is float and type(b) is float and type(c) is float:
        n = math.hypot(a, b, c)              # NaN or infinite with any NaN or infinite component
        if DIRECTION_MIN <= n <= DIRECTION_MAX:
            return (a, b, c), n
    return None


def _fast_section(d: Any, made: dict) -> Section | None:
    """The section of a table without a ``y`` hint whose numbers are plainly valid, else None.

    ``made`` holds the sections already built in this file by their table's kind and numbers: a
    section given again (the usual case: several bars of one cross-section) is the same immutable
    object. Only floats make a key (True == 1.0 must not find a section), and no zero: a tube of inner
    diameter 0.0 and one of -0.0 are equal keys but not the same section (its ``shape`` keeps the sign)."""
    if type(d) is not dict:
        return None
    if len(d) == 1:
        ((kind, v),) = d.items()
        if type(v) is float:
            key: tuple | None = (kind, v)
        elif type(v) is list and len(v) == 2:
            a, b = v
            key = (kind, a, b) if type(a) is float and type(b) is float and b else None
        else:
            key = None
        if key is not None:
            got = made.get(key)
            if got is None:
                got = _new_section(d)
                if got is not None:
                    made[key] = got
            return got
    return _new_section(d)


def _new_section(d: dict) -> Section | None:
    """:func:`_fast_section` without the memory of the sections already made: a section whose A, Ix, Iy
    and Iz lie within :data:`PLAIN_MIN` … :data:`PLAIN_MAX` (its part of the bar checks), else None."""
    if len(d) != 1 and not (len(d) == 4 and d.keys() == {"A", "Ix", "Iy", "Iz"}):
        return None
    sec = None
    props: tuple
    shape: tuple = ()
    try:
        if "circle" in d:
            v = d["circle"]
            if not (type(v) is float and 0.0 < v < math.inf):
                return None
            props, shape = circle_properties(v), ("circle", v)
        elif "tube" in d or "rectangle" in d:
            v = d.get("tube", d.get("rectangle"))
            if type(v) is not list or len(v) != 2 or type(v[0]) is not float or type(v[1]) is not float:
                return None
            a, b = v
            if not (0.0 < a < math.inf and math.isfinite(b)):
                return None
            if "tube" in d:
                if not 0.0 <= b < a:
                    return None
                props, shape = tube_properties(a, b), ("tube", a, b)
            else:
                if not b > 0.0:
                    return None
                sec = Section.rectangle(a, b)
                props = (sec.A, sec.Ix, sec.Iy, sec.Iz)
        elif len(d) == 4:
            props = (d["A"], d["Ix"], d["Iy"], d["Iz"])
            if not all(type(x) is float and 0.0 < x < math.inf for x in props):
                return None
            sec = Section(*props)
        else:
            return None
    except OverflowError:
        return None
    A, Ix, Iy, Iz = props
    if not (PLAIN_MIN <= A <= PLAIN_MAX and PLAIN_MIN <= Ix <= PLAIN_MAX and PLAIN_MIN <= Iy <= PLAIN_MAX
            and PLAIN_MIN <= Iz <= PLAIN_MAX):
        return None
    return sec if sec is not None else _new_round_section(props, shape)


def _new_round_section(properties: tuple, shape: tuple) -> Section:
    """``Section.circle(d)`` / ``Section.tube(d_out, d_in)`` of float diameters: the ``(A, Ix, Iy, Iz)`` of
    ``circle_properties`` / ``tube_properties`` (the classmethods' own formulas) and the shape."""
    sec = _new(Section)
    A, Ix, Iy, Iz = properties
    _set(sec, "A", A)
    _set(sec, "Ix", Ix)
    _set(sec, "Iy", Iy)
    _set(sec, "Iz", Iz)
    _set(sec, "y", None)
    _set(sec, "shape", shape)
    return sec


def _identical3(a: tuple, b: tuple) -> bool:
    """The float triples ``a`` and ``b`` are equal bit for bit (``==`` alone equates 0.0 and −0.0):
    their IEEE 754 doubles packed are the same bytes."""
    return _PACK3(*a) == _PACK3(*b)


def _fast_joint(d: Any, points: Sequence[tuple]) -> Joint | None:
    """The joint of a plainly valid table, else None. A joint at one of the chain's bar ``points``
    (bit for bit) shares that point's tuple, and its type is the module's own string: a model kept
    in memory holds each point once."""
    if type(d) is not dict:
        return None
    try:
        jt, at = d["type"], d["at"]
        if type(jt) is not str or type(at) is not list:
            return None
        jt, key = _FAST_JOINT_KINDS[jt]
        p0, p1, p2 = at                         # ValueError unless three items
    except (KeyError, ValueError):              # (KeyError: a missing field or an unknown joint type)
        return None
    if not (type(p0) is float and type(p1) is float and type(p2) is float and math.isfinite(p0 + p1 + p2)):
        return None
    # the allowed fields present, counted against len(d) (the slow path's _no_unknown): type, at, then
    # the axes and the name; a field given as None (a Python document) is not counted, so it declines
    fields = 2
    axes: tuple | None = ()
    if key is not None:
        v = d.get(key)
        if v is not None:
            fields += 1
            if key == "axes":
                axes = _fast_axes(v, 3 if jt == "spherical" else 2)
            else:
                x = _direction3(v)
                axes = None if x is None else (x[0],)
            if axes is None:
                return None
        elif jt != "spherical":                 # its axes default to the global ones; the others need theirs
            return None
    name = d.get("name")
    if name is not None:
        if type(name) is not str or not name.strip() or len(name) > MAX_NAME_CHARS:
            return None
        fields += 1
    if len(d) != fields:
        return None
    at = (p0, p1, p2)
    for q in points:                            # the first equal point, when it is the same bit for bit
        if q == at:
            at = q if 0.0 not in at or _identical3(q, at) else at
            break
    set_type, set_at, set_axes, set_name = _JOINT_SETTERS
    joint = _new(Joint)                         # Joint(jt, at, axes, name), see _slot_setters
    set_type(joint, jt)
    set_at(joint, at)
    set_axes(joint, axes)
    set_name(joint, name)
    return joint


def _fast_axes(v: Any, n: int) -> tuple | None:
    """The ``n`` (2 or 3) independent axes of a universal or spherical joint, else None."""
    if type(v) is not list or len(v) != n:
        return None
    a, b = _direction3(v[0]), _direction3(v[1])
    if a is None or b is None:
        return None
    (a0, a1, a2), na = a
    (b0, b1, b2), nb = b
    a0, a1, a2, b0, b1, b2 = a0 / na, a1 / na, a2 / na, b0 / nb, b1 / nb, b2 / nb
    ab0, ab1, ab2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    if n == 3:          # volume spanned by the unit axes (the slow path's expressions)
        c = _direction3(v[2])
        if c is None:
            return None
        (c0, c1, c2), nc = c
        size = abs(ab0 * (c0 / nc) + ab1 * (c1 / nc) + ab2 * (c2 / nc))
        axes: tuple = (a[0], b[0], c[0])
    else:
        size = math.hypot(ab0, ab1, ab2)
        axes = (a[0], b[0])
    return None if size < 1e-9 else axes


def _fast_bars(bars_d: list, materials: dict, sections: dict) -> tuple[list[Bar], list[tuple]] | None:
    """The bars of an elastic chain whose every field is plainly valid and the chain's points (the first
    bar's start, then each bar's end: the tuples the bars hold), else None (``sections``: see
    :func:`_fast_section`)."""
    bars: list[Bar] = []
    points: list[tuple] = []
    prev: tuple | None = None
    prev_norm = 0.0
    dist, hypot, isfinite = math.dist, math.hypot, math.isfinite
    set_start, set_end, set_material, set_section, set_stiffness_length, set_rigid = _BAR_SETTERS
    for b in bars_d:
        if type(b) is not dict:
            return None
        try:
            # the four required fields and at most a stiffness length (len(b) tells there is no other)
            start, end, sec_d = b["from"], b["to"], b["section"]
            mat = materials[b["material"]]      # (TypeError: an unhashable name)
            if len(b) == 4:
                Ls = None
            else:
                Ls = b["stiffness_length"] if len(b) == 5 else None
                # a float within the plain bounds (None too is refused, as the slow path does)
                if type(Ls) is not float or not PLAIN_MIN <= Ls <= PLAIN_MAX:
                    return None
            if type(start) is not list or type(end) is not list:
                return None
            s0, s1, s2 = start                  # ValueError unless three items
            e0, e1, e2 = end
        except (KeyError, ValueError, TypeError):
            return None
        # a finite sum of floats has no NaN nor infinity among its terms (an overflowing one only
        # sends a valid bar to the slow path)
        if not (type(s0) is float and type(s1) is float and type(s2) is float and type(e0) is float
                and type(e1) is float and type(e2) is float and isfinite(s0 + s1 + s2 + e0 + e1 + e2)):
            return None
        s, e = (s0, s1, s2), (e0, e1, e2)
        L = dist(e, s)                          # = hypot(end − start), the bar's length as Bar.length computes it
        joined = s == prev                      # the previous bar's end: its norm is known
        s_norm = prev_norm if joined else hypot(s0, s1, s2)
        prev_norm = hypot(e0, e1, e2)
        # the slow path's max(|start|, |end|, L) of these finite lengths, without max's call
        scale = s_norm if s_norm >= prev_norm else prev_norm
        if L > scale:
            scale = L
        # the slow path's zero-length test L <= 1e-12 max(scale, 1e-300), declining every bar of at most
        # 1e-300 m; and the length the compliances take within the plain bounds (the material's and the
        # section's moduli, areas and moments are: _fast_materials, the materials from_dict gives,
        # _new_section), so that the compliance coefficients are plainly valid too
        if L <= 1e-12 * scale or not (PLAIN_MIN <= L <= PLAIN_MAX if Ls is None else L > 1e-300):
            return None
        if prev is None:
            points.append(s)
        elif not joined and not _points_match(prev, s, scale):
            return None
        sec = _fast_section(sec_d, sections)
        if sec is None:
            return None
        if joined and prev is not None and (0.0 not in s or _identical3(prev, s)):
            s = prev                            # the previous bar's end, bit for bit: one tuple
        bar = _new(Bar)                         # Bar(s, e, mat, sec, Ls), see _slot_setters
        set_start(bar, s)
        set_end(bar, e)
        set_material(bar, mat)
        set_section(bar, sec)
        set_stiffness_length(bar, Ls)
        set_rigid(bar, False)
        bars.append(bar)
        points.append(e)
        prev = e
    return bars, points


def _fast_chain(d: Any, materials: dict, index: int, sections: dict) -> Chain | None:
    """The elastic chain of a plainly valid table (the usual case, and every file ``save`` writes),
    validated with the slow path's checks as predicates; None whenever the slow path must decide."""
    if type(d) is not dict or d.get("rigid", False) is not False:
        return None
    name = d["name"] if "name" in d else f"chain{index + 1}"
    bars_d, joints_d = d.get("bars"), d.get("joints", [])
    # bars (a list, checked below), and name, rigid or joints when given: no other field (_no_unknown)
    if len(d) != 1 + ("name" in d) + ("rigid" in d) + ("joints" in d):
        return None
    if type(name) is not str or not name.strip() or len(name) > MAX_NAME_CHARS or type(bars_d) is not list \
            or not 0 < len(bars_d) <= MAX_BARS_PER_CHAIN or type(joints_d) is not list \
            or len(joints_d) > MAX_JOINTS_PER_CHAIN:
        return None
    got = _fast_bars(bars_d, materials, sections)
    if got is None:
        return None
    bars, points = got
    joints = []
    for j in joints_d:
        joint = _fast_joint(j, points)
        if joint is None:
            return None
        joints.append(joint)
    return _new_chain(name, tuple(bars), tuple(joints))     # (its coordinate labels: from_dict checks them)


def path_indices(token: str, n: int, what: str, path: str) -> tuple[int, ...]:
    """The indices an index token of a field path selects among ``n`` items: ``*`` all of them, else
    the one given (the parameter and sweep paths, ``chains[i].bars[j]``); an index beyond them is an
    :class:`~vibmodel.errors.InputError` at ``path``."""
    if token == "*":
        return tuple(range(n))
    i = int(token)
    if i >= n:
        raise InputError(path, f"{what} index {i} out of range ({n} {what}s)")
    return (i,)


def _points_match(a: Sequence[float], b: Sequence[float], scale: float) -> bool:
    return math.dist(a, b) <= CONNECT_RTOL * max(scale, 1e-12)


def _chain(d: Any, path: str, materials: dict, index: int) -> Chain:
    """The chain of table ``d`` validated field by field (the slow path, the one source of error messages)."""
    if not isinstance(d, dict):
        raise InputError(path, f"must be a table, got {quote(d)}")
    _no_unknown(d, {"name", "rigid", "joints", "bars"}, path)
    name = _string(d.get("name", f"chain{index + 1}"), f"{path}.name")
    rigid = d.get("rigid", False)
    if not isinstance(rigid, bool):
        raise InputError(f"{path}.rigid", f"must be true or false, got {quote(rigid)}")
    bars_d = _require(d, "bars", path)
    if not isinstance(bars_d, list) or not bars_d:
        raise InputError(f"{path}.bars", "must list at least one bar (a chain must reach the base)")
    _list(bars_d, f"{path}.bars", MAX_BARS_PER_CHAIN, "bars")
    joints_d = _list(d.get("joints", []), f"{path}.joints", MAX_JOINTS_PER_CHAIN, "joints")
    bars: list[Bar] = []
    for i, b in enumerate(bars_d):
        p = f"{path}.bars[{i}]"
        if not isinstance(b, dict):
            raise InputError(p, f"must be a table, got {quote(b)}")
        _no_unknown(b, {"from", "to", "material", "section", "stiffness_length"}, p)
        start = _vector(_require(b, "from", p), f"{p}.from")
        end = _vector(_require(b, "to", p), f"{p}.to")
        axis = (end[0] - start[0], end[1] - start[1], end[2] - start[2])
        L = math.hypot(*axis)
        scale = max(math.hypot(*start), math.hypot(*end), L)
        if L <= 1e-12 * max(scale, 1e-300):
            raise InputError(f"{p}.to", f"coincides with 'from' (zero-length bar), got {quote(list(end))}")
        if bars and not _points_match(bars[-1].end, start, scale):
            raise InputError(f"{p}.from", f"must equal the previous bar's 'to' {quote(list(bars[-1].end))} "
                                          f"(bars must connect end to end towards the base), got {quote(list(start))}")
        Ls = _number(b["stiffness_length"], f"{p}.stiffness_length", positive=True) if "stiffness_length" in b else None
        if rigid:
            mname = b.get("material")
            if mname is not None and (not isinstance(mname, str) or mname not in materials):
                raise InputError(f"{p}.material", f"unknown material {quote(mname)}; defined: {quote(sorted(materials))}")
            mat = None if mname is None else materials[mname]
            sec = _section(b["section"], f"{p}.section", axis) if "section" in b else None
        else:
            mname = _require(b, "material", p)
            if not isinstance(mname, str) or mname not in materials:
                raise InputError(f"{p}.material", f"unknown material {quote(mname)}; defined: {quote(sorted(materials))}")
            mat = materials[mname]
            sec = _section(_require(b, "section", p), f"{p}.section", axis)
        bar = Bar(start, end, mat, sec, stiffness_length=Ls)
        if not rigid:
            check_bar_numbers(bar, p)
        bars.append(bar)
    joints = tuple(_joint(j, f"{path}.joints[{i}]") for i, j in enumerate(joints_d))
    return Chain(name, tuple(bars), joints, rigid)


def from_dict(doc: dict) -> Platform:
    """Validate a parsed platform file and build the :class:`Platform`."""
    if not isinstance(doc, dict):
        raise InputError("", "a platform file must be a TOML table")
    schema = _require(doc, "schema", "")
    if schema != SCHEMA:
        raise InputError("schema", f"must be {quote(SCHEMA)}, got {quote(schema)}")
    if not doc.keys() <= _TOP_KEYS:
        _no_unknown(doc, _TOP_KEYS, "")
    name = _string(doc.get("name", "platform"), "name")
    reading = doc.get("reading", "custom")
    if reading not in ("consistent", "published", "custom"):
        raise InputError("reading", f"must be 'consistent', 'published' or 'custom', got {quote(reading)}")
    body = _body(_require(doc, "body", ""))
    materials_d = doc.get("materials", {})
    fast = _fast_materials(materials_d)
    materials = fast if fast is not None else _materials(materials_d, "materials")
    # the fast path takes bars of plain materials only (see PLAIN_MIN); the others go the slow way
    fast_materials = fast if fast is not None else {
        k: m for k, m in materials.items() if PLAIN_MIN <= m.E <= PLAIN_MAX and PLAIN_MIN <= m.G <= PLAIN_MAX}
    chains_d = _require(doc, "chains", "")
    if not isinstance(chains_d, list) or not chains_d:
        raise InputError("chains", "must list at least one chain")
    _list(chains_d, "chains", MAX_CHAINS, "chains")
    sections: dict = {}      # this file's sections by their table (shared immutable objects)
    chains = []
    for i, c in enumerate(chains_d):
        chain = _fast_chain(c, fast_materials, i, sections)
        chains.append(chain if chain is not None else _chain(c, f"chains[{i}]", materials, i))
    names = [c.name for c in chains]
    plain = _plainly_distinct(names)
    if not plain:
        _check_signal_names(names)
    # the coordinate labels: every chain's built and compared unless they are plainly distinct
    for i in () if plain and _plain_labels(chains) else range(len(chains)):
        labels = chains[i].coordinate_labels()
        if len(set(labels)) != len(labels):
            raise InputError(f"chains[{i}].joints", f"joint names give duplicate coordinate names {labels}; "
                                                    "name the joints distinctly (letters, digits, _)")
    return Platform(body, tuple(chains), name, reading)


def _plainly_distinct(names: list[str]) -> bool:
    """The chain names are distinct ASCII identifiers, so their signal names are the names themselves
    (:func:`~vibmodel.mechanics.chains.signal_name`) and distinct too; False: let
    :func:`_check_signal_names` decide."""
    if len(set(names)) != len(names):
        return False
    for n in names:
        if not (n.isascii() and n.isidentifier()):
            return False
    return True


def _check_signal_names(names: list[str]) -> None:
    """Raise :class:`InputError` at the first chain whose name or signal name repeats an earlier one."""
    signal = [signal_name(n) for n in names]
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise InputError(f"chains[{i}].name", f"duplicate chain name {quote(n)}")
        if signal.index(signal[i]) != i:
            raise InputError(f"chains[{i}].name", f"{quote(n)} and {quote(names[signal.index(signal[i])])} give the same "
                                                  f"signal name {quote(signal[i])}; rename one")


def _plain_labels(chains: Sequence[Chain]) -> bool:
    """The coordinate labels (:meth:`~vibmodel.mechanics.chains.Chain.coordinate_labels`) of every
    chain are plainly distinct, without building them, given chain names that are ASCII identifiers
    (:func:`_plainly_distinct`): each chain's joint names (``j<i>`` for an unnamed one) are distinct
    and made of ASCII letters, digits and ``_`` only (one probe for all of them), so every label
    ``<chain>_<joint>_<component>`` is that string unchanged; labels cannot then repeat, because no
    component name ends in ``_`` + another one. False: build and compare the labels."""
    every: list[str] = []
    for chain in chains:
        first = len(every)
        for k, j in enumerate(chain.joints):
            every.append(j.name or f"j{k}")
        if len(set(every[first:])) != len(every) - first:
            return False
    probe = "x_" + "_".join(every)       # an identifier exactly when every joint name is one after "x_"
    return probe.isascii() and probe.isidentifier()


def loads(text: str) -> Platform:
    """Parse and validate platform-file text.

    Parsing: see :func:`parse_toml`. ``toml-rs`` reads an overflowing float (``1e400``) as an
    infinity and gives UTC offsets another class than ``rtoml``, where ``rtoml`` refuses the file or
    gives its own class; no platform field accepts either, so such a document fails validation, and
    the error raised is then the one of ``rtoml``'s document: every error is the same whichever
    parser read the file.

    Examples
    --------
    >>> import vibmodel
    >>> text = vibmodel.dumps(vibmodel.paper_platform(0.2))
    >>> text.splitlines()[0]
    'schema = "vibmodel/1"'
    >>> platform = vibmodel.loads(text)
    >>> [c.name for c in platform.chains]
    ['A1B1C1', 'A2B2C2', 'A3B3C3']
    >>> vibmodel.loads("name = 3")
    Traceback (most recent call last):
    ...
    vibmodel.errors.InputError: schema: ...
    """
    doc, by_rtoml = parse_toml(text)
    try:
        return from_dict(doc)
    except InputError:
        if by_rtoml:
            raise
        return from_dict(_rtoml_document(text))


#: stack a nesting level of ``toml-rs`` may take, bytes: ten times the 1.3–1.7 KB measured
#: (arrays, inline tables and both mixed, 256 KiB and 1 MiB thread stacks, 2026-12-18)
TOML_RS_STACK_PER_LEVEL = 16 * 2**10
#: the main thread's stack when its limit is unlimited, or where the limit cannot be read, bytes
#: (the Linux default limit; Windows gives a program's main thread 1 MiB)
DEFAULT_MAIN_STACK = 8 * 2**20 if os.name == "posix" else 2**20


def parse_toml(text: str) -> tuple[dict, bool]:
    """The document of TOML ``text`` and whether ``rtoml`` parsed it.

    Two parsers in Rust read TOML 1.1: ``toml-rs`` (61 µs for the hexapod's file) and ``rtoml``
    (104 µs; measured 2026-12-18; the standard library's ``tomllib`` takes 1236 µs). ``toml-rs``
    recurses without a depth limit, so a file nested thousands of levels deep would overflow the
    thread's stack and crash the process; ``rtoml`` refuses nesting beyond ~80 levels with an
    error. ``toml-rs`` therefore reads only a text whose count of ``[`` and ``{`` — a bound on its
    nesting depth — times :data:`TOML_RS_STACK_PER_LEVEL` fits in the known stack of the calling
    thread (:func:`_thread_stack`: the main thread's; another thread's is not known); every other text, and every text ``toml-rs`` refuses, goes to ``rtoml``,
    whose error message is the one raised (:class:`~vibmodel.errors.InputError`).
    """
    if _openings(text) * TOML_RS_STACK_PER_LEVEL <= _thread_stack():
        try:
            return toml_rs.loads(text, toml_version="1.1.0"), False
        except ValueError:              # toml_rs.TOMLDecodeError (and a text it cannot encode)
            pass
    return _rtoml_document(text), True


#: every byte but ``[`` and ``{`` (deleted by ``bytes.translate``: what is left is the openings)
_NOT_OPENINGS = bytes(b for b in range(256) if b not in b"[{")


def _openings(text: str) -> int:
    """``text.count("[") + text.count("{")`` in one pass instead of two (3.1 instead of 3.9 µs for the
    hexapod's file, measured 2026-12-18): the length of the text's UTF-8 form once every other byte is
    deleted. No byte of a multi-byte character is below 0x80, and ``surrogatepass`` encodes the lone
    surrogates a ``str`` may hold, so the count is the same."""
    return len(text.encode("utf-8", "surrogatepass").translate(None, _NOT_OPENINGS))


def _thread_stack() -> int:
    """The stack size of the calling thread when it is known, else 0 (bytes): the main thread's
    limit (``RLIMIT_STACK``, :data:`DEFAULT_MAIN_STACK` when unlimited or unreadable). Another
    thread's is not known: ``threading.stack_size`` tells the size of the threads started *after* it
    was set, not the calling one's, and the platform's default differs (glibc: the limit; musl:
    128 KiB), so a thread reads with ``rtoml``."""
    if threading.current_thread() is not threading.main_thread():
        return 0
    if resource is None:                # pragma: no cover - Windows
        return DEFAULT_MAIN_STACK
    soft = resource.getrlimit(resource.RLIMIT_STACK)[0]
    return DEFAULT_MAIN_STACK if soft == resource.RLIM_INFINITY or soft <= 0 else soft


def _rtoml_document(text: str) -> dict:
    """``rtoml``'s document of ``text``; its error as :class:`~vibmodel.errors.InputError`."""
    try:
        return rtoml.loads(text)
    except rtoml.TomlParsingError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError("", f"not valid TOML: {first[:2 * QUOTE_LIMIT]}") from None


def read_input_file(path: str | os.PathLike[str], limit: int = MAX_FILE_BYTES, what: str = "platform file") -> bytes:
    """The bytes of a *regular* file of at most ``limit`` bytes.

    Devices, FIFOs and sockets are refused before a single byte is read (``/dev/zero`` would never
    end, a FIFO would block): the file is opened non-blocking and checked with ``fstat``. The size
    is checked before reading and again while reading (the file may grow meanwhile).

    Raises
    ------
    InputError
        Naming the file, when it is missing, a directory, not regular, unreadable or too large.
    """
    # The path is named whole: the operating system bounds its length (PATH_MAX), and the caller
    # recognises its own argument by it (load_platform does not prefix it a second time).
    name = os.fspath(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputError(name, "file not found") from None
    except IsADirectoryError:
        raise InputError(name, f"is a directory, not a {what}") from None
    except PermissionError:
        raise InputError(name, "permission denied") from None
    except OSError as exc:
        raise InputError(name, f"cannot open: {exc.strerror or type(exc).__name__}") from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file (device, FIFO or socket)"
        raise InputError(name, f"is {kind}, not a {what}")
    if st.st_size > limit:
        os.close(fd)
        raise InputError(name, f"is {st.st_size} bytes; a {what} may have at most {limit} bytes")
    try:
        data = _read_at_most(fd, st.st_size, limit)
    except OSError as exc:
        raise InputError(name, f"cannot read: {exc.strerror or type(exc).__name__}") from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise InputError(name, f"has more than {limit} bytes; a {what} may have at most {limit} bytes")
    return data


def _read_at_most(fd: int, size: int, limit: int) -> bytes:
    """Up to ``limit + 1`` bytes of ``fd``, read in chunks of the expected ``size`` (+ 1, to see the
    end): a buffer of ``limit`` bytes (8 MiB) is never allocated for a 5 KB file.

    A regular file returns less than asked only at its end, so a read that brings the ``size`` bytes
    ``fstat`` announced and not the extra one asked for is the last: the usual file takes one
    ``read``, not a second one that returns nothing. A file that grew meanwhile fills the extra byte
    and is read on; one that shrank, or a short read before the announced size, reads on too."""
    chunks, total = [], 0
    while total <= limit:
        want = min(max(size, 4096) + 1, limit + 1 - total)
        chunk = os.read(fd, want)
        if not chunk:
            break
        chunks.append(chunk)
        total += len(chunk)
        if len(chunk) < want and total >= size:
            break
    return chunks[0] if len(chunks) == 1 else b"".join(chunks)


def load(path: str | os.PathLike[str]) -> Platform:
    """Load and validate a platform file (``vibmodel.load``); see :func:`read_input_file` for the limits.

    Examples
    --------
    >>> import tempfile, pathlib, vibmodel
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "paper.toml"
    >>> _ = vibmodel.save(vibmodel.paper_platform(0.2), path)
    >>> vibmodel.load(path).model().dof
    6
    """
    data = read_input_file(path)
    try:
        # a UTF-8 byte-order mark is tolerated: the utf-8-sig codec's rule (offsets counted after the
        # mark) with the C decoder, not the codec's Python function (0.4 instead of 1.2 µs)
        text = (data[3:] if data.startswith(codecs.BOM_UTF8) else data).decode("utf-8")
    except UnicodeDecodeError as exc:
        name = os.fspath(path)
        raise InputError(name[:QUOTE_LIMIT], f"not a UTF-8 text file (byte {exc.start})") from None
    return loads(text)


# -- writing ------------------------------------------------------------------------------------
def _section_dict(s: Section) -> dict:
    kind = s.shape[0]
    if kind == "circle":
        d = {"circle": s.shape[1]}
    elif kind == "tube":
        d = {"tube": [s.shape[1], s.shape[2]]}
    elif kind == "rectangle":
        d = {"rectangle": [s.shape[1], s.shape[2]]}
    else:
        d = {"A": s.A, "Ix": s.Ix, "Iy": s.Iy, "Iz": s.Iz}
    if s.y is not None:
        d["y"] = list(map(float, s.y))
    return d


def _joint_dict(j: Joint) -> dict:
    d = {"type": j.type, "at": list(map(float, j.at))}
    key = _AXES_KEY[j.type]
    if key == "axes" and j.axes:
        d["axes"] = [list(map(float, a)) for a in j.axes]
    elif key and key != "axes":
        d[key] = list(map(float, j.axes[0]))
    if j.name:
        d["name"] = j.name
    return d


def to_dict(platform: Platform) -> dict:
    """The platform as a ``vibmodel/1`` document (materials shared by name)."""
    materials: dict = {}
    names: dict = {}

    def mat_name(m: Material) -> str:
        key = (m.name, m.E, m.G)
        if key in names:
            return names[key]
        base, n, k = m.name or "material", m.name or "material", 2
        while n in materials:
            n, k = f"{base}_{k}", k + 1
        materials[n] = {"E": m.E, "G": m.G}
        names[key] = n
        return n

    body = platform.body
    chains = []
    for c in platform.chains:
        bars = []
        for b in c.bars:
            bd: dict[str, Any] = {"from": list(map(float, b.start)), "to": list(map(float, b.end))}
            if b.material is not None:
                bd["material"] = mat_name(b.material)
            if b.section is not None:
                bd["section"] = _section_dict(b.section)
            if b.stiffness_length is not None:
                bd["stiffness_length"] = float(b.stiffness_length)
            bars.append(bd)
        chains.append({"name": c.name, "rigid": bool(c.rigid), "joints": [_joint_dict(j) for j in c.joints],
                       "bars": bars})
    J = np.asarray(body.inertia, dtype=float)
    inertia = [float(v) for v in np.diag(J)] if np.count_nonzero(J - np.diag(np.diag(J))) == 0 \
        else [[float(v) for v in row] for row in J]
    return {
        "schema": SCHEMA,
        "name": platform.name,
        "reading": platform.reading,
        "body": {"mass": float(body.mass), "inertia": inertia, "centre": list(map(float, body.centre))},
        "materials": materials,
        "chains": chains,
    }


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.floating, np.integer)):
        x = float(v)
        return repr(x) if math.isfinite(x) else ("nan" if x != x else ("inf" if x > 0 else "-inf"))
    if isinstance(v, str):
        # JSON string escapes are valid TOML basic strings; TOML also forbids a raw DEL (U+007F)
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _toml_key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else json.dumps(k)


def dumps(platform: Platform) -> str:
    """The platform as ``vibmodel/1`` TOML text in design.md's layout (floats written with ``repr``,
    so values round-trip exactly)."""
    doc = to_dict(platform)
    out = [f"schema = {_toml_value(doc['schema'])}", f"name = {_toml_value(doc['name'])}",
           f"reading = {_toml_value(doc['reading'])}", "", "[body]"]
    out += [f"{k} = {_toml_value(v)}" for k, v in doc["body"].items()]
    for name, m in doc["materials"].items():
        out += ["", f"[materials.{_toml_key(name)}]"] + [f"{k} = {_toml_value(v)}" for k, v in m.items()]
    for c in doc["chains"]:
        out += ["", "[[chains]]", f"name = {_toml_value(c['name'])}", f"rigid = {_toml_value(c['rigid'])}"]
        for key in ("joints", "bars"):
            out.append(f"{key} = [")
            out += [f"  {_toml_value(item)}," for item in c[key]]
            out.append("]")
    return "\n".join(out) + "\n"


def save(platform: Platform, path: str | os.PathLike[str]) -> Path:
    """Write the platform file atomically; returns the path."""
    return atomic_write_text(path, dumps(platform))
