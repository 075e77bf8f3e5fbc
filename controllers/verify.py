r"""Verification of a designed controller: poles and damping, Bode peaks, load-case responses,
modal controllability, FMU co-simulation (issue 5)."""
from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from vibmodel.errors import InputError

from .closedloop import closed_loop
from .design import PAPER_OMEGA, HarmonicLoads, paper_loads

#: forcing of the paper's seven load cases (method.md §9): ω sets (1/s); case 6 has all ω = 20π
SEVEN_CASES = {k: (PAPER_OMEGA if k != 6 else (20 * np.pi,) * 4) for k in range(1, 8)}


def damping_table(sys) -> list:
    """Rows ``{wn (1/s), zeta, pole (re, im)}`` of ``control.damp`` (one row per pole, upper half)."""
    wn, zeta, poles = control.damp(sys, doprint=False)
    rows = []
    for w, z, p in zip(wn, zeta, poles):
        if p.imag >= 0:
            rows.append(dict(wn=float(w), zeta=float(z), pole=[float(p.real), float(p.imag)]))
    return sorted(rows, key=lambda r: r["wn"])


def sigma_max(sys, omega) -> np.ndarray:
    """Largest singular value of ``sys(jω)`` at each ``ω`` (1/s)."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
    out = []
    I = np.eye(A.shape[0])
    for w in np.atleast_1d(omega):
        G = C @ np.linalg.solve(1j * w * I - A, B) + D
        out.append(np.linalg.svd(G, compute_uv=False)[0])
    return np.asarray(out)


def peak_reductions(open_loop, closed, omega_peaks) -> list:
    """At each open-loop resonance ``ω_k`` (1/s): the open-loop peak of σ_max (searched in ±3 %),
    the closed-loop σ_max maximum over the same band, and the reduction in dB."""
    rows = []
    for wk in omega_peaks:
        band = np.linspace(0.97 * wk, 1.03 * wk, 601)
        so, sc = sigma_max(open_loop, band), sigma_max(closed, band)
        rows.append(dict(omega=float(wk), open_peak=float(so.max()), closed_peak=float(sc.max()),
                         reduction_db=float(20 * np.log10(so.max() / sc.max()))))
    return rows


def harmonic_loads_case(case: int) -> HarmonicLoads:
    """Eq. (29) loads with the ω set of paper load case ``case`` (1 … 7)."""
    if case not in SEVEN_CASES:
        raise InputError("case", f"must be 1 … 7, got {case}")
    return paper_loads(SEVEN_CASES[case])


def load_signal(loads: HarmonicLoads, names, t) -> np.ndarray:
    """Input array (len(names) × len(t)) of the loads."""
    t = np.asarray(t, dtype=float)
    U = np.zeros((len(names), t.size))
    for i, n in enumerate(names):
        U[i] += loads.constant.get(n, 0.0)
    for n, a, w in loads.sinusoids:
        U[list(names).index(n)] += a * np.sin(w * t)
    return U


def time_responses(plant_open, plant, controller, t_end=2.0, dt=5e-4, cases=range(1, 8)) -> list:
    """For each load case: peak and RMS of every performance output, open vs closed loop, and the
    actuator-force peaks (``control.forced_response`` from rest)."""
    t = np.arange(0.0, t_end + dt / 2, dt)
    cl = closed_loop(plant, controller)
    ol = plant_open.sys[list(plant.performance), list(plant.disturbances)]
    nz = len(plant.performance)
    rows = []
    for case in cases:
        U = load_signal(harmonic_loads_case(case), plant.disturbances, t)
        yo = np.atleast_2d(control.forced_response(ol, t, U).outputs)
        yc = np.atleast_2d(control.forced_response(cl, t, U).outputs)
        po, pc = np.max(np.abs(yo), axis=1), np.max(np.abs(yc[:nz]), axis=1)
        ro, rc = np.sqrt(np.mean(yo ** 2, axis=1)), np.sqrt(np.mean(yc[:nz] ** 2, axis=1))
        f = yc[nz:nz + len(plant.controls)]
        rows.append(dict(case=case, outputs=list(plant.performance), open_peak=po.tolist(), closed_peak=pc.tolist(),
                         open_rms=ro.tolist(), closed_rms=rc.tolist(),
                         peak_reduction_db=float(20 * np.log10(np.max(po) / np.max(pc))),
                         rms_reduction_db=float(20 * np.log10(np.linalg.norm(ro) / np.linalg.norm(rc))),
                         force_peak=np.max(np.abs(f), axis=1).tolist()))
    return rows


def modal_participation(plant, measurements=None) -> list:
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


def discrete_reference(plant_sys, controller, h, D, n_steps):
    r"""The FMU master loop's exact counterpart: both systems ZOH-discretised (``control.c2d``),
    outputs exchanged once per step (no feedthrough ⇒ no algebraic loop, one-step exchange)."""
    Pd = control.c2d(plant_sys, h, "zoh")
    Kd = control.c2d(controller, h, "zoh")
    nd = D.shape[0]
    Ap, Bp, Cp = (np.asarray(x) for x in (Pd.A, Pd.B, Pd.C))
    Ak, Bk, Ck = (np.asarray(x) for x in (Kd.A, Kd.B, Kd.C))
    xp, xk = np.zeros(Ap.shape[0]), np.zeros(Ak.shape[0])
    ny = Bk.shape[1]
    out = []
    for k in range(n_steps):
        y = Cp @ xp                      # plant outputs at t_k (no feedthrough)
        u = Ck @ xk if Ak.size else np.zeros(Bp.shape[1] - nd)
        out.append(np.concatenate([y, u]))
        xp = Ap @ xp + Bp @ np.concatenate([D[:, k], u])
        if Ak.size:
            xk = Ak @ xk + Bk @ y[:ny]
    return np.array(out)


def cosimulate(plant_fmu, controller_fmu, plant_sys, controller, loads: HarmonicLoads, h=1e-3, t_end=0.5):
    """Master loop over two ``fmpy.fmi2.FMU2Slave`` objects exchanging signals each step.

    ``plant_sys`` inputs: disturbances then controls; its outputs must begin with the
    controller's inputs. Returns :class:`CosimResult` against :func:`discrete_reference`.
    """
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    if np.any(np.asarray(controller.D)):
        raise InputError("controller", "co-simulation needs a controller without feedthrough (D = 0)")
    n = int(round(t_end / h))
    t = np.arange(n) * h
    din = [x for x in plant_sys.input_labels if x not in controller.output_labels]
    D = load_signal(loads, din, t)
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
        y_names = list(controller.input_labels)
        u_names = list(controller.output_labels)
        rec = []
        for k in range(n):
            y = ps.getReal([pvr[m] for m in y_names])
            u = ks.getReal([kvr[m] for m in u_names])
            rec.append(np.concatenate([y, u]))
            ps.setReal([pvr[m] for m in din], list(D[:, k]))
            ps.setReal([pvr[m] for m in u_names], list(u))
            ks.setReal([kvr[m] for m in y_names], list(y))
            ps.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            ks.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        out = np.array(rec)
    finally:
        for s, _ in slaves:
            s.terminate()
            s.freeInstance()
    order = [list(plant_sys.output_labels).index(m) for m in controller.input_labels]
    sys_y = plant_sys[[plant_sys.output_labels[i] for i in order], list(plant_sys.input_labels)]
    ref = discrete_reference(sys_y, controller, h, D, n)
    scale = np.max(np.abs(ref), axis=0)
    scale[scale == 0] = 1.0
    err = float(np.max(np.abs(out - ref) / scale))
    return CosimResult(t, out, ref, err)
