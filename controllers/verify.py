r"""Verification of a designed controller: poles and damping, Bode peaks, load-case responses,
modal controllability, FMU co-simulation (issue 5)."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from vibmodel.errors import InputError

from .nlp import load_terms
from .plant import Plant


def damping_table(sys: control.StateSpace) -> list:
    """Rows ``{wn (1/s), zeta, pole (re, im)}`` of ``control.damp`` (one row per pole, upper half)."""
    wn, zeta, poles = control.damp(sys, doprint=False)
    rows = []
    for w, z, p in zip(wn, zeta, poles, strict=True):
        if p.imag >= 0:
            rows.append(dict(wn=float(w), zeta=float(z), pole=[float(p.real), float(p.imag)]))
    return sorted(rows, key=lambda r: r["wn"])


def sigma_max(sys: control.StateSpace, omega: Any) -> np.ndarray:
    """Largest singular value of ``sys(jω)`` at each ``ω`` (1/s)."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
    out = []
    I = np.eye(A.shape[0])
    for w in np.atleast_1d(omega):
        G = C @ np.linalg.solve(1j * w * I - A, B) + D
        out.append(np.linalg.svd(G, compute_uv=False)[0])
    return np.asarray(out)


def peak_reductions(open_loop: control.StateSpace, closed: control.StateSpace, omega_peaks: Any) -> list:
    """At each open-loop resonance ``ω_k`` (1/s): the open-loop peak of σ_max (searched in ±3 %),
    the closed-loop σ_max maximum over the same band, and the reduction in dB."""
    rows = []
    for wk in omega_peaks:
        band = np.linspace(0.97 * wk, 1.03 * wk, 601)
        so, sc = sigma_max(open_loop, band), sigma_max(closed, band)
        rows.append(dict(omega=float(wk), open_peak=float(so.max()), closed_peak=float(sc.max()),
                         reduction_db=float(20 * np.log10(so.max() / sc.max()))))
    return rows


def pair_peak_reductions(open_loop: control.StateSpace, closed: control.StateSpace, omega_peaks: Any,
                         floor: float = 1e-2) -> list:
    """Per SISO pair (output i, input j) at each resonance: the reduction (dB) of the band peak of
    ``|T_ij|`` (±3 %); pairs whose open-loop band peak is below ``floor`` × the largest pair peak at
    that resonance (the mode hardly shows in that pair) are left out."""
    outs, ins = list(open_loop.output_labels), list(open_loop.input_labels)
    Ao, Bo, Co = (np.asarray(x, dtype=float) for x in (open_loop.A, open_loop.B, open_loop.C))
    Ac, Bc, Cc = (np.asarray(x, dtype=float) for x in (closed.A, closed.B, closed.C))
    rows = []
    for wk in omega_peaks:
        band = np.linspace(0.97 * wk, 1.03 * wk, 301)
        Go = np.array([np.abs(Co @ np.linalg.solve(1j * w * np.eye(Ao.shape[0]) - Ao, Bo)) for w in band]).max(axis=0)
        Gc = np.array([np.abs(Cc @ np.linalg.solve(1j * w * np.eye(Ac.shape[0]) - Ac, Bc)) for w in band]).max(axis=0)
        for i, j in zip(*np.nonzero(Go >= floor * Go.max()), strict=True):
            rows.append(dict(omega=float(wk), output=outs[i], input=ins[j], open_peak=float(Go[i, j]),
                             closed_peak=float(Gc[i, j]), reduction_db=float(20 * np.log10(Go[i, j] / Gc[i, j]))))
    return rows


def best_achievable_reduction(plant: Plant, omega_peaks: Any = None, band: float = 0.03, n: int = 301) -> list:
    r"""Upper bound on the peak reduction any linear controller on ``plant.controls`` can reach.

    Whatever the controller (feedback of any measurement, dynamic, even non-causal with full
    knowledge of the disturbances), the closed loop from ``d`` to ``z`` is
    ``T(jω) = G_zd(jω) + G_zu(jω) Q(jω)`` for some ``Q`` (``u = Q d``). Hence
    ``σ_max(T) ≥ min_Q σ_max(G_zd + G_zu Q) = σ_max((I − Π) G_zd)`` with ``Π`` the orthogonal projector
    on the range of ``G_zu(jω)``. For each open-loop resonance ``ω_k`` the reduction of the band
    peak (``ω_k(1 ± band)``; default ``ω_k``: the open-loop eigenpulsations, ascending) is therefore at most
    ``20 log10(max_band σ_max(G_zd) / max_band σ_max((I − Π)G_zd))`` dB (returned as ``bound_db``).
    """
    s = plant.sys
    A = np.asarray(s.A, dtype=float)
    ins, outs = list(s.input_labels), list(s.output_labels)
    B = np.asarray(s.B, dtype=float)
    C = np.asarray(s.C, dtype=float)[[outs.index(z) for z in plant.performance]]
    Bd = B[:, [ins.index(d) for d in plant.disturbances]]
    Bu = B[:, [ins.index(u) for u in plant.controls]]
    ev = np.linalg.eigvals(A)
    rows = []
    I = np.eye(A.shape[0])
    for wk in (np.sort(np.abs(ev[ev.imag > 0])) if omega_peaks is None else np.atleast_1d(omega_peaks)):
        op, res = 0.0, 0.0
        for w in np.linspace((1 - band) * wk, (1 + band) * wk, n):
            X = np.linalg.solve(1j * w * I - A, np.hstack([Bd, Bu]))
            Gd, Gu = C @ X[:, :Bd.shape[1]], C @ X[:, Bd.shape[1]:]
            Qm, _ = np.linalg.qr(Gu)
            R = Gd - Qm @ (Qm.conj().T @ Gd)
            op = max(op, np.linalg.svd(Gd, compute_uv=False)[0])
            res = max(res, np.linalg.svd(R, compute_uv=False)[0])
        rows.append(dict(omega=float(wk), open_peak=float(op), floor=float(res), bound_db=float(20 * np.log10(op / res))))
    return rows


