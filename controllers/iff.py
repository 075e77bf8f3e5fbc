r"""Decentralised active damping of actuated struts: IFF, IFF with a high-pass, DVF (issue 21).

:func:`design_struts` chooses one gain for all struts (and the corner of ``iff-hpf`` unless given) to
maximise the worst, over the robust set, of the smallest closed-loop damping ratio (zero-frequency
poles aside, :mod:`controllers.root_locus`). The robust set scales the body's mass **and** inertia
together (about its centre of mass) by ``mass_scales`` (default 0.5, 1, 2), each plant keeping the
structural damping ratio on its own modes.

The search is one-dimensional in ``log g`` (two in ``(log g, log ω_c)`` for ``iff-hpf`` without a
corner): a log grid, then bounded Brent (Nelder–Mead in 2-D) around its best point; every value is a
``numpy.linalg.eigvals`` of each closed loop, so ``evaluations`` counts the work.

Per mode the result lists the open-loop pulsation ``ω_i``, the IFF zero ``z_i`` (pulsation with the
actuated struts force-free), Preumont's estimate of the largest damping IFF can give the mode,
``ζ_max = (ω_i − z_i)/(2 z_i)`` — exact for a single mode: ``s³ + g s² + ω² s + g z² = 0`` has its
most damped complex pair at ``g = ω √(ω/z)`` — and the ratio achieved (the mode's branch of the root
locus at the chosen gain).
"""
from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize, minimize_scalar

from vibmodel.errors import InputError
from vibmodel.mechanics.platform import Model

from .root_locus import (
    PASSIVE_STRUCTURES,
    STRUT_STRUCTURES,
    RootLocus,
    controller_matrices,
    measurement,
    open_loop_pulsations,
    poles,
    root_locus,
    split_zero,
    worst_min_damping,
    zero_threshold,
)
from .strut_objectives import Criterion, criterion
from .struts import StrutPlant, force_free_stiffness, iff_zeros, strut_plant

MASS_SCALES = (0.5, 1.0, 2.0)


@dataclass(frozen=True)
class ModeFigures:
    """One open-loop mode under the design (pulsations in 1/s).

    Attributes
    ----------
    omega : float
        Open-loop undamped pulsation ``ω_i``.
    zero : float
        IFF zero ``z_i``: the ``i``-th pulsation with the actuated struts force-free.
    zeta_max : float
        ``(ω_i − z_i)/(2 z_i)`` (``inf`` when ``z_i = 0``).
    zeta : float
        Damping ratio achieved by the mode's closed-loop pole (nominal plant).
    pole : complex
        That pole, 1/s.
    """

    omega: float
    zero: float
    zeta_max: float
    zeta: float
    pole: complex


