r"""Parameter sweeps: eigenpulsations against one (or several linked) parameters (method.md §10).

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

Numeric paths run through the batched kernel (:mod:`vibmodel.analysis.batched`, no Python loop per
configuration); ``chains[i].rigid`` changes the structure and is solved configuration by
configuration with :func:`vibmodel.analysis.modes.modes`. Work is cut into chunks that any
:class:`concurrent.futures.Executor` (threads, processes, ``distributed.Client.get_executor()``)
can run; results do not depend on the executor.
"""
from __future__ import annotations

import io
import math
import re
from concurrent.futures import as_completed
from dataclasses import dataclass, field, replace
from typing import Callable, Mapping, Optional

import numpy as np

from ..errors import InputError
from ..mechanics.bars import Section
from . import batched

DEFAULT_CHUNK = 16384
TRACKINGS = ("sorted", "mac")

_BAR = re.compile(r"^chains\[(\d+|\*)\]\.bars\[(\d+|\*)\]\.(section\.(?:circle|A|Ix|Iy|Iz)|stiffness_length)$")
_RIGID = re.compile(r"^chains\[(\d+|\*)\]\.rigid$")
_MATERIAL = re.compile(r"^materials\.([^.\[\]]+)\.(E|G)$")
_INERTIA = re.compile(r"^body\.inertia\[([0-2]|\*)\]$")
_CENTRE = re.compile(r"^body\.centre\[([0-2])\]$")

KNOWN_PATHS = ("chains[i].bars[j].section.circle", "chains[i].bars[j].section.A|Ix|Iy|Iz",
               "chains[i].bars[j].stiffness_length", "materials.<name>.E", "materials.<name>.G",
               "body.mass", "body.inertia[k]", "body.centre[k]", "chains[i].rigid", "geometry.scale")


# ------------------------------------------------------------------------------------------ paths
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
    bars: tuple = ()
    index: tuple = ()
    factor: float = 1.0

    @property
    def structural(self) -> bool:
        """Whether the path changes the structure (then configurations are solved one by one)."""
        return self.kind == "rigid"

    @property
    def positive(self) -> bool:
        """Whether values must be > 0."""
        return self.kind not in ("centre", "rigid")


def _indices(token: str, n: int, what: str, path: str) -> tuple:
    if token == "*":
        return tuple(range(n))
    i = int(token)
    if i >= n:
        raise InputError(path, f"{what} index {i} out of range ({n} {what}s)")
    return (i,)


def resolve(platform, path: str, factor: float = 1.0) -> Target:
    """Resolve a parameter path against ``platform``; raises :class:`InputError` naming the path."""
    if not isinstance(path, str):
        raise InputError("parameter", f"must be a string path, got {path!r}")
    if not (np.isfinite(factor) and factor != 0):
        raise InputError(path, f"factor must be finite and non-zero, got {factor}")
    p = path.strip()
    nch = len(platform.chains)
    if m := _BAR.match(p):
        chains = _indices(m.group(1), nch, "chain", p)
        kind = m.group(3).removeprefix("section.")
        pairs = []
        for ci in chains:
            nb = len(platform.chains[ci].bars)
            for bi in _indices(m.group(2), nb, "bar", p):
                bar = platform.chains[ci].bars[bi]
                if kind != "stiffness_length" and (bar.rigid or bar.section is None):
                    raise InputError(p, f"chains[{ci}].bars[{bi}] is a rigid bar: it has no section")
                pairs.append((ci, bi))
        return Target(p, kind, tuple(pairs), (), float(factor))
    if m := _RIGID.match(p):
        return Target(p, "rigid", (), _indices(m.group(1), nch, "chain", p), float(factor))
    if m := _MATERIAL.match(p):
        name = m.group(1)
        pairs = tuple((ci, bi) for ci, c in enumerate(platform.chains) for bi, b in enumerate(c.bars)
                      if b.material is not None and b.material.name == name)
        if not pairs:
            names = sorted({b.material.name for c in platform.chains for b in c.bars if b.material is not None})
            raise InputError(p, f"no bar uses material {name!r}; materials: {names}")
        return Target(p, m.group(2), pairs, (), float(factor))
    if p == "body.mass":
        return Target(p, "mass", factor=float(factor))
    if m := _INERTIA.match(p):
        return Target(p, "inertia", (), (0, 1, 2) if m.group(1) == "*" else (int(m.group(1)),), float(factor))
    if m := _CENTRE.match(p):
        return Target(p, "centre", (), (int(m.group(1)),), float(factor))
    if p == "geometry.scale":
        return Target(p, "scale", factor=float(factor))
    raise InputError(p, f"unknown parameter path; expected one of {', '.join(KNOWN_PATHS)}")


