r"""Model updating: the solve (trust-region Levenberg–Marquardt with bounds) and the statistics.

At the solution ``u*`` with Jacobian ``J`` (``m`` residuals, ``n`` scalar parameters, scaled), the
residual variance is ``σ² = ‖r‖² / (m − n)``, the covariance ``σ² (JᵀJ)⁻¹`` (carried back to physical
units), the 95 % interval ``value ± t_{0.975, m−n} · std`` (Student t) and the correlation matrix
``cov_ij / (std_i std_j)``. Identifiability: ``J``'s columns normalised to unit length give the
information matrix ``J_nᵀ J_n`` (the parameters' correlation structure, free of units); when its condition
number exceeds :data:`IDENTIFIABILITY_LIMIT` the parameters that carry its weakest directions are named in a
warning, and a parameter that changes no residual is named as having no effect.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize, stats

from ...errors import InputError, quote
from .data import MeasuredFRF, MeasuredModes, as_frf, read_modes_csv
from .problem import DEFAULT_FLOOR, Problem, make_problem

#: condition number of the normalised information matrix above which parameters are called non-identifiable
#: (for two parameters: a correlation within 1e-6 of ±1)
IDENTIFIABILITY_LIMIT = 1e6
#: a weak direction names the parameters whose component in it is at least this large
WEAK_COMPONENT = 0.1
#: lag-1 autocorrelation of the FRF residuals along frequency above which the misfit is called systematic
AUTOCORRELATION_LIMIT = 0.5
#: the solver's tolerances on the cost, the step and the gradient (scipy.optimize.least_squares)
TOLERANCE = 1e-12
#: the default modal damping ratio of every mode (the start of ``damping.zeta``)
DEFAULT_DAMPING = 0.01


@dataclass(frozen=True)
class Estimate:
    """One fitted scalar: start, value, standard error and 95 % interval (physical units; ``nan`` when
    the data do not determine it)."""

    name: str
    unit: str
    initial: float
    value: float
    std: float
    ci95: tuple[float, float]

    def to_dict(self) -> dict:
        """JSON-ready (``null`` for undetermined numbers)."""
        def num(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None
        return {"initial": num(self.initial), "value": num(self.value), "std": num(self.std),
                "ci95": [num(self.ci95[0]), num(self.ci95[1])], "unit": self.unit}


@dataclass(frozen=True)
class CalibrationResult:
    """What :func:`calibrate` returns (docs/calibration.md)."""

    paths: tuple[str, ...]
    estimates: tuple[Estimate, ...]
    covariance: np.ndarray
    correlation: np.ndarray
    status: str
    message: str
    iterations: int
    evaluations: int
    cost: float
    initial_cost: float
    sigma: float
    dof: int
    condition: float
    warnings: tuple[str, ...]
    non_identifiable: tuple[str, ...]
    sensitivity: np.ndarray = field(repr=False)
    frf: MeasuredFRF | None = field(default=None, repr=False)
    H_initial: np.ndarray | None = field(default=None, repr=False)
    H_final: np.ndarray | None = field(default=None, repr=False)
    modes: MeasuredModes | None = field(default=None, repr=False)
    autocorrelation: float = math.nan

    @property
    def values(self) -> dict[str, np.ndarray]:
        """Fitted values per path, in the shape of the path's parameter (flattened row-major)."""
        out: dict[str, list[float]] = {}
        for e in self.estimates:
            out.setdefault(_path_of(e.name, self.paths), []).append(e.value)
        return {k: np.array(v) for k, v in out.items()}

    def to_dict(self) -> dict:
        """The ``--json`` document: parameters, correlation, status, iterations, cost (and a few more)."""
        corr = [[None if not math.isfinite(x) else float(x) for x in row] for row in self.correlation]
        return {"parameters": {e.name: e.to_dict() for e in self.estimates}, "correlation": corr,
                "status": self.status, "iterations": int(self.iterations), "cost": float(self.cost),
                "initial_cost": float(self.initial_cost), "sigma": _num(self.sigma), "dof": int(self.dof),
                "evaluations": int(self.evaluations), "condition": _num(self.condition),
                "residual_autocorrelation": _num(self.autocorrelation), "warnings": list(self.warnings), "non_identifiable": list(self.non_identifiable),
                "message": self.message}


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _path_of(name: str, paths: Sequence[str]) -> str:
    return name if name in paths else name[: name.rindex("[")]


