r"""The damping report of ``vibmodel damp``: what a control engineer checks in a designed controller.

:func:`analyse` computes every number (SI units; pulsations ω in 1/s, frequencies f = ω/2π in Hz)
from the design plants and the controller, :func:`render` writes the self-contained HTML page
(the shared vibmodel style, inline SVG figures, the numbers also embedded as JSON). Sections:

* headline — the worst damping ratio over the robust set next to the nominal one, IPOPT's status
  and iteration count;
* per-channel Bode plots, open vs closed loop: magnitude in dB re 1 (unit of the channel) and phase
  in degrees, on ω (1/s) with a frequency axis in Hz; the channels shown are, for every
  disturbance, the performance output in which it shows most (largest open-loop peak);
* the controller: its gain table (rows the actuator forces, columns the measurements, with units)
  and its own frequency response;
* MIMO stability margins at the plant input (loop broken at the actuators, ``L = −C G_yu``):
  the balanced disk margin (``control.disk_margins``), the per-loop gain and phase margins with
  the other loops closed (``control.stability_margins``), and the peak of the input sensitivity
  ``S = (I + L)⁻¹``;
* the closed-loop poles, the robust table over the masses, each resonance peak's reduction next to
  the bound any linear controller on the same actuators can reach, and the actuator forces under
  the loads (steady-state harmonic bound and time-domain peak from rest).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import control
import numpy as np

from controllers import Plant, closed_loop
from controllers.verify import best_achievable_reduction, damping_table, load_signal, peak_reductions

from .style import esc, figure, page, section, table
from .svgplot import PALETTE, Curve, Marker, bode_svg


def _freq_response(sys: control.StateSpace, omega: np.ndarray) -> np.ndarray:
    """``G(jω)`` stacked over ``ω`` (n_ω × outputs × inputs)."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
    D = D.reshape(C.shape[0], B.shape[1]) if D.size else np.zeros((C.shape[0], B.shape[1]))
    if A.shape[0] == 0:
        return np.broadcast_to(D.astype(complex), (omega.size,) + D.shape).copy()
    M = 1j * omega[:, None, None] * np.eye(A.shape[0])[None] - A[None]
    return C[None] @ np.linalg.solve(M, np.broadcast_to(B, (omega.size,) + B.shape)) + D[None]


def frequency_grid(resonances: Sequence[float], n: int = 1500) -> np.ndarray:
    """Log grid from a third of the lowest to three times the highest resonance (1/s), refined at each."""
    w0, w1 = min(resonances), max(resonances)
    parts = [np.logspace(np.log10(w0 / 3), np.log10(3 * w1), n)]
    parts += [np.linspace(0.97 * w, 1.03 * w, 61) for w in resonances]
    return np.unique(np.concatenate(parts))


def channels(plant: Plant, omega: np.ndarray) -> list[tuple[str, str]]:
    """For every disturbance, the performance output in which it shows most (largest open-loop peak
    of |G|) among the outputs not shown yet, so that each channel shows another output."""
    G = np.abs(_freq_response(plant.sys[list(plant.performance), list(plant.disturbances)], omega)).max(axis=0)
    out: list[tuple[str, str]] = []
    for j, d in enumerate(plant.disturbances):
        free = [i for i, z in enumerate(plant.performance) if z not in {o for o, _ in out}] or \
            list(range(len(plant.performance)))
        out.append((plant.performance[max(free, key=lambda i: G[i, j])], d))
    return out