def resolve_all(platform, parameter) -> tuple:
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


def as_values(values, name: str = "values") -> np.ndarray:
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
def _replace_bars(platform, pairs, fn):
    todo = {}
    for ci, bi in pairs:
        todo.setdefault(ci, set()).add(bi)
    chains = list(platform.chains)
    for ci, bis in todo.items():
        c = chains[ci]
        bars = tuple(fn(b) if k in bis else b for k, b in enumerate(c.bars))
        chains[ci] = replace(c, bars=bars)
    return replace(platform, chains=tuple(chains))


def apply_value(platform, target: Target, value: float, keep_poisson: bool = False,
                scale_inertia: bool = False):
    """A new :class:`~vibmodel.mechanics.platform.Platform` with ``target`` set to ``factor × value``.

    Pure: frozen dataclasses are rebuilt with :func:`dataclasses.replace`, nothing is mutated.
    """
    v = float(target.factor * value)
    k = target.kind
    if k == "circle":
        return _replace_bars(platform, target.bars,
                             lambda b: replace(b, section=replace(Section.circle(v), y=b.section.y)))
    if k in ("A", "Ix", "Iy", "Iz"):
        return _replace_bars(platform, target.bars,
                             lambda b: replace(b, section=replace(b.section, **{k: v}, shape=("explicit",))))
    if k == "stiffness_length":
        return _replace_bars(platform, target.bars, lambda b: replace(b, stiffness_length=v))
    if k in ("E", "G"):
        other = "G" if k == "E" else "E"

        def setmod(b):
            m = b.material
            upd = {k: v}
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
        def sc(p):
            return tuple(float(v * x) for x in p)

        def scale_bar(b):
            return replace(b, start=sc(b.start), end=sc(b.end),
                           stiffness_length=None if b.stiffness_length is None else v * b.stiffness_length)
        chains = tuple(replace(c, bars=tuple(scale_bar(b) for b in c.bars),
                               joints=tuple(replace(j, at=sc(j.at)) for j in c.joints)) for c in platform.chains)
        J = np.asarray(body.inertia, dtype=float) * v**2
        return replace(platform, chains=chains,
                       body=replace(body, centre=sc(body.centre), inertia=tuple(map(tuple, J))))
    raise InputError(target.path, f"cannot apply parameter kind {k!r}")  # pragma: no cover


