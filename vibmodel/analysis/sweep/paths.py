r"""Parameter paths of a sweep: which field of the platform a value sets, and setting it (pure).

The paths are those of the one grammar, :mod:`vibmodel.system.paths` (its table lists them and their
units); a sweep varies one number, so the vector paths (``section.tube``, ``body.inertia``,
``body.centre``) and the FMU's ``damping.*`` are refused there. Of the sweep-only paths,
``geometry.scale`` is not a file field: it scales the whole platform (points, stiffness lengths,
centre; inertia by ``s²`` at fixed mass), which is how the paper's length ``l`` acts
(``A_1 = (l/2, 0, 0)``, ``J ∝ m l²``); ``chains[i].rigid`` (0 or 1) changes the structure, so it is
solved one configuration at a time, as are the joint springs, dashpots and material densities (the
batched kernel holds the bars' stiffness, the body and the scale only). Options: ``keep_poisson``
scales ``G`` with ``E`` (and ``E`` with ``G``), i.e. ``G = E/(2(1+ν))`` with ``ν`` from the data;
``scale_inertia`` scales the inertia with the mass (fixed radii of gyration, as in the paper's
``J = m l²/32``).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ...errors import InputError
from ...mechanics.bars import Bar, Material, Section
from ...mechanics.joints import Joint
from ...mechanics.platform import Platform
from ...system.paths import KNOWN, QUANTITIES, resolve_path
from ...system.paths import path_unit as path_unit
from .. import batched

#: the path forms (:data:`vibmodel.system.paths.KNOWN`)
KNOWN_PATHS = KNOWN
#: kinds the batched kernel varies (the others are solved one configuration at a time)
BATCHED_KINDS = frozenset({"circle", "A", "Ix", "Iy", "Iz", "stiffness_length", "E", "G", "mass", "inertia",
                           "centre", "scale"})


@dataclass(frozen=True)
class Target:
    """A resolved parameter path.

    Attributes
    ----------
    path : str
        The path as given.
    kind : str
        A kind of :data:`vibmodel.system.paths.QUANTITIES` a sweep varies: ``"circle"``, ``"A"``,
        ``"Ix"``, ``"Iy"``, ``"Iz"``, ``"stiffness_length"``, ``"E"``, ``"G"``, ``"density"``,
        ``"joint_stiffness"``, ``"joint_damping"``, ``"mass"``, ``"inertia"``, ``"centre"``,
        ``"rigid"`` or ``"scale"``.
    bars : tuple of (int, int)
        ``(chain, bar)`` pairs addressed (bar and material paths).
    index : tuple of int
        Components (inertia, centre, a joint freedom) or chain indices (rigid).
    factor : float
        The value applied is ``factor × swept value`` (linked parameters).
    joints : tuple of (int, int)
        ``(chain, joint)`` pairs addressed (joint paths).
    unit : str
        SI unit of the values (FMI syntax).
    """

    path: str
    kind: str
    bars: tuple[tuple[int, int], ...] = ()
    index: tuple[int, ...] = ()
    factor: float = 1.0
    joints: tuple[tuple[int, int], ...] = ()
    unit: str = ""

    @property
    def structural(self) -> bool:
        """Whether the path changes the structure (then configurations are solved one by one)."""
        return self.kind == "rigid"

    @property
    def batchable(self) -> bool:
        """Whether the batched kernel can vary it (else configurations are solved one by one)."""
        return self.kind in BATCHED_KINDS

    @property
    def rule(self) -> str:
        """``"positive"``, ``"nonnegative"``, ``"finite"`` or ``"binary"``: the admissible values."""
        return QUANTITIES[self.kind][1]

    @property
    def positive(self) -> bool:
        """Whether values must be > 0."""
        return self.rule == "positive"


def resolve(platform: Platform, path: str, factor: float = 1.0) -> Target:
    """Resolve a parameter path against ``platform``; raises :class:`InputError` naming the path."""
    address = resolve_path(platform, path, "sweep")
    if not (np.isfinite(factor) and factor != 0):
        raise InputError(address.path, f"factor must be finite and non-zero, got {factor}")
    index = address.chains if address.kind == "rigid" else address.index
    return Target(address.path, address.kind, address.bars, index, float(factor), address.joints, address.unit)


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
    if target.rule == "nonnegative" and np.any(v < 0):
        raise InputError(target.path, f"must be >= 0, got {v[v < 0][0]:g}")
    if target.rule == "binary" and not np.all((v == 0) | (v == 1)):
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


def _replace_joints(platform: Platform, pairs: Iterable[tuple[int, int]], fn: Callable[[Joint], Joint]) -> Platform:
    chains = list(platform.chains)
    for ci, ji in pairs:
        c = chains[ci]
        chains[ci] = replace(c, joints=tuple(fn(j) if k == ji else j for k, j in enumerate(c.joints)))
    return replace(platform, chains=tuple(chains))


def _bar_setter(kind: str, v: float, keep_poisson: bool) -> Callable[[Bar], Bar]:
    """The function setting field ``kind`` of one elastic bar to ``v``."""
    if kind == "circle":
        return lambda b: replace(b, section=replace(Section.circle(v), y=_elastic(b)[1].y))
    if kind in ("A", "Ix", "Iy", "Iz"):
        explicit: dict[str, Any] = {kind: v, "shape": ("explicit",)}
        return lambda b: replace(b, section=replace(_elastic(b)[1], **explicit))
    if kind == "stiffness_length":
        return lambda b: replace(b, stiffness_length=v)
    if kind == "density":
        return lambda b: replace(b, material=replace(_elastic(b)[0], density=v))
    other = "G" if kind == "E" else "E"

    def setmod(b: Bar) -> Bar:
        m = _elastic(b)[0]
        upd: dict[str, Any] = {kind: v}
        if keep_poisson:
            upd[other] = getattr(m, other) * v / getattr(m, kind)
        return replace(b, material=replace(m, **upd))
    return setmod


def _joint_setter(kind: str, index: tuple[int, ...], v: float) -> Callable[[Joint], Joint]:
    """The function setting a joint's springs (or dashpots): one number on every freedom (``index``
    empty), or entry ``index[0]`` of one number per freedom."""
    field = kind.removeprefix("joint_")

    def values(j: Joint) -> tuple[float, ...]:
        if not index:
            return (v,)
        n = len(j.coordinate_labels())
        old = getattr(j, field)
        entries = [float(old[0])] * n if len(old) == 1 else [float(x) for x in old] or [0.0] * n
        entries[index[0]] = v
        return tuple(entries)

    def setter(j: Joint) -> Joint:
        return replace(j, stiffness=values(j)) if field == "stiffness" else replace(j, damping=values(j))
    return setter


def _scaled(platform: Platform, v: float) -> Platform:
    """The whole platform scaled by ``v`` (points, stiffness lengths, centre; inertia by ``v²``)."""
    def sc(p: Sequence[float]) -> tuple[float, ...]:
        return tuple(float(v * x) for x in p)

    def scale_bar(b: Bar) -> Bar:
        return replace(b, start=sc(b.start), end=sc(b.end),
                       stiffness_length=None if b.stiffness_length is None else v * b.stiffness_length)
    body = platform.body
    chains = tuple(replace(c, bars=tuple(scale_bar(b) for b in c.bars),
                           joints=tuple(replace(j, at=sc(j.at)) for j in c.joints)) for c in platform.chains)
    J = np.asarray(body.inertia, dtype=float) * v**2
    return replace(platform, chains=chains, body=replace(body, centre=sc(body.centre), inertia=tuple(map(tuple, J))))


def _body_set(platform: Platform, target: Target, v: float, scale_inertia: bool) -> Platform:
    """``platform`` with its body's mass, a diagonal inertia entry or a centre coordinate set to ``v``."""
    body = platform.body
    if target.kind == "mass":
        J = np.asarray(body.inertia, dtype=float) * (v / body.mass if scale_inertia else 1.0)
        return replace(platform, body=replace(body, mass=v, inertia=tuple(map(tuple, J))))
    if target.kind == "inertia":
        J = np.array(body.inertia, dtype=float)
        for i in target.index:
            J[i, i] = v
        return replace(platform, body=replace(body, inertia=tuple(map(tuple, J))))
    c = list(body.centre)
    c[target.index[0]] = v
    return replace(platform, body=replace(body, centre=tuple(map(float, c))))


