r"""The CasADi structures (``static``, ``decentralised``, ``dynamic``) on the actuated struts' own sensors.

:func:`strut_design` turns a :class:`controllers.StrutPlant` into a :class:`controllers.Plant` that
:func:`controllers.design` takes, designs on it and hands back a controller on the struts' signals:

* ``sensors="forces"``: the measurement is the **integrated compression** ``y_i = −∫N_i dt`` (N·s), a
  plant state (``ẏ = −N = −C_N x − D_Nu u``), so that the measurement has no feedthrough from ``u``
  (the load cell's ``N`` has: ``N = k_a(R q + C_a u) + c_a R q̇ − u``). Then ``u = −K y``: the
  ``decentralised`` structure (``K = diag(g_i)``) is IFF with one gain per strut, ``K = g I`` is
  :func:`controllers.design_struts`'s IFF, ``static`` the full matrix, ``dynamic`` (order ``n_c``) adds
  states. The exported controller reads ``N`` and contains the integrator:
  ``ẋ = [[0, 0], [B_c, A_c]] x + [−I; 0] N``, ``u = [D_c, C_c] x``.
* ``sensors="rates"``: the measurement is ``v = R q̇`` (m/s): ``decentralised`` is DVF on ``v``.

Disturbance: the wrench at ``O`` (``F_X … M_Z``, N, N·m); performance: the platform velocity
``θ̇, δ̇`` (rad/s, m/s) — the ``h2`` objective is their plain SI H2 norm. The robust set is the same as
the one-gain designs' (body mass and inertia scaled). The ``dynamic`` design is warm-started from the
IFF (forces) or DVF-on-``v`` (rates) design of :func:`controllers.design_struts` on the same plant set,
which it contains (``n_c`` extra states unobservable, ``D_c = −g I``), so its worst-case smallest
damping ratio is never below that design's (the trust-region refinement keeps its best checked iterate).
Zero-frequency poles (IFF on struts that alone hold the platform) make the damping constraints
ill-posed here: such plants are refused with a clear error.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from vibmodel.errors import InputError
from vibmodel.mechanics.screws import DELTA_LABELS, WRENCH_LABELS, WRENCH_UNITS

from .design import design
from .iff import design_struts
from .plant import Plant
from .result import Design, static_controller
from .root_locus import open_loop_pulsations
from .strut_objectives import loop_io
from .struts import StrutPlant, iff_zeros

SENSORS = ("forces", "rates")
CASADI_STRUCTURES = ("static", "decentralised", "dynamic")


@dataclass(frozen=True)
class StrutSite:
    """An actuated strut as :func:`controllers.design` sees it (a label; not a joint-rate actuator)."""

    label: str


def augmented_plant(sp: StrutPlant, sensors: str = "forces") -> Plant:
    """The :class:`controllers.Plant` of ``sp`` with the measurements of ``sensors`` (module docstring)."""
    if sensors not in SENSORS:
        raise InputError("sensors", f"must be one of {list(SENSORS)}, got {sensors!r}")
    m = sp.matrices
    A, Bu = m["A"], m["Bu"]
    na, nx = len(sp.actuators), A.shape[0]
    io = loop_io(sp, None)
    Bw, Cv = io.Bw, io.Cv
    labels = [a.label for a in sp.actuators]
    if sensors == "forces":
        CN, DN = m["N"]
        A = np.block([[A, np.zeros((nx, na))], [-CN, np.zeros((na, na))]])
        Bu = np.vstack([Bu, -DN])
        Bw = np.vstack([Bw, np.zeros((na, 6))])
        Cy = np.hstack([np.zeros((na, nx)), np.eye(na)])
        Cv = np.hstack([Cv, np.zeros((6, na))])
        meas = [f"wc_{s}" for s in labels]
        units = {y: "N.s" for y in meas}
    else:
        Cy = m["v"][0]
        meas = list(sp.rates)
        units = {y: "m/s" for y in meas}
    perf = [f"{s}_dot" for s in DELTA_LABELS]
    units.update(dict(zip(WRENCH_LABELS, WRENCH_UNITS, strict=True)))
    units.update({p: ("rad/s" if p.startswith("theta") else "m/s") for p in perf})
    units.update({u: "N" for u in sp.controls})
    C = np.vstack([Cy, Cv])
    D = np.zeros((C.shape[0], 6 + na))
    states = [f"x{i}" for i in range(A.shape[0])]
    sys = control.ss(A, np.hstack([Bw, Bu]), C, D, inputs=list(WRENCH_LABELS) + list(sp.controls),
                     outputs=meas + perf, states=states, name="strut_plant_augmented")
    return Plant(sys, tuple(WRENCH_LABELS), tuple(sp.controls), tuple(meas), tuple(perf),
                 tuple(StrutSite(s) for s in labels), np.zeros((na, na)), sp.model, units, tuple(meas))


def force_controller(K: control.StateSpace, sp: StrutPlant) -> control.StateSpace:
    """The controller ``K`` on ``y = −∫N`` as one on the load cells ``N`` (module docstring)."""
    na = len(sp.actuators)
    nc = K.nstates
    Ac = np.asarray(K.A, dtype=float).reshape(nc, nc)
    Bc = np.asarray(K.B, dtype=float).reshape(nc, na)
    Cc = np.asarray(K.C, dtype=float).reshape(na, nc)
    Dc = np.asarray(K.D, dtype=float).reshape(na, na)
    A = np.block([[np.zeros((na, na)), np.zeros((na, nc))], [Bc, Ac]])
    B = np.vstack([-np.eye(na), np.zeros((nc, na))])
    C = np.hstack([Dc, Cc])
    return control.ss(A, B, C, np.zeros((na, na)), inputs=list(sp.forces), outputs=list(sp.controls),
                      states=[f"xc_{i}" for i in range(na + nc)], name="controller")


def _warm_start(plants: Sequence[StrutPlant], sensors: str, p: Plant) -> Design:
    """The one-gain design on ``plants`` (nominal first) as a :class:`Design` of ``p``'s signals, ``u = −g I y``:
    IFF (forces), or DVF's gain as a static gain on ``v`` (rates; exactly DVF where ``C_a = 0``)."""
    d = design_struts(plants[0], "iff" if sensors == "forces" else "dvf", robust=list(plants[1:]),
                      mass_scales=(plants[0].scale,))
    K = static_controller(d.gain * np.eye(len(plants[0].actuators)), p.measurements, p.controls)
    return Design(K, "decentralised", "min-damping", dict(g=[d.gain] * len(plants[0].actuators)),
                  d.worst_case_min_damping_ratio, d.worst_case_min_damping_ratio, (), (), 0, d.solve_time,
                  f"one-gain {d.structure} design", d.worst_case_min_damping_ratio, True)