def apply_values_state(state: batched.State, kernel: batched.Kernel, target: Target, values,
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


# ----------------------------------------------------------------------------------- execution
def run_chunks(fn: Callable, tasks: list, executor=None, progress: Optional[Callable] = None) -> list:
    """Run ``fn(*task)`` for every task, on ``executor`` if given; results in task order.

    ``progress(done, total)`` is called in the calling process after each finished task.
    """
    total = len(tasks)
    if executor is None:
        out = []
        for i, t in enumerate(tasks):
            out.append(fn(*t))
            if progress:
                progress(i + 1, total)
        return out
    futures = [executor.submit(fn, *t) for t in tasks]
    if progress:
        for i, _ in enumerate(as_completed(futures)):
            progress(i + 1, total)
    return [f.result() for f in futures]


def _chunks(n: int, size: int):
    size = max(1, int(size))
    return [(a, min(a + size, n)) for a in range(0, n, size)]


def batched_chunk(kernel, base, targets, values, keep_poisson, scale_inertia, vectors):
    """Worker: eigenpulsations (and optionally shapes, ηM) of one chunk of sweep values."""
    st = base
    for t in targets:
        st = apply_values_state(st, kernel, t, values, keep_poisson, scale_inertia)
    if st.size != len(values):
        st = st.broadcast(len(values))
    return batched.eigenpulsations(kernel, st, vectors=vectors)


def loop_chunk(platform, targets, values, keep_poisson, scale_inertia, vectors):
    """Worker: one configuration at a time through ``Platform.model().modes()`` (the reference path)."""
    ps, shapes, masses = [], [], []
    for v in values:
        p = platform
        for t in targets:
            p = apply_value(p, t, v, keep_poisson, scale_inertia)
        model = p.model()
        md = model.modes()
        ps.append(md.eigenpulsations)
        shapes.append(md.shapes_delta)
        masses.append(model.eta_M)
    return (ps, shapes, masses) if vectors else ps


# ------------------------------------------------------------------------------------ tracking
def mac_order(shapes: np.ndarray, eta_M: np.ndarray):
    r"""Order modes along a sweep by shape continuity (modal assurance criterion w.r.t. the mass).

    ``MAC_ab = (φ_aᵀ ηM φ_b)² / ((φ_aᵀ ηM φ_a)(φ_bᵀ ηM φ_b))`` between the modes of consecutive
    values; the assignment maximising the total MAC (Hungarian algorithm) links them.

    Parameters
    ----------
    shapes : ndarray (N, 6, n)
        Mode shapes as platform displacements, in the sorted (descending) order of each row.
    eta_M : ndarray (N, 6, 6)

    Returns
    -------
    order : ndarray (N, n) of int
        ``tracked[i, j] = sorted[i, order[i, j]]``; row 0 is the identity.
    mac : ndarray (N − 1, n)
        MAC of each tracked mode between value ``i`` and ``i + 1``.
    """
    from scipy.optimize import linear_sum_assignment
    N, _, n = shapes.shape
    order = np.zeros((N, n), dtype=int)
    order[0] = np.arange(n)
    macs = np.ones((max(N - 1, 0), n))
    if N < 2:
        return order, macs
    a, b, M = shapes[:-1], shapes[1:], eta_M[1:]
    Mb = M @ b
    cross = np.einsum("nia,nib->nab", a, Mb)
    na = np.einsum("nia,nij,nja->na", a, M, a)
    nb = np.einsum("nia,nia->na", b, Mb)
    mac = cross**2 / (na[:, :, None] * nb[:, None, :])
    for i in range(N - 1):
        r, c = linear_sum_assignment(-mac[i])
        perm = np.empty(n, dtype=int)
        perm[r] = c
        order[i + 1] = perm[order[i]]
        macs[i] = mac[i][order[i], order[i + 1]]
    return order, macs


# --------------------------------------------------------------------------------------- result
_STYLES = ("-", "--", ":", "-.")
_MARKERS = ("o", "s", "^", "v", "D", "x", "P", "*")


@dataclass(frozen=True)
class Sweep:
    """Eigenpulsations along a parameter sweep (result of :func:`sweep`).

    Attributes
    ----------
    parameter : str
        The (first) parameter path.
    values : ndarray (n_values,)
        Swept values (SI units of the path).
    eigenpulsations : ndarray (n_values, n_modes)
        1/s, descending in every row (as ``modes()``, as the paper plots them); NaN pads rows of a
        structural sweep with fewer modes.
    order : ndarray (n_values, n_modes) of int
        Tracking permutation: ``tracked[i, j] = eigenpulsations[i, order[i, j]]``.
    tracking : str
        ``"sorted"`` (``order`` is the identity) or ``"mac"`` (shape continuity).
    situation, reading, platform_name : str
    factors : dict
        ``{path: factor}``: linked paths receive ``factor × value``.
    label : str
        Axis label of the parameter.
    mac : ndarray (n_values − 1, n_modes) or None
        MAC of each tracked mode between consecutive values (``"mac"`` tracking).
    method : str
        ``"batched"`` or ``"loop"``.
    """

    parameter: str
    values: np.ndarray
    eigenpulsations: np.ndarray
    order: np.ndarray
    tracking: str = "sorted"
    situation: str = ""
    reading: str = ""
    platform_name: str = ""
    factors: dict = field(default_factory=dict)
    label: str = ""
    mac: Optional[np.ndarray] = None
    method: str = "batched"

    @property
    def n_modes(self) -> int:
        """Number of eigenpulsations per value."""
        return int(self.eigenpulsations.shape[1])

    @property
    def tracked(self) -> np.ndarray:
        """Eigenpulsations re-ordered so that column ``j`` follows one mode (1/s)."""
        return np.take_along_axis(self.eigenpulsations, self.order, axis=1)

    @property
    def frequencies(self) -> np.ndarray:
        """Frequencies ``p / 2π`` (Hz), sorted like :attr:`eigenpulsations`."""
        return self.eigenpulsations / (2 * np.pi)

    def to_dict(self) -> dict:
        """JSON-ready dictionary (metadata and data; NaN written as ``None``)."""
        def lst(a):
            return [[None if not np.isfinite(x) else float(x) for x in row] for row in a]
        return {
            "parameter": self.parameter,
            "factors": {k: float(v) for k, v in self.factors.items()},
            "label": self.label or self.parameter,
            "values": [float(v) for v in self.values],
            "eigenpulsations": lst(self.eigenpulsations),
            "tracked": lst(self.tracked),
            "order": self.order.tolist(),
            "tracking": self.tracking,
            "min_mac": None if self.mac is None or self.mac.size == 0 else float(np.min(self.mac)),
            "n_values": int(self.values.size),
            "n_modes": self.n_modes,
            "units": {"values": _unit(self.parameter), "eigenpulsations": "1/s"},
            "situation": self.situation,
            "reading": self.reading,
            "platform": self.platform_name,
            "method": self.method,
        }

    def to_csv(self, tracked: bool = False) -> str:
        """CSV text: the parameter value, then ``p1 … pn`` (1/s; sorted, or tracked)."""
        y = self.tracked if tracked else self.eigenpulsations
        buf = io.StringIO()
        head = [self.parameter] + [f"p{j + 1}" for j in range(self.n_modes)]
        buf.write(",".join(head) + "\n")
        for x, row in zip(self.values, y):
            buf.write(",".join([repr(float(x))] + ["" if not np.isfinite(v) else repr(float(v)) for v in row]) + "\n")
        return buf.getvalue()

    def plot(self, ax=None, tracked: Optional[bool] = None, logx: Optional[bool] = None,
             logy: Optional[bool] = None, legend: bool = True):
        """Curves coloured by mode index (C0, C1, …), distinct line styles and staggered markers
        so that degenerate (overlapping) curves stay visible; returns the matplotlib Axes."""
        import matplotlib.pyplot as plt
        if ax is None:
            _, ax = plt.subplots()
        if tracked is None:
            tracked = self.tracking == "mac"
        y = self.tracked if tracked else self.eigenpulsations
        x = self.values
        n_pts = len(x)
        step = max(1, n_pts // 12)
        for j in range(self.n_modes):
            off = (j * step) // max(1, self.n_modes)
            ax.plot(x, y[:, j], color=f"C{j}", linestyle=_STYLES[j % 4], marker=_MARKERS[j % len(_MARKERS)],
                    markevery=(off, step), markersize=4, linewidth=1.4,
                    label=(f"mode {j + 1}" if tracked else f"p{j + 1}"))
        pos = np.all(x > 0)
        if logx if logx is not None else (pos and x.max() / x.min() >= 20):
            ax.set_xscale("log")
        yy = y[np.isfinite(y) & (y > 0)]
        if logy if logy is not None else (yy.size and yy.max() / yy.min() >= 20):
            ax.set_yscale("log")
        ax.set_xlabel(self.label or self.parameter)
        ax.set_ylabel("eigenpulsation p (1/s)")
        ax.grid(True, which="both", alpha=0.3)
        if legend:
            ax.legend(fontsize="small")
        return ax


def _unit(path: str) -> str:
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


# ------------------------------------------------------------------------------------ sweep()
def sweep(platform, parameter, values, *, executor=None, chunk_size: int = DEFAULT_CHUNK,
          tracking: str = "sorted", keep_poisson: bool = False, scale_inertia: bool = False,
          method: str = "auto", progress: Optional[Callable] = None, label: str = "") -> Sweep:
    r"""Eigenpulsations of ``platform`` as ``parameter`` runs through ``values`` (method.md §10).

    Parameters
    ----------
    platform : Platform
        The base configuration; fields not swept keep their values.
    parameter : str or mapping
        A parameter path (see the module docstring), e.g. ``"chains[0].bars[*].section.circle"``,
        or ``{path: factor}`` for linked parameters (each path gets ``factor × value``; e.g. the
        paper's diameter families ``d2 = d3 = d1/2``).
    values : array_like
        Parameter values (SI units).
    executor : concurrent.futures.Executor, optional
        Runs the chunks (threads, processes, ``distributed.Client(...).get_executor()``); the result
        does not depend on it.
    chunk_size : int
        Configurations per chunk (memory per chunk ≈ ``chunk_size`` × 3 kB).
    tracking : {"sorted", "mac"}
        ``"sorted"``: column ``j`` is the ``j``-th largest eigenpulsation (the paper's plots);
        ``"mac"``: additionally track modes by shape continuity (:func:`mac_order`) so crossings
        are drawn right (:attr:`Sweep.tracked`).
    keep_poisson : bool
        Moduli paths scale the other modulus alike (``G = E/(2(1+ν))``, ``ν`` kept).
    scale_inertia : bool
        ``body.mass`` scales the inertia alike.
    method : {"auto", "batched", "loop"}
        ``"loop"`` solves each configuration with ``Platform.model().modes()`` (reference; used
        automatically for structural paths).
    progress : callable, optional
        ``progress(done, total)`` after each chunk.
    label : str
        Axis label (default: the path).

    Returns
    -------
    Sweep

    Raises
    ------
    InputError
        Unknown path, empty or non-finite values, values ≤ 0 where not allowed, unknown tracking.
    """
    if tracking not in TRACKINGS:
        raise InputError("tracking", f"must be one of {list(TRACKINGS)}, got {tracking!r}")
    if method not in ("auto", "batched", "loop"):
        raise InputError("method", f"must be 'auto', 'batched' or 'loop', got {method!r}")
    if int(chunk_size) < 1:
        raise InputError("chunk_size", f"must be >= 1, got {chunk_size}")
    v = as_values(values)
    targets = resolve_all(platform, parameter)
    for t in targets:
        check_values(t, v)
    structural = any(t.structural for t in targets)
    if method == "batched" and structural:
        raise InputError(targets[0].path, "structural parameter: use method='loop' (or 'auto')")
    use_loop = structural or method == "loop"
    vectors = tracking == "mac"
    ranges = _chunks(v.size, chunk_size)
    if use_loop:
        tasks = [(platform, targets, v[a:b], keep_poisson, scale_inertia, vectors) for a, b in ranges]
        parts = run_chunks(loop_chunk, tasks, executor, progress)
        rows = [r for part in parts for r in (part[0] if vectors else part)]
        n = max(len(r) for r in rows)
        p = np.full((v.size, n), np.nan)
        for i, r in enumerate(rows):
            p[i, :len(r)] = r
        if vectors:
            if any(len(r) != n for r in rows):
                raise InputError("tracking", "mac tracking needs the same number of modes at every value")
            shapes = np.array([s for part in parts for s in part[1]])
            masses = np.array([m for part in parts for m in part[2]])
        situation = platform.model().situation if not structural else "varies"
    else:
        kernel = batched.compile_kernel(platform)
        base = batched.base_state(platform)
        tasks = [(kernel, base, targets, v[a:b], keep_poisson, scale_inertia, vectors) for a, b in ranges]
        parts = run_chunks(batched_chunk, tasks, executor, progress)
        if vectors:
            p = np.concatenate([x[0] for x in parts])
            shapes = np.concatenate([x[1] for x in parts])
            masses = np.concatenate([x[2] for x in parts])
        else:
            p = np.concatenate(parts)
        situation = platform.model().situation
    if vectors:
        order, mac = mac_order(shapes, masses)
    else:
        order, mac = np.broadcast_to(np.arange(p.shape[1]), p.shape).copy(), None
    for a in (v, p, order):
        a.setflags(write=False)
    return Sweep(parameter=targets[0].path, values=v, eigenpulsations=p, order=order, tracking=tracking,
                 situation=situation, reading=platform.reading, platform_name=platform.name,
                 factors={t.path: t.factor for t in targets}, label=label, mac=mac,
                 method="loop" if use_loop else "batched")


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