def apply_value(platform: Platform, target: Target, value: float, keep_poisson: bool = False,
                scale_inertia: bool = False) -> Platform:
    """A new :class:`~vibmodel.mechanics.platform.Platform` with ``target`` set to ``factor × value``.

    Pure: frozen dataclasses are rebuilt with :func:`dataclasses.replace`, nothing is mutated.
    """
    v = float(target.factor * value)
    k = target.kind
    if target.bars:
        return _replace_bars(platform, target.bars, _bar_setter(k, v, keep_poisson))
    if target.joints:
        return _replace_joints(platform, target.joints, _joint_setter(k, target.index, v))
    if k in ("mass", "inertia", "centre"):
        return _body_set(platform, target, v, scale_inertia)
    if k == "rigid":
        chains = tuple(replace(c, rigid=bool(v)) if i in target.index else c for i, c in enumerate(platform.chains))
        return replace(platform, chains=chains)
    if k == "scale":
        return _scaled(platform, v)
    raise InputError(target.path, f"cannot apply parameter kind {k!r}")  # pragma: no cover


def _bar_columns(st: batched.State, kind: str, cols: np.ndarray, col: np.ndarray, keep_poisson: bool) -> dict:
    """The stacked bar properties ``kind`` sets, columns ``cols`` replaced by ``col`` (N × 1)."""
    upd: dict[str, Any]
    if kind == "circle":
        upd = dict(A=np.pi * col**2 / 4, Ix=np.pi * col**4 / 32, Iy=np.pi * col**4 / 64, Iz=np.pi * col**4 / 64)
    elif kind == "stiffness_length":
        upd = dict(L=col)
    else:
        upd = {kind: col}
    if kind in ("E", "G") and keep_poisson:
        other = "G" if kind == "E" else "E"
        upd[other] = getattr(st, other)[:, cols] * col / getattr(st, kind)[:, cols]
    new = {}
    for name, val in upd.items():
        arr = np.array(getattr(st, name), dtype=float)
        arr[:, cols] = val
        new[name] = arr
    return new


