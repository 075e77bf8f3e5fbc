r"""Monte Carlo on the eigenpulsations: random diameters, moduli, mass, lengths → statistics and
resonance risk for the paper's loads.

Reproducibility. Samples are drawn in fixed blocks of :data:`BLOCK` configurations; block ``b``
uses its own generator ``numpy.random.default_rng(SeedSequence(seed, spawn_key=(b,)))`` (the
``b``-th child of ``SeedSequence(seed).spawn``). Work chunks are whole blocks, so neither the chunk
size nor the executor (threads, processes, Dask) changes a single sample, and the eigenpulsations
of each configuration come from the same batched kernel.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..mechanics.platform import Platform
from . import batched
from .sweep import Target, apply_values_state, resolve, run_chunks

if TYPE_CHECKING:
    from matplotlib.axes import Axes

#: a distribution: :class:`Uniform`, :class:`Normal`, :class:`LogNormal` (``.sample``) or a frozen
#: ``scipy.stats`` distribution (``.rvs``)
Distribution = Any

BLOCK = 4096
#: the paper's forcing pulsations ω1…ω4 = 20π, 30π, 40π, 50π (1/s), eq. (29)


# --------------------------------------------------------------------------------- distributions
def _check(path: str, cond: bool, message: str) -> None:
    if not cond:
        raise InputError(path, message)


@dataclass(frozen=True)
class Uniform:
    """Uniform on ``[low, high]``."""

    low: float
    high: float

    def __post_init__(self) -> None:
        _check("Uniform", np.isfinite(self.low) and np.isfinite(self.high) and self.high >= self.low,
               f"needs finite low <= high, got ({self.low}, {self.high})")

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``size`` samples."""
        return rng.uniform(self.low, self.high, size)


@dataclass(frozen=True)
class Normal:
    """Normal with ``mean`` and standard deviation ``std`` (use :class:`LogNormal` for strictly
    positive quantities when ``std`` is not small against ``mean``)."""

    mean: float
    std: float

    def __post_init__(self) -> None:
        _check("Normal", np.isfinite(self.mean) and np.isfinite(self.std) and self.std >= 0,
               f"needs finite mean and std >= 0, got ({self.mean}, {self.std})")

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``size`` samples."""
        return rng.normal(self.mean, self.std, size)


@dataclass(frozen=True)
class LogNormal:
    """``exp(N(log median, sigma²))``: positive, ``sigma`` ≈ the relative scatter for small sigma."""

    median: float
    sigma: float

    def __post_init__(self) -> None:
        _check("LogNormal", self.median > 0 and np.isfinite(self.median) and self.sigma >= 0,
               f"needs median > 0 and sigma >= 0, got ({self.median}, {self.sigma})")

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``size`` samples."""
        return rng.lognormal(math.log(self.median), self.sigma, size)


def _draw(dist: Distribution, rng: np.random.Generator, size: int) -> np.ndarray:
    if hasattr(dist, "sample"):
        return np.asarray(dist.sample(rng, size), dtype=float).reshape(size)
    if hasattr(dist, "rvs"):                      # a frozen scipy.stats distribution
        return np.asarray(dist.rvs(size=size, random_state=rng), dtype=float).reshape(size)
    raise InputError("distributions", f"not a distribution (needs .sample or .rvs): {dist!r}")


def _describe(dist: Distribution) -> str:
    return repr(dist)