def strut_design(sp: StrutPlant, structure: str, objective: str = "min-damping", sensors: str = "forces",
                 order: int | None = None, mass_scales: Sequence[float] | None = (0.5, 1.0, 2.0),
                 min_damping: float = 0.02, **kw: Any) -> tuple[Design, control.StateSpace]:
    """``(design, controller)``: :func:`controllers.design` of ``structure`` on the augmented strut plants
    (module docstring) over the mass scales; ``controller`` reads ``N_*`` (forces) or ``v_*`` (rates).

    Raises
    ------
    InputError
        Unknown structure/sensors, or force sensors on struts that alone hold the platform (zero IFF zeros).
    """
    if structure not in CASADI_STRUCTURES:
        raise InputError("structure", f"must be one of {list(CASADI_STRUCTURES)}, got {structure!r}")
    if sensors == "forces" and float(np.min(iff_zeros(sp))) <= 1e-6 * float(open_loop_pulsations(sp)[-1]):
        raise InputError("sensors", "the struts alone hold the platform (IFF zeros at 0: zero-frequency poles); "
                         "the CasADi designs on force sensors need joint stiffness (flexures): use the one-gain "
                         "iff structure or the rate sensors")
    scales = tuple(mass_scales) if mass_scales else (1.0,)
    plants = [sp if s == sp.scale else sp.scaled(s) for s in scales]
    aug = [augmented_plant(q, sensors) for q in plants]
    i = int(np.argmin(np.abs(np.log(np.asarray(scales) / sp.scale))))
    nominal, robust = aug[i], [a for k, a in enumerate(aug) if k != i]
    warm = [_warm_start([plants[i]] + [q for k, q in enumerate(plants) if k != i], sensors, nominal)] \
        if structure == "dynamic" else []
    d = design(nominal, structure, objective, order=order, robust=robust, min_damping=min_damping,
               warm_start=warm, **kw)
    K = force_controller(d.controller, plants[i]) if sensors == "forces" else d.controller
    return d, K