def _body_columns(st: batched.State, target: Target, v: np.ndarray, scale_inertia: bool) -> dict:
    """The stacked body fields (and the scale) ``target`` sets to ``v``."""
    k = target.kind
    if k == "scale":
        return dict(scale=st.scale * v, L=st.L * v[:, None], centre=st.centre * v[:, None],
                    inertia=st.inertia * (v**2)[:, None, None])
    if k == "mass":
        return dict(mass=v.copy(), inertia=st.inertia * (v / st.mass)[:, None, None]) if scale_inertia \
            else dict(mass=v.copy())
    if k == "inertia":
        J = np.array(st.inertia, dtype=float)
        for i in target.index:
            J[:, i, i] = v
        return dict(inertia=J)
    c = np.array(st.centre, dtype=float)
    c[:, target.index[0]] = v
    return dict(centre=c)


def apply_values_state(state: batched.State, kernel: batched.Kernel, target: Target, values: ArrayLike,
                       keep_poisson: bool = False, scale_inertia: bool = False) -> batched.State:
    """Stacked counterpart of :func:`apply_value`: ``N`` values → a :class:`~batched.State` of size N."""
    if target.structural:
        raise InputError(target.path, "structural parameter: cannot be batched")
    if not target.batchable:
        raise InputError(target.path, "is solved one configuration at a time (the batched kernel holds the bars' "
                                      "stiffness, the body and the scale): cannot be batched")
    v = target.factor * np.asarray(values, dtype=float).reshape(-1)
    n = v.size
    st = state.broadcast(max(n, state.size)) if state.size in (1, n) else state
    if target.bars:
        cols = np.array([kernel.bar_index.index(pb) for pb in target.bars], dtype=int)
        return replace(st, **_bar_columns(st, target.kind, cols, v[:, None], keep_poisson))
    return replace(st, **_body_columns(st, target, v, scale_inertia))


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
