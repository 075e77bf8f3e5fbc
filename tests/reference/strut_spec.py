"""Plain-data description of a platform for the strut reference (:mod:`strut_fe`), read from a
``vibmodel/1`` document (the dict ``tomllib`` gives) without importing vibmodel.

Every direction is a unit 3-vector in the global axes OXYZ (m, rad, kg, Pa, SI throughout).
A joint is described by its released freedoms: a list of ``("r", a)`` (a rotation about the unit axis
``a`` through the joint point ``at``) and ``("t", a)`` (a translation along ``a``), in the order of the
joint's coordinates in the file format (docs/file-format, issue 25):

- spherical ``theta_x, theta_y, theta_z`` about its ``axes`` or X, Y, Z;
- universal ``theta_1, theta_2`` about ``axes[0]``, ``axes[1]``;
- revolute ``theta``, prismatic ``delta``, cylindrical ``theta, delta`` (its ``axis``);
- planar ``theta_n, delta_1, delta_2``: the frame built from the ``normal`` as x, y = e_Z x x
  (e_Y projected when x is parallel to e_Z), z = x X y; rotation about x, translations along y, z;
- flexure ``theta_x theta_y theta_z delta_x delta_y delta_z`` in its frame (``axes = []``: X, Y, Z;
  ``[a1]`` or ``[a1, y_hint]``: the frame built from a1 as x and the hint as for a bar's y);
- clamped: none.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, replace

import numpy as np

from .frame_fe import section_properties

__all__ = ["BarSpec", "JointSpec", "ChainSpec", "PlatformSpec", "frame", "spec_from_doc",
           "spec_from_toml", "massless", "joint_spring"]


def frame(x, y_hint=None) -> np.ndarray:
    """Rows ``x, y, z`` of a right-handed frame with first axis along ``x``.

    ``y`` is ``y_hint`` projected orthogonal to ``x``, else ``e_Z x x`` normalised, else (``x``
    parallel to ``e_Z``) ``e_Y`` projected; ``z = x X y``.
    """
    x = np.asarray(x, float)
    x = x / np.linalg.norm(x)
    if y_hint is not None:
        h = np.asarray(y_hint, float)
        y = h - (h @ x) * x
        if np.linalg.norm(y) < 1e-12 * np.linalg.norm(h):
            raise ValueError(f"local y hint {h.tolist()} is parallel to {x.tolist()}")
    else:
        y = np.array([-x[1], x[0], 0.0])
        if np.linalg.norm(y) < 1e-12:
            y = np.array([0.0, 1.0, 0.0]) - x[1] * x
    y = y / np.linalg.norm(y)
    return np.vstack([x, y, np.cross(x, y)])


@dataclass(frozen=True)
class BarSpec:
    """A straight bar ``start`` (body side) -> ``end`` (base side), m.

    ``E``, ``G`` Pa; ``A`` m^2; ``Ix`` torsion constant, ``Iy``/``Iz`` second moments about the local
    y/z axes, m^4; ``rho`` kg/m^3; ``axes`` rows x, y, z of the local frame; ``rigid``: no compliance,
    no mass; ``stiffness_length``: length used by the stiffness of a massless bar (m) or None.
    """

    start: np.ndarray
    end: np.ndarray
    E: float = 0.0
    G: float = 0.0
    A: float = 0.0
    Ix: float = 0.0
    Iy: float = 0.0
    Iz: float = 0.0
    rho: float = 0.0
    axes: np.ndarray | None = None
    rigid: bool = False
    stiffness_length: float | None = None

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.end - self.start))


@dataclass(frozen=True)
class JointSpec:
    """A joint: its point ``at`` (m), released freedoms ``freedoms`` (list of ``("r"|"t", unit axis)``),
    spring ``K`` and damper ``C`` matrices on its coordinates (N.m/rad, N/m; N.m.s/rad, N.s/m)."""

    kind: str
    at: np.ndarray
    freedoms: tuple
    K: np.ndarray
    C: np.ndarray


@dataclass(frozen=True)
class ChainSpec:
    """A chain: bars from the body to the base, its boundary points ``points`` (len bars + 1) and
    the joints at each point (``joints[i]`` is a tuple of :class:`JointSpec`)."""

    name: str
    bars: tuple
    points: tuple
    joints: tuple


@dataclass(frozen=True)
class PlatformSpec:
    """The rigid body (mass kg, central inertia kg.m^2 in OXYZ, centre m) and its chains."""

    mass: float
    inertia: np.ndarray
    centre: np.ndarray
    chains: tuple

    @property
    def length_scale(self) -> float:
        pts = [p for c in self.chains for p in c.points] + [self.centre]
        lc = max(float(np.linalg.norm(p)) for p in pts)
        lc = max([lc] + [b.length for c in self.chains for b in c.bars])
        return lc if lc > 0 else 1.0


def _vec(v) -> np.ndarray:
    a = np.asarray(v, float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"expected 3 finite numbers, got {v!r}")
    return a


def _unit(v) -> np.ndarray:
    a = _vec(v)
    return a / np.linalg.norm(a)


def _freedoms(j: dict) -> tuple:
    t = j["type"]
    if t == "spherical":
        axes = [_unit(a) for a in j.get("axes", [])] or list(np.eye(3))
        return tuple(("r", a) for a in axes)
    if t == "universal":
        return tuple(("r", _unit(a)) for a in j["axes"])
    if t == "revolute":
        return (("r", _unit(j["axis"])),)
    if t == "prismatic":
        return (("t", _unit(j["axis"])),)
    if t == "cylindrical":
        a = _unit(j["axis"])
        return (("r", a), ("t", a))
    if t == "planar":
        f = frame(j["normal"])
        return (("r", f[0]), ("t", f[1]), ("t", f[2]))
    if t == "flexure":
        axes = j.get("axes", [])
        f = np.eye(3) if not axes else frame(axes[0], axes[1] if len(axes) > 1 else None)
        return tuple(("r", a) for a in f) + tuple(("t", a) for a in f)
    if t == "clamped":
        return ()
    raise ValueError(f"unknown joint type {t!r}")


def joint_spring(value, n: int) -> np.ndarray:
    """(n, n) matrix of a ``stiffness``/``damping`` field: None -> 0, number -> v I, n numbers ->
    diag, n x n -> the matrix (symmetrised)."""
    if value is None:
        return np.zeros((n, n))
    a = np.asarray(value, float)
    if a.ndim == 0:
        return float(a) * np.eye(n)
    if a.shape == (n,):
        return np.diag(a)
    if a.shape == (n, n):
        return 0.5 * (a + a.T)
    raise ValueError(f"joint stiffness/damping of shape {a.shape} for {n} freedoms")


def _joint(j: dict) -> JointSpec:
    fr = _freedoms(j)
    return JointSpec(j["type"], _vec(j["at"]), fr, joint_spring(j.get("stiffness"), len(fr)),
                     joint_spring(j.get("damping"), len(fr)))


def _bar(b: dict, materials: dict, rigid: bool) -> BarSpec:
    p0, p1 = _vec(b["from"]), _vec(b["to"])
    sec = b.get("section")
    hint = sec.get("y") if isinstance(sec, dict) else None
    axes = frame(p1 - p0, hint)
    if rigid or b.get("rigid", False):
        return BarSpec(p0, p1, axes=axes, rigid=True)
    mat = materials[b["material"]]
    props = section_properties(sec)
    rho = float(mat.get("density", 0.0))
    Ls = b.get("stiffness_length")
    if Ls is not None and rho > 0:
        raise ValueError("stiffness_length cannot be combined with a material density")
    return BarSpec(p0, p1, float(mat["E"]), float(mat["G"]), props["A"], props["Ix"], props["Iy"],
                   props["Iz"], rho, axes, False, None if Ls is None else float(Ls))


def _chain(c: dict, materials: dict, index: int) -> ChainSpec:
    rigid = bool(c.get("rigid", False))
    bars = tuple(_bar(b, materials, rigid) for b in c["bars"])
    pts = [bars[0].start] + [b.end for b in bars]
    for i in range(1, len(bars)):
        if np.linalg.norm(bars[i].start - bars[i - 1].end) > 1e-9 * max(1.0, np.linalg.norm(bars[i].start)):
            raise ValueError(f"chains[{index}].bars[{i}].from does not meet the previous bar's end")
    groups: list[list[JointSpec]] = [[] for _ in pts]
    for j in c.get("joints", []):
        js = _joint(j)
        d = [float(np.linalg.norm(js.at - p)) for p in pts]
        groups[int(np.argmin(d))].append(js)          # argmin: the first (body-side) of equal distances
    return ChainSpec(c.get("name", f"chain{index}"), bars, tuple(pts), tuple(tuple(g) for g in groups))


def spec_from_doc(doc: dict) -> PlatformSpec:
    """:class:`PlatformSpec` of a parsed ``vibmodel/1`` document."""
    body = doc["body"]
    J = np.asarray(body["inertia"], float)
    J = np.diag(J) if J.shape == (3,) else 0.5 * (J + J.T)
    materials = doc.get("materials", {})
    chains = tuple(_chain(c, materials, i) for i, c in enumerate(doc["chains"]))
    return PlatformSpec(float(body["mass"]), J, _vec(body.get("centre", [0.0, 0.0, 0.0])), chains)


def spec_from_toml(text: str) -> PlatformSpec:
    """:class:`PlatformSpec` of a platform file's text."""
    return spec_from_doc(tomllib.loads(text))


def massless(spec: PlatformSpec) -> PlatformSpec:
    """The same platform with every bar's density set to 0 (the paper's massless bars)."""
    chains = tuple(replace(c, bars=tuple(replace(b, rho=0.0) for b in c.bars)) for c in spec.chains)
    return replace(spec, chains=chains)