@dataclass(frozen=True)
class StrutDesign:
    """Result of :func:`design_struts` (SI).

    Attributes
    ----------
    structure : str
        ``"iff"``, ``"iff-hpf"`` or ``"dvf"``.
    gain : float
        ``g`` (1/s) for IFF, ``c`` (N·s/m) for DVF; the same for every strut.
    corner : float or None
        ``ω_c`` (1/s) of ``iff-hpf``.
    controller : control.StateSpace
        Inputs ``N_*`` (IFF) or ``v_*`` (DVF), outputs ``u_*``.
    nominal_min_damping_ratio, worst_case_min_damping_ratio : float
        Smallest closed-loop damping ratio (zero-frequency poles aside) of the nominal plant, and its
        worst over the robust set.
    worst_case_scale : float
        The body mass scale where the worst case is.
    mass_scales : tuple of float
    min_damping_by_scale : tuple of float
    modes : tuple of ModeFigures
        Nominal plant, ascending pulsation.
    zero_frequency_poles : tuple of complex
        The nominal closed loop's zero-frequency poles (not counted as damped).
    static_stiffness_ratio : float
        Smallest generalised eigenvalue of (closed-loop static stiffness, open-loop stiffness): 0 when
        pure IFF loses a static stiffness, 1 when nothing is lost (DVF).
    root_locus : RootLocus
    evaluations : int
        Closed-loop eigenvalue computations of the search.
    solve_time : float
        Whole design, s.
    objective : str
        ``"min-damping"``, ``"h2"`` or ``"transmissibility"`` (:mod:`controllers.strut_objectives`).
    objective_value : float
        Worst case over the robust set of the objective's figure at the chosen gain: the smallest damping
        ratio, the H2 relative to the open loop's, or the transmissibility peak (dimensionless).
    band : (float, float) or None
        Transmissibility band, 1/s.
    unstable_gains : (float, float) or None
        ``inertial``: the lowest and highest gain of the search range (8 a decade) where the nominal loop is
        unstable; None when every gain there is stable, and for the passive structures.
    """

    structure: str
    gain: float
    corner: float | None
    controller: control.StateSpace
    nominal_min_damping_ratio: float
    worst_case_min_damping_ratio: float
    worst_case_scale: float
    mass_scales: tuple
    min_damping_by_scale: tuple
    modes: tuple
    zero_frequency_poles: tuple
    static_stiffness_ratio: float
    root_locus: RootLocus
    evaluations: int
    solve_time: float
    objective: str = "min-damping"
    objective_value: float = float("nan")
    band: tuple | None = None
    unstable_gains: tuple | None = None

    @property
    def gain_unit(self) -> str:
        return "N.s/m" if self.structure in ("dvf", "inertial") else "1/s"

    def to_dict(self) -> dict:
        """JSON-ready (an infinite ``zeta_max`` is ``None``)."""
        fin = lambda v: float(v) if math.isfinite(v) else None  # noqa: E731
        return dict(structure=self.structure, gain=self.gain, gain_unit=self.gain_unit, corner=self.corner,
                    nominal_min_damping_ratio=self.nominal_min_damping_ratio,
                    worst_case_min_damping_ratio=self.worst_case_min_damping_ratio,
                    worst_case_scale=self.worst_case_scale, mass_scales=list(self.mass_scales),
                    min_damping_by_scale=list(self.min_damping_by_scale),
                    modes=[dict(omega=m.omega, zero=m.zero, zeta_max=fin(m.zeta_max), zeta=m.zeta,
                                pole=[m.pole.real, m.pole.imag]) for m in self.modes],
                    zero_frequency_poles=[[p.real, p.imag] for p in self.zero_frequency_poles],
                    static_stiffness_ratio=self.static_stiffness_ratio, evaluations=self.evaluations,
                    objective=self.objective, objective_value=fin(self.objective_value),
                    band=None if self.band is None else list(self.band),
                    unstable_gains=None if self.unstable_gains is None else list(self.unstable_gains),
                    guaranteed_stable=self.structure in PASSIVE_STRUCTURES,
                    solve_time=self.solve_time, controls=list(self.controller.output_labels),
                    measurements=list(self.controller.input_labels))


def _maximise_1d(f: Any, lo: float, hi: float, per_decade: int) -> tuple[float, float]:
    """``(argmax, max)`` of ``f`` over ``log t ∈ [log lo, log hi]``: grid, then bounded Brent."""
    a, b = math.log(lo), math.log(hi)
    grid = np.linspace(a, b, max(3, int(math.ceil((b - a) / math.log(10) * per_decade)) + 1))
    vals = np.array([f(t) for t in grid])
    i = int(np.argmax(vals))
    if (i > 0 and vals[i - 1] >= vals[i] - 1e-12) or (i + 1 < grid.size and vals[i + 1] >= vals[i] - 1e-12):
        return float(grid[i]), float(vals[i])      # a plateau (e.g. every mode overdamped): its lowest gain
    lo_t, hi_t = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    r = minimize_scalar(lambda t: -f(t), bounds=(lo_t, hi_t), method="bounded", options=dict(xatol=1e-10))
    if -float(r.fun) >= vals[i]:
        return float(r.x), -float(r.fun)
    return float(grid[i]), float(vals[i])


@dataclass
class _Search:
    """The objective (larger is better) with its evaluation count (closed loops formed)."""

    plants: Sequence[StrutPlant]
    structure: str
    w_zero: float
    crit: Criterion | None = None
    corner: float | None = None
    evaluations: int = 0

    def value(self, gain: float, corner: float | None = None) -> float:
        self.evaluations += len(self.plants)
        c = self.corner if corner is None else corner
        if self.crit is None or self.crit.objective == "min-damping":
            return worst_min_damping(self.plants, self.structure, gain, c, self.w_zero)[0]
        return -max(self.crit.cost(p, k, self.structure, gain, c) for k, p in enumerate(self.plants))


def _bounds(plants: Sequence[StrutPlant], structure: str) -> tuple[float, float]:
    w = np.concatenate([open_loop_pulsations(p) for p in plants])
    w = w[w > 0]
    if not w.size:
        raise InputError("plant", "the open loop has no non-zero pulsation")
    if structure in ("dvf", "inertial"):
        k = float(np.mean(plants[0].k))
        return 1e-4 * k / float(w.max()), 1e4 * k / float(w.min())
    return 1e-2 * float(w.min()), 1e2 * float(w.max())