def finite_or_none(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by None (strict JSON: no NaN, no Infinity)."""
    if isinstance(obj, dict):
        return {k: finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_or_none(v) for v in obj]
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def loop_transfer(plant: Plant, controller: control.StateSpace, omega: np.ndarray) -> np.ndarray:
    """``L(jω) = −C(jω) G_yu(jω)`` at the plant input (n_ω × n_u × n_u), negative-feedback convention."""
    Gyu = _freq_response(plant.sys[list(controller.input_labels), list(plant.controls)], omega)
    Cw = _freq_response(controller, omega)
    return -Cw @ Gyu


def _loop_ss(plant: Plant, controller: control.StateSpace) -> control.StateSpace:
    G = plant.sys[list(controller.input_labels), list(plant.controls)]
    raw = [control.ss(*(np.asarray(m, dtype=float) for m in (s.A, s.B, s.C, s.D))) if s.nstates else
           control.ss([], [], [], np.asarray(s.D, dtype=float)) for s in (G, controller)]
    return -1 * control.series(raw[0], raw[1])


#: why a MIMO disk margin is missing from a report (python-control needs SLICOT's ab13md for it)
NO_SLYCOT = "not computed: the MIMO disk margin needs slycot (SLICOT), pip install 'vibmodel[robust]'"


def disk_margins(loop: control.StateSpace, omega: np.ndarray) -> dict:
    """The balanced disk margin of the loop transfer ``loop`` over ``omega`` (1/s): ``disk_margin`` α,
    ``disk_gain_margin`` (×) and ``_db``, ``disk_phase_margin_deg``; for a MIMO loop without slycot (an
    optional extra) all four are None and ``disk_margin_note`` says why (None alone would read as ∞)."""
    try:
        dm, dgm, dpm = control.disk_margins(loop, omega, skew=0.0)
    except control.ControlMIMONotImplemented:   # MIMO and slycot is not installed
        return dict(disk_margin=None, disk_gain_margin_db=None, disk_gain_margin=None, disk_phase_margin_deg=None,
                    disk_margin_note=NO_SLYCOT)
    return dict(disk_margin=float(dm), disk_gain_margin_db=float(dgm), disk_gain_margin=float(10 ** (dgm / 20)),
                disk_phase_margin_deg=float(dpm))


def margins(plant: Plant, controller: control.StateSpace, omega: np.ndarray) -> dict:
    """Disk margin, per-loop gain/phase margins (other loops closed) and the input-sensitivity peak."""
    L = loop_transfer(plant, controller, omega)
    nu = L.shape[1]
    Ident = np.eye(nu)
    S = np.linalg.inv(Ident[None] + L)
    sv = np.linalg.svd(S, compute_uv=False)[:, 0]
    k = int(np.argmax(sv))
    disk = disk_margins(_loop_ss(plant, controller), omega)
    loops = []
    for i in range(nu):
        o = [j for j in range(nu) if j != i]
        Li = L[:, i, i] - np.einsum("wa,wab,wb->w", L[:, i, o], np.linalg.inv(Ident[None][:, o][:, :, o] + L[:, o][:, :, o]),
                                    L[:, o, i])
        gm, pm, _, wpc, wgc, _ = control.stability_margins(control.frd(Li, omega))
        loops.append(dict(actuator=plant.controls[i], gain_margin=float(gm), phase_margin_deg=float(pm),
                          phase_crossover=float(wpc), gain_crossover=float(wgc)))
    return dict(**disk, sensitivity_peak=float(sv[k]), sensitivity_peak_omega=float(omega[k]), loops=loops)


def force_peaks(plant: Plant, controller: control.StateSpace, loads: Any, t_end: float = 0.5,
                dt: float = 2e-4) -> list[float]:
    """Peak of each actuator force (N) over ``t_end`` s from rest under ``loads`` (``control.forced_response``)."""
    t = np.arange(0.0, t_end + dt / 2, dt)
    cl = closed_loop(plant, controller)
    y = np.atleast_2d(control.forced_response(cl, t, load_signal(loads, plant.disturbances, t)).outputs)
    iu = [list(cl.output_labels).index(u) for u in plant.controls]
    return [float(v) for v in np.max(np.abs(y[iu]), axis=1)]


def robust_rows(plants: Sequence[Plant], masses: Sequence[float], controller: control.StateSpace) -> list[dict]:
    """Per design plant: mass (kg), smallest closed-loop ζ, largest real part (1/s), smallest peak reduction (dB)."""
    rows = []
    for q, m in zip(plants, masses, strict=True):
        c = closed_loop(q, controller)
        pr = peak_reductions(q.sys[list(q.performance), list(q.disturbances)],
                             c[list(q.performance), list(q.disturbances)], q.model.modes().eigenpulsations)
        _, z, poles = control.damp(c, doprint=False)
        rows.append(dict(mass=float(m), min_damping_ratio=float(np.min(z)), max_real_pole=float(np.max(np.real(poles))),
                         min_peak_reduction_db=float(min(r["reduction_db"] for r in pr))))
    return rows


def analyse(plants: Sequence[Plant], masses: Sequence[float], nominal: int, design: Any, loads: Any) -> dict:
    """Every number of the damping report (JSON-ready), for the design plants ``plants`` (shell
    masses ``masses`` in kg, ``plants[nominal]`` the nominal one) and the designed ``design``."""
    p = plants[nominal]
    K = design.controller
    cl = closed_loop(p, K)
    ol = p.sys[list(p.performance), list(p.disturbances)]
    clz = cl[list(p.performance), list(p.disturbances)]
    omegas = p.model.modes().eigenpulsations
    peaks = peak_reductions(ol, clz, omegas)
    bound = best_achievable_reduction(p, omegas)
    robust = robust_rows(plants, masses, K)
    worst = min(robust, key=lambda r: r["min_damping_ratio"])
    omega = frequency_grid(list(omegas))
    D = np.asarray(K.D, dtype=float).reshape(K.noutputs, K.ninputs)
    return finite_or_none(dict(
        worst_case_min_damping_ratio=worst["min_damping_ratio"], worst_case_mass=worst["mass"],
        nominal_min_damping_ratio=robust[nominal]["min_damping_ratio"], nominal_mass=float(masses[nominal]),
        closed_loop_poles=damping_table(cl),
        resonances=[r["omega"] for r in peaks],
        peak_reduction_db=[r["reduction_db"] for r in peaks],
        peak_reduction_bound_db=[b["bound_db"] for b in bound],
        robust=robust,
        margins=margins(p, K, omega),
        peak_force_harmonic_bound=[float(v) for v in design.peak_force],
        peak_force_time_domain=force_peaks(p, K, loads),
        controller=dict(states=int(K.nstates), inputs=list(K.input_labels), outputs=list(K.output_labels),
                        D=D.tolist(), units={s: p.units.get(s, "") for s in list(K.input_labels) + list(K.output_labels)}),
        channels=[dict(output=z, input=d, unit=f"{p.units.get(z, '')}/{p.units.get(d, '')}")
                  for z, d in channels(p, omega)],
    ))


# --------------------------------------------------------------------------------- figures
def bode_figure(plant: Plant, closed: control.StateSpace, output: str, inp: str, omega: np.ndarray,
                resonances: Sequence[float]) -> str:
    """Inline SVG Bode diagram of ``inp → output``, open vs closed loop (dB re 1 unit, degrees, 1/s and Hz)."""
    unit = f"{plant.units.get(output, '')}/{plant.units.get(inp, '')}"
    Go = _freq_response(plant.sys[[output], [inp]], omega)[:, 0, 0]
    Gc = _freq_response(closed[[output], [inp]], omega)[:, 0, 0]
    marks = [Marker(float(w), f"{w:.1f}") for w in sorted(resonances)]
    return bode_svg(omega, [Curve("open loop", Go, PALETTE[0]), Curve("closed loop", Gc, PALETTE[1])], unit, marks,
                    title=f"{inp} → {output}")


def controller_figures(plant: Plant, controller: control.StateSpace, omega: np.ndarray) -> list[str]:
    """The controller's own frequency response, one SVG diagram per measurement unit: for each
    actuator the measurement of that unit with the largest gain (N per unit)."""
    Cw = _freq_response(controller, omega)
    ins = list(controller.input_labels)
    figs = []
    for unit in sorted({plant.units.get(y, "") for y in ins}):
        cols = [j for j, y in enumerate(ins) if plant.units.get(y, "") == unit]
        curves = []
        for i, u in enumerate(controller.output_labels):
            j = cols[int(np.argmax(np.abs(Cw[:, i, cols]).max(axis=0)))]
            curves.append(Curve(f"{u} / {ins[j]}", Cw[:, i, j], PALETTE[i % len(PALETTE)]))
        per = f"({unit})" if "/" in unit else unit
        figs.append(bode_svg(omega, curves, f"{plant.units.get(controller.output_labels[0], 'N')}/{per}",
                             title=f"controller, from the {unit} sensors"))
    return figs


# ---------------------------------------------------------------------------------- page
def _headline(a: dict, design: Any) -> str:
    return (f"<p class='note'>Worst damping ratio over the robust set "
            f"<b>ζ_min = {a['worst_case_min_damping_ratio']:.4f}</b> (shell mass {a['worst_case_mass']:g} kg); nominal "
            f"({a['nominal_mass']:g} kg) ζ_min = {a['nominal_min_damping_ratio']:.4f}. Controller: {esc(design.structure)}, "
            f"objective {esc(design.objective)}, {a['controller']['states']} states. IPOPT: status "
            f"<code>{esc(design.status)}</code>, {design.iterations} iterations, design {design.solve_time:.2f} s.</p>")


def _gains_table(a: dict) -> str:
    c = a["controller"]
    if c["states"]:
        return "<p>A dynamic controller: its matrices are in <code>controller.npz</code>; its response is below.</p>"
    header = ["measurement y (unit)"] + [f"{u} per unit of y ({c['units'][u]}/unit)" for u in c["outputs"]]
    D = np.asarray(c["D"], dtype=float)
    rows = [[f"{y} ({c['units'][y]})"] + [f"{v:.4g}" for v in D[:, j]] for j, y in enumerate(c["inputs"])]
    return table(header, rows, "static gain u = D y (D = −K): N per m from displacements, N per m/s from velocities")


def _num(v: Any, fmt: str) -> str:
    """``v`` formatted, or "∞" where the JSON holds None (an infinite margin, no crossover)."""
    return "∞" if v is None else format(v, fmt)


def _margin_section(a: dict) -> str:
    m = a["margins"]
    rows = [[r["actuator"], _num(r["gain_margin"], ".3g"), _num(r["phase_margin_deg"], ".1f"),
             _num(r["gain_crossover"], ".1f")] for r in m["loops"]]
    disk = (f"Balanced disk margin {esc(m['disk_margin_note'])}; " if m.get("disk_margin_note") else
            f"Balanced disk margin α = {_num(m['disk_margin'], '.3f')}: the loop stays stable for any "
            f"simultaneous gain change at every actuator within ×1/{_num(m['disk_gain_margin'], '.3f')} … "
            f"×{_num(m['disk_gain_margin'], '.3f')} ({_num(m['disk_gain_margin_db'], '.2f')} dB) or phase change "
            f"within ±{_num(m['disk_phase_margin_deg'], '.1f')}° (∞: no limit); ")
    return (f"<p>{disk}peak of the input sensitivity "
            f"‖S‖∞ = {m['sensitivity_peak']:.3f} at ω = {m['sensitivity_peak_omega']:.1f} 1/s.</p>"
            + table(["loop (others closed)", "gain margin (×)", "phase margin (deg)", "gain crossover (1/s)"], rows,
                    "per-loop margins (∞: no crossover; a gain margin < 1 is a reduction margin: the loop "
                    "stays stable down to that factor)"))


def _table_sections(a: dict) -> list[str]:
    poles = table(["ω_n (1/s)", "f_n (Hz)", "ζ"], [[f"{r['wn']:.2f}", f"{r['wn'] / (2 * np.pi):.2f}",
                                                     f"{r['zeta']:.4f}"] for r in a["closed_loop_poles"]])
    order = np.argsort(a["resonances"])
    peaks = table(["resonance (1/s)", "reduction (dB)", "bound, any controller (dB)"],
                  [[f"{a['resonances'][k]:.2f}", f"{a['peak_reduction_db'][k]:.1f}",
                    f"{a['peak_reduction_bound_db'][k]:.1f}"] for k in order],
                  "σ_max of disturbance → performance, band ±3 % around each open-loop resonance")
    robust = table(["shell mass (kg)", "min ζ", "largest Re λ (1/s)", "min peak reduction (dB)"],
                   [[f"{r['mass']:g}", f"{r['min_damping_ratio']:.4f}", f"{r['max_real_pole']:.1f}",
                     f"{r['min_peak_reduction_db']:.1f}"] for r in a["robust"]])
    forces = table(["actuator", "steady-state harmonic bound (N)", "peak from rest, 0.5 s (N)"],
                   [[u, _num(h, ".3g"), f"{t:.3g}"] for u, h, t in zip(a["controller"]["outputs"],
                                                                     a["peak_force_harmonic_bound"],
                                                                     a["peak_force_time_domain"], strict=True)])
    return [section("poles", "Closed-loop poles (nominal)", poles), section("peaks", "Resonance peaks", peaks),
            section("robust", "Robust set", robust), section("forces", "Actuator forces under the loads", forces)]


def render(a: dict, design: Any, plant: Plant, title: str, structural_damping: float) -> str:
    """The self-contained HTML page of the analysis ``a`` (:func:`analyse`) of ``design`` on ``plant``."""
    omega = frequency_grid(a["resonances"])
    cl = closed_loop(plant, design.controller)
    bodes = "".join(figure(bode_figure(plant, cl, c["output"], c["input"], omega, a["resonances"]),
                           f"{c['input']} → {c['output']} ({c['unit']}): magnitude in dB re 1 {c['unit']}, phase in degrees")
                    for c in a["channels"])
    intro = (f"<p>Open-loop reference: {100 * structural_damping:g} % modal structural damping. Channels: for each "
             "disturbance, the performance output in which it shows most (largest open-loop peak), a different "
             "output for each; every other pair is in <code>closed_loop.npz</code>.</p>")
    ctrl = "".join(figure(f) for f in controller_figures(plant, design.controller, omega))
    sections = [section("summary", "Summary", _headline(a, design)),
                section("bode", "Bode, open vs closed loop", intro + bodes),
                section("controller", "Controller", _gains_table(a) + ctrl),
                section("margins", "Stability margins (loop broken at the actuators)", _margin_section(a)),
                *_table_sections(a)]
    return page(title, sections, subtitle="vibmodel damp", data=a)