# ------------------------------------------------------------------------------------- workers
def draw_block(targets: Sequence[Target], dists: Sequence[Distribution], seed: int, block: int,
               size: int) -> list[np.ndarray]:
    """The samples of block ``block`` for every target, in order (independent of chunking)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(block,)))
    return [_draw(d, rng, size) for d in dists]


def montecarlo_chunk(kernel: batched.Kernel, base: batched.State, targets: Sequence[Target],
                     dists: Sequence[Distribution], seed: int, blocks: Sequence[int], n_total: int,
                     keep_poisson: bool, scale_inertia: bool) -> np.ndarray:
    """Worker: eigenpulsations of the configurations of the given blocks."""
    out = []
    for b in blocks:
        size = min(BLOCK, n_total - b * BLOCK)
        samples = draw_block(targets, dists, seed, b, size)
        st = base
        for t, v in zip(targets, samples, strict=True):
            if t.positive and np.any(v <= 0):
                raise InputError(t.path, f"distribution produced a value <= 0 ({v.min():g}); "
                                 "use a positive distribution (LogNormal, Uniform with low > 0)")
            st = apply_values_state(st, kernel, t, v, keep_poisson, scale_inertia)
        if st.size != size:
            st = st.broadcast(size)
        out.append(batched.eigenpulsations(kernel, st))
    return np.concatenate(out)


# -------------------------------------------------------------------------------------- result
@dataclass(frozen=True)
class MonteCarlo:
    """Result of :func:`monte_carlo`.

    Attributes
    ----------
    samples : ndarray (n, n_modes)
        Eigenpulsations of every configuration (1/s, descending per row).
    mean, std : ndarray (n_modes,)
        Sample mean and standard deviation (ddof = 1) of each (sorted) eigenpulsation, 1/s.
    percentiles : dict
        ``{q: ndarray (n_modes,)}``.
    forcing : ndarray (n_forcing,)
        Forcing pulsations ω (1/s).
    band : float
        Relative half-width ``x`` of the resonance band ``|p − ω| ≤ x ω``.
    resonance : ndarray (n_modes, n_forcing)
        Probability that eigenpulsation ``j`` lies in the band of forcing ``f``.
    resonance_any : ndarray (n_forcing,)
        Probability that some eigenpulsation lies in the band of forcing ``f``.
    risk : float
        Probability that some eigenpulsation lies in some band.
    parameters : dict
        ``{path: distribution description}``.
    seed : int
    situation, reading : str
    """

    samples: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    percentiles: dict[float, np.ndarray]
    forcing: np.ndarray
    band: float
    resonance: np.ndarray
    resonance_any: np.ndarray
    risk: float
    parameters: dict[str, str] = field(default_factory=dict)
    seed: int = 0
    situation: str = ""
    reading: str = ""

    @property
    def n(self) -> int:
        """Number of configurations."""
        return int(self.samples.shape[0])

    def standard_error(self, probability: ArrayLike) -> np.ndarray:
        """Monte Carlo standard error ``sqrt(P (1 − P) / n)`` of a probability estimate."""
        P = np.asarray(probability, dtype=float)
        return np.sqrt(P * (1 - P) / self.n)

    def to_dict(self) -> dict:
        """JSON-ready summary (statistics, not the samples)."""
        return {
            "n": self.n, "seed": self.seed, "parameters": dict(self.parameters),
            "mean": self.mean.tolist(), "std": self.std.tolist(),
            "percentiles": {str(q): v.tolist() for q, v in self.percentiles.items()},
            "forcing": self.forcing.tolist(), "band": self.band,
            "resonance": self.resonance.tolist(), "resonance_any": self.resonance_any.tolist(),
            "risk": self.risk, "risk_standard_error": float(self.standard_error(self.risk)),
            "units": {"eigenpulsations": "1/s", "forcing": "1/s"},
            "situation": self.situation, "reading": self.reading,
        }

    def plot(self, ax: Axes | None = None, bins: int = 80) -> Axes:
        """Histograms of every eigenpulsation (coloured by mode index) with the forcing bands shaded;
        returns the matplotlib Axes."""
        import matplotlib.pyplot as plt
        if ax is None:
            _, ax = plt.subplots()
        lo, hi = np.min(self.samples), np.max(self.samples)
        lo = min(lo, self.forcing.min() * (1 - self.band))
        hi = max(hi, self.forcing.max() * (1 + self.band))
        edges = np.geomspace(max(lo, 1e-12), hi, bins) if lo > 0 else np.linspace(lo, hi, bins)
        for j in range(self.samples.shape[1]):
            ax.hist(self.samples[:, j], bins=list(edges), color=f"C{j}", alpha=0.6, label=f"p{j + 1}")
        for w in self.forcing:
            ax.axvspan(w * (1 - self.band), w * (1 + self.band), color="k", alpha=0.12)
            ax.axvline(w, color="k", linewidth=0.8)
        if lo > 0:
            ax.set_xscale("log")
        ax.set_xlabel("eigenpulsation p (1/s); shaded: forcing ω ± band")
        ax.set_ylabel("count")
        ax.set_title(f"Monte Carlo, n = {self.n}: P(resonance) = {self.risk:.3g}")
        ax.legend(fontsize="small")
        return ax


# ---------------------------------------------------------------------------------- the driver
def _checked_options(distributions: object, n: int, band: float, forcing: Sequence[float]) -> tuple[int, np.ndarray]:
    """``(n, forcing pulsations)`` once the options are checked; an :class:`InputError` names the bad one."""
    if not isinstance(distributions, Mapping) or not distributions:
        raise InputError("distributions", "give at least one {path: distribution}")
    if int(n) != n or n < 1:
        raise InputError("n", f"must be an integer >= 1, got {n}")
    if not (np.isfinite(band) and 0 <= band < 1):
        raise InputError("band", f"must be in [0, 1), got {band}")
    w = np.atleast_1d(np.asarray(forcing, dtype=float))
    if w.size == 0 or np.any(~np.isfinite(w)) or np.any(w <= 0):
        raise InputError("forcing", f"must be positive pulsations (1/s), got {w.tolist()}")
    return int(n), w


def _checked_targets(platform: Platform, distributions: Mapping[str, Distribution]) -> tuple[tuple[Target, ...], tuple]:
    """The targets (batchable paths) and the distributions, in the order given."""
    targets = tuple(resolve(platform, k) for k in distributions)
    for t in targets:
        if not t.batchable:
            why = "structural parameter" if t.structural else "solved one configuration at a time"
            raise InputError(t.path, f"{why}: not available in Monte Carlo (it runs on the batched kernel)")
    dists = tuple(distributions.values())
    for t, d in zip(targets, dists, strict=True):
        if not (hasattr(d, "sample") or hasattr(d, "rvs")):
            raise InputError(t.path, f"not a distribution (needs .sample or .rvs): {d!r}")
    return targets, dists


def monte_carlo(platform: Platform, distributions: Mapping[str, Distribution], n: int, *,
                forcing: Sequence[float], seed: int = 0, executor: Executor | None = None,
                chunk_size: int = 16 * BLOCK, band: float = 0.05, percentiles: Sequence[float] = (5.0, 50.0, 95.0),
                keep_poisson: bool = False, scale_inertia: bool = False,
                progress: Callable[[int, int], object] | None = None) -> MonteCarlo:
    r"""Eigenpulsation statistics of ``platform`` under random parameters.

    Parameters
    ----------
    platform : Platform
        Base configuration.
    distributions : mapping
        ``{path: distribution}``: parameter paths of :mod:`vibmodel.analysis.sweep` (numeric ones)
        and :class:`Uniform`, :class:`Normal`, :class:`LogNormal` or frozen ``scipy.stats``
        distributions. Applied in the order given.
    n : int
        Number of configurations.
    seed : int
        Root of the :class:`numpy.random.SeedSequence`.
    executor : concurrent.futures.Executor, optional
        Threads, processes or ``distributed.Client.get_executor()``; the result does not depend on it.
    chunk_size : int
        Configurations per task, rounded up to a multiple of :data:`BLOCK`.
    forcing : sequence of float
        Forcing pulsations ω (1/s), e.g. the paper's ``vibmodel.presets.paper.PAPER_OMEGA`` (eq. 29).
    band : float
        Relative half-width ``x`` of the band ``|p − ω| ≤ x ω`` (0.05: ±5 %).
    percentiles : sequence of float
    keep_poisson, scale_inertia : bool
        As in :func:`vibmodel.analysis.sweep.sweep`.
    progress : callable, optional
        ``progress(done, total)`` after each chunk.

    Returns
    -------
    MonteCarlo
    """
    n, w = _checked_options(distributions, n, band, forcing)
    targets, dists = _checked_targets(platform, distributions)
    kernel = batched.compile_kernel(platform)
    base = batched.base_state(platform)
    n_blocks = -(-n // BLOCK)
    per = max(1, -(-int(chunk_size) // BLOCK))
    tasks = [(kernel, base, targets, dists, int(seed), tuple(range(a, min(a + per, n_blocks))), n,
              keep_poisson, scale_inertia) for a in range(0, n_blocks, per)]
    parts = run_chunks(montecarlo_chunk, tasks, executor, progress)
    p = np.concatenate(parts)
    p.setflags(write=False)
    near = np.abs(p[:, :, None] - w[None, None, :]) <= band * w[None, None, :]
    resonance = near.mean(axis=0)
    any_f = near.any(axis=1)
    return MonteCarlo(
        samples=p, mean=p.mean(axis=0), std=p.std(axis=0, ddof=1) if n > 1 else np.zeros(p.shape[1]),
        percentiles={float(q): np.percentile(p, q, axis=0) for q in percentiles},
        forcing=w, band=float(band), resonance=resonance, resonance_any=any_f.mean(axis=0),
        risk=float(any_f.any(axis=1).mean()), parameters={t.path: _describe(d) for t, d in zip(targets, dists, strict=True)},
        seed=int(seed), situation=platform.model().situation, reading=platform.reading)