def load_signal(loads: Any, names: Sequence[str], t: np.ndarray) -> np.ndarray:
    """Input array (len(names) × len(t)) of the loads (N) on the named inputs; phases are taken as zero
    (the loads of eq. 29 are sines)."""
    t = np.asarray(t, dtype=float)
    terms = load_terms(loads, names)
    U = np.repeat(terms.constant[:, None], t.size, axis=1)
    for k, a, w in terms.sinusoids:
        U[k] += a * np.sin(w * t)
    return U


def modal_participation(plant: Plant) -> list:
    r"""Modal controllability of the open loop from the actuators: for each mode ``k`` (ω_k, 1/s)
    the norm ``‖φ_kᵀ b‖`` of its modal input from the controls (mass-normalised shapes; units
    1/(kg^½)) relative to the largest over modes, and the PBH rank test ``rank [λI − A, B_u]``."""
    s = plant.sys
    A = np.asarray(s.A, dtype=float)
    Bu = np.asarray(s.B, dtype=float)[:, [list(s.input_labels).index(u) for u in plant.controls]]
    w, V = np.linalg.eig(A)
    Wl = np.linalg.inv(V)  # left eigenvectors (rows); a small dense matrix
    rows = []
    for k in np.argsort(np.abs(w)):
        if w[k].imag < 0:
            continue
        b = Wl[k] @ Bu
        pbh = np.linalg.matrix_rank(np.hstack([w[k] * np.eye(A.shape[0]) - A, Bu]), tol=1e-9 * np.linalg.norm(A))
        rows.append(dict(omega=float(abs(w[k])), modal_input=float(np.linalg.norm(b) * np.abs(w[k])), pbh_rank=int(pbh),
                         n=A.shape[0]))
    mx = max(r["modal_input"] for r in rows)
    for r in rows:
        r["relative"] = r["modal_input"] / mx
    return rows


@dataclass(frozen=True)
class CosimResult:
    """Co-simulation of plant and controller FMUs vs the python-control discrete closed loop."""

    t: np.ndarray
    fmu_outputs: np.ndarray
    reference_outputs: np.ndarray
    max_rel_error: float

    def to_dict(self) -> dict:
        return dict(steps=int(self.t.size), max_rel_error=self.max_rel_error)


def controller_first(plant_sys: control.StateSpace, controller: control.StateSpace) -> bool:
    """True when the exchange must read the controller first: the plant's outputs have feedthrough (a load
    cell reads the actuator force) and the controller has none (it has states: IFF)."""
    Dp = np.asarray(plant_sys.D, dtype=float)
    Dc = np.asarray(controller.D, dtype=float)
    return bool(np.any(Dp)) and controller.nstates > 0 and not np.any(Dc)