def _rule_bounds(prob: Problem, u0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scaled bounds from the parameters' rules: > 0 → a millionth of the start, ≥ 0 → 0, finite → none."""
    lo, hi = np.full(u0.size, -np.inf), np.full(u0.size, np.inf)
    k = 0
    for info in prob.build.parameters:
        sl = slice(k, k + info.size)
        if info.rule == "positive":
            lo[sl] = np.where(u0[sl] > 0, 1e-6 * u0[sl], lo[sl])
        elif info.rule == "nonnegative":
            lo[sl] = 0.0
        k += info.size
    return lo, hi


def _bounds(prob: Problem, u0: np.ndarray, bounds: Mapping[str, tuple[float, float]] | None) -> tuple:
    """Scaled bounds: the parameters' rules, then the user's (physical units, every scalar of the path)."""
    lo, hi = _rule_bounds(prob, u0)
    known = [i.name for i in prob.build.parameters]
    for key in bounds or {}:
        if key not in known:
            raise InputError("bounds", f"{quote(key)} is not one of the parameters {known}")
    k = 0
    for info in prob.build.parameters:
        sl = slice(k, k + info.size)
        k += info.size
        if not bounds or info.name not in bounds:
            continue
        b_lo, b_hi = (float(x) for x in bounds[info.name])
        if not b_lo < b_hi:                       # also refuses NaN
            raise InputError("bounds", f"{info.name}: needs LO < HI, got {b_lo:g}:{b_hi:g}")
        start = u0[sl] * prob.scale[sl]
        if np.any(start < b_lo) or np.any(start > b_hi):
            raise InputError("bounds", f"{info.name}: the start {start.tolist()} is outside {b_lo:g}:{b_hi:g}")
        lo[sl] = np.maximum(lo[sl], b_lo / prob.scale[sl])
        hi[sl] = np.minimum(hi[sl], b_hi / prob.scale[sl])
    return lo, hi


def _weak_directions(prob: Problem, J: np.ndarray) -> tuple[float, set[str], list[str]]:
    """``(condition, weak names, warnings)`` of the column-normalised information matrix ``J_nᵀ J_n``; fewer
    residuals than parameters leave null directions (zero eigenvalues) too."""
    n = J.shape[1]
    norms = np.linalg.norm(J, axis=0)
    warnings = [f"{prob.names[j]}: has no effect on the data (zero sensitivity)" for j in np.flatnonzero(norms == 0)]
    _, s_, Vt = np.linalg.svd(J / np.where(norms > 0, norms, 1.0), full_matrices=True)
    s = np.zeros(n)
    s[: min(s_.size, n)] = s_[:n]
    cond = float((s[0] / s[-1]) ** 2) if s[-1] > 0 else math.inf
    weak: set[str] = {prob.names[j] for j in np.flatnonzero(norms == 0)}
    for k in np.flatnonzero(~(s**2 * IDENTIFIABILITY_LIMIT > s[0] ** 2)):
        weak |= {prob.names[j] for j in np.flatnonzero(np.abs(Vt[k]) >= WEAK_COMPONENT)}
    if cond > IDENTIFIABILITY_LIMIT:
        names = sorted(weak, key=prob.names.index)
        warnings.append(f"the information matrix is near-singular (condition {cond:.3g} > {IDENTIFIABILITY_LIMIT:g}): "
                        f"not identifiable from these data: {', '.join(names)}")
    return cond, weak, warnings


def _statistics(prob: Problem, J: np.ndarray, r: np.ndarray) -> tuple:
    """``(cov_u, σ, dof, condition, weak names, warnings)`` from the scaled Jacobian and residuals."""
    m, n = J.shape
    dof = m - n
    sigma = math.sqrt(float(r @ r) / dof) if dof > 0 else math.nan
    cond, weak, warnings = _weak_directions(prob, J)
    _, sv, Vt = np.linalg.svd(J, full_matrices=False)
    keep = sv > 1e-13 * sv[0] if sv.size and sv[0] > 0 else np.zeros(sv.size, bool)
    cov = sigma**2 * ((Vt[keep].T / sv[keep] ** 2) @ Vt[keep])
    for j, name in enumerate(prob.names):
        if name in weak and cond > 1e14:            # numerically singular: no finite standard error
            cov[j, :] = cov[:, j] = math.nan
    named = tuple(sorted(weak, key=prob.names.index)) if cond > IDENTIFIABILITY_LIMIT else ()
    return cov, sigma, dof, cond, named, warnings


def residual_autocorrelation(prob: Problem, r: np.ndarray) -> float:
    """Lag-1 autocorrelation along frequency of the FRF residuals, pooled over the real and imaginary parts of
    every channel (``Σ e_k e_{k+1} / Σ e_k²``): ≈ 0 for independent errors, near 1 when the model misses
    something systematic (a smooth misfit)."""
    if prob.frf is None or prob.frf.omega.size < 3:
        return math.nan
    nf, nc = prob.frf.H.shape
    e = r[: 2 * nf * nc].reshape(2, nf, nc)
    e = e - e.mean(axis=1, keepdims=True)
    num = np.sum(e[:, 1:] * e[:, :-1], axis=1)
    den = np.sum(e**2, axis=1)
    total = float(np.sum(den))
    return float(np.sum(num)) / total if total > 0 else math.nan


def _status(res: Any) -> str:
    return {0: "max_iterations", -1: "failed"}.get(int(res.status), "converged")


def _sensitivity(prob: Problem, p: np.ndarray) -> np.ndarray:
    """RMS relative change of each channel per relative change of each parameter (n_ch × n_p)."""
    if prob.frf is None:
        return np.zeros((0, p.size))
    _, _, dH = prob.state(p / prob.scale)
    assert dH is not None
    rel = dH * prob.weight[:, :, None] * np.where(p != 0, np.abs(p), prob.scale)[None, None, :]
    return np.sqrt(np.mean(np.abs(rel) ** 2, axis=0))


def calibrate(platform: Any, measured: Any = None, parameters: Sequence[str] | str = (), *,
              modes: Any = None, bounds: Mapping[str, tuple[float, float]] | None = None,
              damping: Any = DEFAULT_DAMPING, start: Mapping[str, Any] | None = None, mode_weight: float = 1.0,
              floor: float = DEFAULT_FLOOR, max_iterations: int = 100) -> CalibrationResult:
    """Update ``platform``'s ``parameters`` so that its FRFs (and natural frequencies) match measured ones.

    Parameters
    ----------
    platform : Platform
        The model to update (start values: its fields; ``start`` overrides).
    measured : MeasuredFRF, path or None
        Measured FRFs (a CSV or UFF-58 file, :mod:`vibmodel.analysis.calibration.data`).
    parameters : sequence of str or str
        Parameter paths (docs/sweeps.md's grammar, ``[*]`` links fields into one parameter); comma-separated
        text is accepted.
    modes : MeasuredModes, path or None
        Measured natural frequencies (and shape components), optional.
    bounds : mapping path → (lo, hi), optional
        Physical bounds (the path's SI unit) on every scalar of the path.
    damping : float, dict or Damping
        The structural damping (start of ``damping.*`` when fitted, fixed otherwise); default ζ = 0.01.
    start : mapping path → value(s), optional
    mode_weight : float
        Weight of a natural frequency's relative error against one FRF point's.
    floor : float
        FRF weights' floor relative to each channel's peak (module :mod:`~.problem`).
    max_iterations : int
        Most model evaluations of the solver.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    InputError
        Naming the field: an unknown path, channel, bound, a bad data file.
    """
    paths = [s.strip() for s in parameters.split(",") if s.strip()] if isinstance(parameters, str) else list(parameters)
    if not paths:
        raise InputError("parameters", "no parameter path given")
    frf = None if measured is None else as_frf(measured)
    md = read_modes_csv(modes) if isinstance(modes, (str, os.PathLike)) else modes
    prob, u0 = make_problem(platform, frf, paths, damping, md, mode_weight, floor, start)
    return fit(prob, u0, paths, bounds, max_iterations)


def fit(prob: Problem, u0: np.ndarray, paths: Sequence[str], bounds: Mapping[str, tuple[float, float]] | None = None,
        max_iterations: int = 100) -> CalibrationResult:
    """Solve ``prob`` from the scaled start ``u0`` and compute the statistics (:func:`calibrate`'s second half;
    call it directly to refit one problem against many data sets, :meth:`Problem.with_data`)."""
    lo, hi = _bounds(prob, u0, bounds)
    r0 = prob.residual(u0)
    res = optimize.least_squares(prob.residual, np.clip(u0, lo, hi), jac=prob.jacobian, bounds=(lo, hi),
                                 method="trf", ftol=TOLERANCE, xtol=TOLERANCE, gtol=TOLERANCE,
                                 max_nfev=max_iterations, x_scale=1.0)
    r, J = prob.residual(res.x), prob.jacobian(res.x)
    cov_u, sigma, dof, cond, weak, warnings = _statistics(prob, J, r)
    S = np.diag(prob.scale)
    cov = S @ cov_u @ S
    std = np.sqrt(np.where(np.diag(cov) >= 0, np.diag(cov), np.nan))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    p, p0 = res.x * prob.scale, u0 * prob.scale
    tq = float(stats.t.ppf(0.975, dof)) if dof > 0 else math.nan
    units = [info.unit for info in prob.build.parameters for _ in range(info.size)]
    warnings = list(warnings) + [f"{prob.names[j]}: ends at a bound" for j in np.flatnonzero(res.active_mask)]
    rho = residual_autocorrelation(prob, r)
    if rho > AUTOCORRELATION_LIMIT:
        warnings.append(f"the residuals are correlated along frequency (lag-1 autocorrelation {rho:.2f} > "
                        f"{AUTOCORRELATION_LIMIT}): the model misses a systematic effect, and the intervals, which "
                        "assume independent errors, understate the uncertainty")
    est = tuple(Estimate(nm, u, float(a), float(b), float(s), (float(b - tq * s), float(b + tq * s)))
                for nm, u, a, b, s in zip(prob.names, units, p0, p, std, strict=True))
    frf = prob.frf
    H0 = prob.model_frf(p0) if frf is not None else None
    H1 = prob.model_frf(p) if frf is not None else None
    return CalibrationResult(tuple(paths), est, cov, corr, _status(res), str(res.message), int(res.njev or 0),
                             prob.evaluations, float(res.cost), 0.5 * float(r0 @ r0), sigma, dof, cond,
                             tuple(warnings), weak, _sensitivity(prob, p), frf, H0, H1, prob.modes, rho)
