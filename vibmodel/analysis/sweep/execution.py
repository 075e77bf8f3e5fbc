r"""Running a sweep: chunks of values through the batched kernel or one by one, on any executor.

Numeric paths run through the batched kernel (:mod:`vibmodel.analysis.batched`, no Python loop per
configuration); ``chains[i].rigid`` changes the structure and is solved configuration by
configuration with ``Platform.model().modes()``, as are the joint springs and dashpots and the
material densities (the kernel holds the bars' stiffness, the body and the scale). Work is cut into chunks that any
:class:`concurrent.futures.Executor` (threads, processes, ``distributed.Client.get_executor()``)
can run; results do not depend on the executor.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, as_completed
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ...errors import InputError
from ...mechanics.platform import Platform
from .. import batched
from .paths import Target, apply_value, apply_values_state, as_values, check_values, resolve_all
from .result import Sweep
from .tracking import TRACKINGS, mac_order

#: configurations per chunk: 4096 keeps a chunk's stacked 6×6 matrices (~1.2 MB each) in cache; measured
#: 1.3× the batched-eigvalsh floor against 2.1–2.6× with 16384 on the loaded 2-core machine
DEFAULT_CHUNK = 4096


def run_chunks(fn: Callable[..., Any], tasks: Sequence[tuple], executor: Executor | None = None,
               progress: Callable[[int, int], object] | None = None) -> list[Any]:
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


def chunk_ranges(n: int, size: int) -> list[tuple[int, int]]:
    """``[(start, stop), …]`` cutting ``range(n)`` into pieces of at most ``size``."""
    size = max(1, int(size))
    return [(a, min(a + size, n)) for a in range(0, n, size)]


def batched_chunk(kernel: batched.Kernel, base: batched.State, targets: Sequence[Target], values: np.ndarray,
                  keep_poisson: bool, scale_inertia: bool, vectors: bool) -> Any:
    """Worker: eigenpulsations (and optionally shapes, ηM) of one chunk of sweep values."""
    st = base
    for t in targets:
        st = apply_values_state(st, kernel, t, values, keep_poisson, scale_inertia)
    if st.size != len(values):
        st = st.broadcast(len(values))
    return batched.eigenpulsations(kernel, st, vectors=vectors)


def loop_chunk(platform: Platform, targets: Sequence[Target], values: np.ndarray, keep_poisson: bool,
               scale_inertia: bool, vectors: bool) -> Any:
    """Worker: one configuration at a time through ``Platform.model().modes()`` (the reference path)."""
    ps: list[np.ndarray] = []
    shapes: list[np.ndarray] = []
    masses: list[np.ndarray] = []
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


def sweep(platform: Platform, parameter: str | Mapping[str, float], values: ArrayLike, *,
          executor: Executor | None = None, chunk_size: int = DEFAULT_CHUNK,
          tracking: str = "sorted", keep_poisson: bool = False, scale_inertia: bool = False,
          method: str = "auto", progress: Callable[[int, int], object] | None = None, label: str = "") -> Sweep:
    r"""Eigenpulsations of ``platform`` as ``parameter`` runs through ``values``.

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

    Examples
    --------
    The shell mass with the inertia scaled alike: every eigenpulsation goes as ``m^(-1/2)``.

    >>> import vibmodel
    >>> base = vibmodel.paper_platform(0.2, reading="published")
    >>> sw = vibmodel.sweep(base, "body.mass", [5.0, 10.0, 20.0], scale_inertia=True)
    >>> sw.method, [round(float(p), 2) for p in sw.eigenpulsations[:, 0]]
    ('batched', [42.81, 30.27, 21.4])

    Raises
    ------
    InputError
        Unknown path, empty or non-finite values, values ≤ 0 where not allowed, unknown tracking.
    """
    _check_options(tracking, method, chunk_size)
    v = as_values(values)
    targets = resolve_all(platform, parameter)
    for t in targets:
        check_values(t, v)
    use_loop = _use_loop(targets, method)
    vectors = tracking == "mac"
    ranges = chunk_ranges(v.size, chunk_size)
    if use_loop:
        loop_tasks = [(platform, targets, v[a:b], keep_poisson, scale_inertia, vectors) for a, b in ranges]
        p, shapes, masses = _loop_results(run_chunks(loop_chunk, loop_tasks, executor, progress), v.size, vectors)
    else:
        kernel = batched.compile_kernel(platform)
        base = batched.base_state(platform)
        tasks = [(kernel, base, targets, v[a:b], keep_poisson, scale_inertia, vectors) for a, b in ranges]
        p, shapes, masses = _batched_results(run_chunks(batched_chunk, tasks, executor, progress), vectors)
    varies = any(t.structural or t.kind.startswith("joint_") for t in targets)
    situation = "varies" if varies else platform.model().situation
    if vectors:
        order, mac = mac_order(shapes, masses)
    else:
        order, mac = np.broadcast_to(np.arange(p.shape[1]), p.shape).copy(), None
    for a in (v, p, order):
        a.setflags(write=False)
    return Sweep(parameter=targets[0].path, values=v, eigenpulsations=p, order=order, tracking=tracking,
                 situation=situation, reading=platform.reading, platform_name=platform.name,
                 factors={t.path: t.factor for t in targets}, label=label, mac=mac,
                 method="loop" if use_loop else "batched", unit=targets[0].unit)


def _check_options(tracking: str, method: str, chunk_size: int) -> None:
    if tracking not in TRACKINGS:
        raise InputError("tracking", f"must be one of {list(TRACKINGS)}, got {tracking!r}")
    if method not in ("auto", "batched", "loop"):
        raise InputError("method", f"must be 'auto', 'batched' or 'loop', got {method!r}")
    if int(chunk_size) < 1:
        raise InputError("chunk_size", f"must be >= 1, got {chunk_size}")


def _use_loop(targets: Sequence[Target], method: str) -> bool:
    """Whether the configurations are solved one by one; refuses ``method="batched"`` where it cannot be."""
    one_by_one = [t for t in targets if not t.batchable]
    if method == "batched" and one_by_one:
        why = "structural parameter" if one_by_one[0].structural else "solved one configuration at a time"
        raise InputError(one_by_one[0].path, f"{why}: use method='loop' (or 'auto')")
    return method == "loop" or bool(one_by_one)


def _loop_results(parts: list, n_values: int, vectors: bool) -> tuple[np.ndarray, Any, Any]:
    """``(eigenpulsations, shapes, masses)`` of the loop chunks; rows with fewer modes padded by NaN."""
    rows = [r for part in parts for r in (part[0] if vectors else part)]
    n = max(len(r) for r in rows)
    p = np.full((n_values, n), np.nan)
    for i, r in enumerate(rows):
        p[i, :len(r)] = r
    if not vectors:
        return p, None, None
    if any(len(r) != n for r in rows):
        raise InputError("tracking", "mac tracking needs the same number of modes at every value")
    return p, np.array([s for part in parts for s in part[1]]), np.array([m for part in parts for m in part[2]])


def _batched_results(parts: list, vectors: bool) -> tuple[np.ndarray, Any, Any]:
    """``(eigenpulsations, shapes, masses)`` of the batched chunks, concatenated."""
    if not vectors:
        return np.concatenate(parts), None, None
    return tuple(np.concatenate([x[k] for x in parts]) for k in range(3))  # type: ignore[return-value]