def discrete_reference(plant_sys: control.StateSpace, controller: control.StateSpace, h: float, D: np.ndarray,
                       n_steps: int) -> np.ndarray:
    r"""The FMU master loop's exact counterpart (sample-and-hold exchange every ``h`` s).

    Plant (inputs: disturbances then controls; outputs beginning with the controller's inputs,
    no feedthrough) and controller are ZOH-discretised with ``control.c2d``; at each ``t_k``:
    ``y_k = C_p x_k``, ``u_k = C_c ξ_k + D_c y_k``, then
    ``x_{k+1} = Φ_p x_k + Γ_p [d_k; u_k]``, ``ξ_{k+1} = Φ_c ξ_k + Γ_c y_k``. A plant with feedthrough
    (load cells) and a strictly proper controller (:func:`controller_first`): ``u_k = C_c ξ_k`` first, then
    ``y_k = C_p x_k + D_p [d_k; u_k]``.
    Returns rows ``[all plant outputs, u]`` at ``t_0 … t_{n−1}``.
    """
    Pd = control.c2d(plant_sys, h, "zoh")
    Ap, Bp, Cp, Dp = (np.asarray(x, dtype=float) for x in (Pd.A, Pd.B, Pd.C, Pd.D))
    nk = controller.nstates
    Dc = np.asarray(controller.D, dtype=float).reshape(controller.noutputs, controller.ninputs)
    first = controller_first(plant_sys, controller)
    if np.any(Dp) and not first:
        raise InputError("plant", "the co-simulated plant outputs must have no feedthrough (or the controller none)")
    if nk:
        Kd = control.c2d(controller, h, "zoh")
        Ak, Bk, Ck = (np.asarray(x, dtype=float) for x in (Kd.A, Kd.B, Kd.C))
    ny = controller.ninputs
    xp, xk = np.zeros(Ap.shape[0]), np.zeros(nk)
    out = []
    for k in range(n_steps):
        if first:       # u from the controller's state, then the plant's outputs with their feedthrough
            u = Ck @ xk
            y = Cp @ xp + Dp @ np.concatenate([D[:, k], u])
        else:
            y = Cp @ xp
            u = Dc @ y[:ny] + (Ck @ xk if nk else 0.0)
        out.append(np.concatenate([y, u]))
        xp = Ap @ xp + Bp @ np.concatenate([D[:, k], u])
        if nk:
            xk = Ak @ xk + Bk @ y[:ny]
    return np.array(out)


def sampled_loop(plant_sys: control.StateSpace, controller: control.StateSpace, loads: Any, h: float,
                 t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`discrete_reference` under ``loads`` sampled at ``t_k = k h``: returns ``(t, rows)``."""
    n = int(round(t_end / h))
    t = np.arange(n) * h
    din = [x for x in plant_sys.input_labels if x not in controller.output_labels]
    return t, discrete_reference(plant_sys, controller, h, load_signal(loads, din, t), n)


def cosimulate(plant_fmu: Any, controller_fmu: Any, plant_sys: control.StateSpace, controller: control.StateSpace,
               loads: Any, h: float = 1e-3, t_end: float = 0.5) -> CosimResult:
    """Master loop over two ``fmpy.fmi2.FMU2Slave`` objects exchanging signals each step.

    At each ``t_k``: read the plant outputs ``y``, set them on the controller, read its outputs
    ``u`` (a static gain has feedthrough: ``u = D_c y`` at once), set ``d_k`` and ``u`` on the
    plant, ``doStep`` both. ``plant_sys`` inputs: disturbances then controls; its outputs must
    begin with the controller's inputs. Returns :class:`CosimResult` against
    :func:`discrete_reference` (relative error per signal, scaled by its largest reference value).
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    n = int(round(t_end / h))
    t = np.arange(n) * h
    din = [x for x in plant_sys.input_labels if x not in controller.output_labels]
    D = load_signal(loads, din, t)
    y_names = list(plant_sys.output_labels)
    c_in = list(controller.input_labels)
    if y_names[:len(c_in)] != c_in:
        raise InputError("plant_sys", "its outputs must begin with the controller's inputs")
    u_names = list(controller.output_labels)
    slaves = []
    try:
        for path in (plant_fmu, controller_fmu):
            md = read_model_description(str(path))
            d = extract(str(path))
            s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=md.modelName)
            s.instantiate()
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.exitInitializationMode()
            vr = {v.name: v.valueReference for v in md.modelVariables}
            slaves.append((s, vr))
        (ps, pvr), (ks, kvr) = slaves
        vy = [pvr[m] for m in y_names]
        vcy = [kvr[m] for m in c_in]
        vu = [kvr[m] for m in u_names]
        vpd = [pvr[m] for m in din]
        vpu = [pvr[m] for m in u_names]
        rec = []
        first = controller_first(plant_sys, controller)
        for k in range(n):
            if first:
                u = ks.getReal(vu)
                ps.setReal(vpd, list(D[:, k]))
                ps.setReal(vpu, list(u))
                y = ps.getReal(vy)
                ks.setReal(vcy, list(y[:len(c_in)]))
            else:
                y = ps.getReal(vy)
                ks.setReal(vcy, list(y[:len(c_in)]))
                u = ks.getReal(vu)
                ps.setReal(vpd, list(D[:, k]))
                ps.setReal(vpu, list(u))
            rec.append(np.concatenate([y, u]))
            ps.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            ks.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        out = np.array(rec)
    finally:
        for s, _ in slaves:
            s.terminate()
            s.freeInstance()
    ref = discrete_reference(plant_sys, controller, h, D, n)
    scale = np.max(np.abs(ref), axis=0)
    scale[scale == 0] = 1.0
    err = float(np.max(np.abs(out - ref) / scale))
    return CosimResult(t, out, ref, err)