def _search(s: _Search, corner: float | None, per_decade: int) -> tuple[float, float | None]:
    """The chosen ``(gain, corner)``."""
    lo, hi = _bounds(s.plants, s.structure)
    if s.structure != "iff-hpf" or corner is not None:
        s.corner = corner
        t, _ = _maximise_1d(lambda t: s.value(math.exp(t)), lo, hi, per_decade)
        return math.exp(t), corner
    w1 = float(min(float(open_loop_pulsations(p)[open_loop_pulsations(p) > 0][0]) for p in s.plants))
    c_lo, c_hi = w1 / 10.0, w1
    best = (-np.inf, 0.0, 0.0)
    for wc in np.geomspace(c_lo, c_hi, 5):
        t, v = _maximise_1d(lambda t, wc=wc: s.value(math.exp(t), float(wc)), lo, hi, max(4, per_decade // 2))
        if v > best[0]:
            best = (v, t, math.log(wc))
    clip = lambda th: (min(max(th[0], math.log(lo)), math.log(hi)), min(max(th[1], math.log(c_lo)), math.log(c_hi)))  # noqa: E731
    r = minimize(lambda th: -s.value(math.exp(clip(th)[0]), math.exp(clip(th)[1])), np.array(best[1:]),
                 method="Nelder-Mead", options=dict(xatol=1e-6, fatol=1e-10, maxiter=200))
    th = clip(r.x) if -float(r.fun) >= best[0] else (best[1], best[2])
    return math.exp(th[0]), math.exp(th[1])


def _static_ratio(plant: StrutPlant, structure: str, gain: float, corner: float | None) -> float:
    """Smallest generalised eigenvalue of (static closed-loop stiffness, open-loop stiffness)."""
    phi = {"iff": 1.0, "iff-hpf": gain / (gain + (corner or 0.0)) if corner else 1.0}.get(structure, 0.0)
    Ks = force_free_stiffness(plant, phi)
    try:
        lam = sla.eigh(Ks, plant.stiffness, eigvals_only=True)
    except np.linalg.LinAlgError:        # a mechanism: no static stiffness to compare with
        return float("nan")
    return float(max(lam[0], 0.0))


def _modes(plant: StrutPlant, locus: RootLocus) -> tuple[ModeFigures, ...]:
    w, z = open_loop_pulsations(plant), iff_zeros(plant)
    at = locus.at_chosen()
    out = []
    for i, (wi, zi) in enumerate(zip(w, z, strict=True)):
        b = locus.branches[i]
        pole = complex(at[b]) if b >= 0 else 0j
        zeta = float(-pole.real / abs(pole)) if abs(pole) > 0 else 0.0
        zmax = (wi - zi) / (2 * zi) if zi > 0 else math.inf
        out.append(ModeFigures(float(wi), float(zi), float(zmax), zeta, pole))
    return tuple(out)


def strut_controller(plant: StrutPlant, structure: str, gain: float, corner: float | None = None) -> control.StateSpace:
    """The named controller (inputs ``N_*`` or ``v_*``, outputs ``u_*``; states ``xc_*``)."""
    Ac, Bc, Cc, Dc = controller_matrices(plant, structure, gain, corner)
    ins = {"v": plant.rates, "a": plant.absolute_rates, "N": plant.forces}[measurement(structure)]
    return control.ss(Ac, Bc, Cc, Dc, inputs=list(ins), outputs=list(plant.controls),
                      states=[f"xc_{i}" for i in range(Ac.shape[0])], name=f"controller_{structure}")


def _checked_strut_plant(plant: StrutPlant | Model, structure: str, corner: float | None) -> StrutPlant:
    """``plant`` as a StrutPlant (a Model gets :func:`controllers.strut_plant`'s defaults), with
    ``structure`` and ``corner`` (1/s) checked."""
    if isinstance(plant, Model):
        plant = strut_plant(plant)
    if not isinstance(plant, StrutPlant):
        raise InputError("plant", f"must be a StrutPlant (controllers.strut_plant), got {type(plant).__name__}")
    if structure not in STRUT_STRUCTURES:
        raise InputError("structure", f"must be one of {list(STRUT_STRUCTURES)}, got {structure!r}")
    if corner is not None and not (math.isfinite(corner) and corner > 0):
        raise InputError("corner", f"must be a pulsation > 0 (1/s), got {corner}")
    return plant


def _robust_set(plant: StrutPlant, robust: Sequence[StrutPlant],
                mass_scales: Sequence[float] | None) -> tuple[list[StrutPlant], tuple[float, ...]]:
    """``(plants, scales)`` of the robust set: ``plant`` and the explicit ``robust`` plants (same actuated
    struts), or, without them, ``plant`` at each body mass factor of ``mass_scales`` (default MASS_SCALES)."""
    if robust:
        for i, r in enumerate(robust):
            if not isinstance(r, StrutPlant) or [a.label for a in r.actuators] != [a.label for a in plant.actuators]:
                raise InputError(f"robust[{i}]", "must be a StrutPlant with the same actuated struts")
        return [plant, *robust], tuple(float(r.scale) for r in [plant, *robust])
    scales = tuple(float(s) for s in (MASS_SCALES if mass_scales is None else mass_scales))
    if not scales:
        raise InputError("mass_scales", "needs at least one factor")
    return [plant if s == plant.scale else plant.scaled(s) for s in scales], scales


def _unstable_gains(plant: StrutPlant, structure: str, corner: float | None, w_zero: float,
                    per_decade: int = 8) -> tuple | None:
    """Lowest and highest gain of the search range (:func:`_bounds`, ``per_decade`` a decade) where the nominal
    loop has a pole right of ``w_zero`` (1/s), or None. Only the structures without a passivity guarantee are
    scanned (the others are stable for every gain: tested, not re-checked here)."""
    if structure in PASSIVE_STRUCTURES:
        return None
    lo, hi = _bounds([plant], structure)
    gains = np.geomspace(lo, hi, int(np.ceil(np.log10(hi / lo) * per_decade)) + 1)
    bad = [float(g) for g in gains if float(np.max(poles(plant, structure, float(g), corner).real)) > w_zero]
    return (bad[0], bad[-1]) if bad else None


def design_struts(plant: StrutPlant | Model, structure: str = "iff", mass_scales: Sequence[float] | None = None,
                  robust: Sequence[StrutPlant] = (), corner: float | None = None, per_decade: int = 12,
                  locus_points: int = 20, objective: str = "min-damping",
                  band: tuple[float, float] | None = None) -> StrutDesign:
    r"""Design one decentralised gain for every actuated strut (module docstring).

    Parameters
    ----------
    plant : StrutPlant or Model
        From :func:`controllers.strut_plant` (a Model is turned into one with its defaults: every sprung
        prismatic joint actuated, structural damping 0.005).
    structure : {"iff", "iff-hpf", "dvf", "inertial"}
        ``u = (g/s) N``, ``u = g/(s + ω_c) N``, ``u = −c ẋ`` or ``u = −g v_a`` (:mod:`controllers.root_locus`).
    mass_scales : sequence of float, optional
        Body mass and inertia factors of the robust set (default 0.5, 1, 2; ``(1,)``: nominal only).
        Ignored when ``robust`` is given.
    robust : sequence of StrutPlant
        Explicit extra plants (same actuators) instead of the mass scales.
    corner : float, optional
        ``ω_c`` (1/s) of ``iff-hpf``; default optimised in ``[ω_1/10, ω_1]``.
    per_decade : int
        Grid points a decade of the gain search.
    locus_points : int
        Root-locus gains a decade (±3 decades about the chosen gain).
    objective : {"min-damping", "h2", "transmissibility"}
        What the gain maximises or minimises over the robust set (:class:`controllers.strut_objectives.Criterion`);
        ``h2`` needs the plant's wrench inputs only through the model, ``transmissibility`` a plant built with
        ``inputs=["wrench", "base"]`` (or ``"base"``).
    band : (float, float), optional
        Transmissibility band (1/s); default a third of the lowest to three times the highest open-loop
        pulsation of the set.

    Returns
    -------
    StrutDesign
    """
    t0 = time.perf_counter()
    plant = _checked_strut_plant(plant, structure, corner)
    plants, scales = _robust_set(plant, robust, mass_scales)
    nominal = plant
    w_zero = zero_threshold(nominal)
    crit = criterion(plants, objective, w_zero, band, np.concatenate([open_loop_pulsations(p) for p in plants]))
    s = _Search(plants, structure, w_zero, crit)
    gain, corner = _search(s, corner, per_decade)
    worst, per = worst_min_damping(plants, structure, gain, corner, w_zero)
    value = worst if objective == "min-damping" else -s.value(gain, corner)
    unstable = _unstable_gains(nominal, structure, corner, w_zero)
    # the locus reaches into the unstable range when there is one (±3 decades otherwise)
    decades = 3.0 if unstable is None else min(8.0, max(3.0, math.log10(10 * unstable[0] / gain)))
    locus = root_locus(nominal, structure, gain, corner, decades=decades, per_decade=locus_points)
    _, zeros = split_zero(poles(nominal, structure, gain, corner), w_zero)
    nom = worst_min_damping([nominal], structure, gain, corner, w_zero)[0]
    used_band = (float(crit.omega[0]), float(crit.omega[-1])) if crit.omega.size else None
    return StrutDesign(structure, float(gain), corner, strut_controller(nominal, structure, gain, corner), nom, worst,
                       float(plants[int(np.argmin(per))].scale),
                       scales, tuple(per), _modes(nominal, locus), tuple(complex(z) for z in zeros),
                       _static_ratio(nominal, structure, gain, corner), locus, s.evaluations + len(plants),
                       time.perf_counter() - t0, objective, float(value), used_band, unstable)
