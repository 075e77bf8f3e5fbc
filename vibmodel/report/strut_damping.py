r"""The damping report of the strut structures (``vibmodel damp --structure iff|iff-hpf|dvf|inertial``).

:func:`analyse_struts` computes every number (SI; pulsations in 1/s): the design's figures
(:meth:`controllers.StrutDesign.to_dict`), per-mode open-loop pulsation, IFF zero, Preumont's
``ζ_max = (ω − z)/(2z)`` and the achieved ratio; the MIMO stability margins with the loop broken at
the actuators (:func:`vibmodel.report.damping.margins`: balanced disk margin, per-loop margins,
input-sensitivity peak); the static stiffness kept; the transmissibility (base → platform) and the
compliance (wrench → platform displacement), open and closed loop (:mod:`controllers.strut_objectives`).
:func:`render_struts` writes the self-contained HTML page (root locus as an embedded PNG, the
frequency responses as inline SVG).
"""
from __future__ import annotations

import base64
from typing import Any

import numpy as np

from controllers import StrutDesign, StrutPlant
from controllers.root_locus import min_damping, open_loop_pulsations, zero_threshold
from controllers.strut_objectives import compliance, length_scale, loop_io, scaled_peak, transmissibility

from .damping import disk_margins, finite_or_none, frequency_grid, loop_transfer, margins
from .style import esc, figure, page, png_img, section, table
from .svgplot import PALETTE, Curve, Marker, bode_svg

#: the vertical channel shown: platform δZ (output 5) per base δZ (input 5, transmissibility) or per F_Z (wrench
#: input 2, compliance)
VERTICAL = 5
F_Z = 2


def _responses(plant: StrutPlant, K: Any, omega: np.ndarray) -> dict:
    """Open- and closed-loop (controller ``K``) transmissibility and compliance on ``omega`` (complex arrays)."""
    io_o, io_c = loop_io(plant, None), loop_io(plant, None, controller=K)
    out = dict(C_open=compliance(io_o, omega), C_closed=compliance(io_c, omega))
    if io_o.Ba is not None:
        out.update(T_open=transmissibility(io_o, omega), T_closed=transmissibility(io_c, omega))
    return out


def _peaks(H: np.ndarray, omega: np.ndarray, L: float, wrench: bool = False) -> dict:
    """Peak of the scaled σ_max and of the vertical channel; ``wrench``: ``H`` per wrench ``[F; M]`` (compliance,
    scaled to m/N with moments as ``M/L``), else per motion screw (transmissibility, dimensionless)."""
    if wrench:
        pk, k = scaled_peak(L * H, L)      # S (L H) S⁻¹ = S H diag(1, 1, 1, L, L, L): moments per M/L
        v = np.abs(H[:, VERTICAL, F_Z])
    else:
        pk, k = scaled_peak(H, L)
        v = np.abs(H[:, VERTICAL, VERTICAL])
    j = int(np.argmax(v))
    return dict(peak=pk, peak_omega=float(omega[k]), vertical_peak=float(v[j]), vertical_peak_omega=float(omega[j]))


def static_stiffness_note(d: StrutDesign) -> str:
    """One sentence on the static stiffness the controller keeps (the loss pure IFF causes)."""
    r = d.static_stiffness_ratio
    if d.structure == "iff":
        kept = "none: the platform is a mechanism without its struts" if not r > 0 else \
            f"{r:.3g} of the open loop's (in the softest direction: what the joints' own stiffness holds)"
        return (f"Pure IFF removes the static stiffness of the actuated struts (at DC each acts as k_a in series "
                f"with a dashpot k_a/g): static stiffness kept {kept}; "
                f"{len(d.zero_frequency_poles)} zero-frequency poles (not counted as damped).")
    if d.structure == "iff-hpf":
        return (f"The high-pass keeps ω_c/(ω_c + g) of each strut's k_a at DC: smallest static stiffness ratio "
                f"(closed/open loop) {r:.3g}.")
    return f"{d.structure} leaves the static stiffness unchanged (ratio {r:.3g})."


def margin_grid(resonances: list[float], n: int = 240) -> np.ndarray:
    """Pulsations (1/s) of the margins: a log grid from a third of the lowest to 3× the highest resonance with
    the resonances themselves (the MIMO disk margin costs one SLICOT ``ab13md`` per point)."""
    return np.unique(np.concatenate([np.geomspace(min(resonances) / 3, 3 * max(resonances), n), resonances]))


def safe_margins(plant: StrutPlant, K: Any, omega: np.ndarray) -> dict:
    """:func:`vibmodel.report.damping.margins` on ``omega``; where python-control's per-loop search finds no
    bracket (a loop gain that never crosses 1 on a lossless mechanism), the disk margin and the
    sensitivity peak alone."""
    try:
        return margins(plant, K, omega)  # type: ignore[arg-type]  # duck-typed: sys, controls
    except RuntimeError as e:
        import control
        L = loop_transfer(plant, K, omega)  # type: ignore[arg-type]
        sv = np.linalg.svd(np.linalg.inv(np.eye(L.shape[1])[None] + L), compute_uv=False)[:, 0]
        k = int(np.argmax(sv))
        G = plant.sys[list(K.input_labels), list(plant.controls)]
        loop = -1 * control.series(control.ss(G.A, G.B, G.C, G.D), control.ss(
            *(np.asarray(m, dtype=float) for m in (K.A, K.B, K.C, K.D)))
            if K.nstates else control.ss([], [], [], np.asarray(K.D, dtype=float)))
        return dict(**disk_margins(loop, omega), sensitivity_peak=float(sv[k]), sensitivity_peak_omega=float(omega[k]),
                    loops=[], loops_note=f"per-loop margins not computed ({e})")


def analyse_struts(plant: StrutPlant, d: StrutDesign) -> dict:
    """Every number of the strut damping report (JSON-ready; ``plant`` the nominal plant, with wrench and,
    for the transmissibility, base inputs)."""
    w = open_loop_pulsations(plant)
    w = w[w > 0]
    omega = frequency_grid(list(w), n=600)
    L = length_scale(plant)
    r = _responses(plant, d.controller, omega)
    a = d.to_dict()
    a.update(margins=safe_margins(plant, d.controller, margin_grid(list(w))), static_stiffness=static_stiffness_note(d), length_scale=L,
             compliance=dict(open=_peaks(r["C_open"], omega, L, True), closed=_peaks(r["C_closed"], omega, L, True)),
             resonances=[float(v) for v in w])
    if "T_open" in r:
        a["transmissibility"] = dict(open=_peaks(r["T_open"], omega, L), closed=_peaks(r["T_closed"], omega, L))
    a["stability"] = ("guaranteed for every gain > 0 (collocated dual actuator/sensor pairs: a passive loop)"
                      if a["guaranteed_stable"] else
                      "not guaranteed (the force acts inside the strut, the geophone on the platform: not a dual pair)"
                      + (f"; unstable for gains in [{d.unstable_gains[0]:.4g}, {d.unstable_gains[1]:.4g}] "
                         f"{d.gain_unit} of the scanned range" if d.unstable_gains else
                         "; stable at every gain of the scanned range (8 a decade over the search range)"))
    return finite_or_none(a)


def _response_figure(omega: np.ndarray, Ho: np.ndarray, Hc: np.ndarray, unit: str, title: str,
                     resonances: list[float]) -> str:
    marks = [Marker(float(v), f"{v:.0f}") for v in resonances]
    return bode_svg(omega, [Curve("open loop", Ho, PALETTE[0]), Curve("closed loop", Hc, PALETTE[1])], unit, marks,
                    title=title)


def _mode_table(a: dict) -> str:
    rows = [[i + 1, f"{m['omega']:.4g}", f"{m['zero']:.4g}", "∞" if m["zeta_max"] is None else f"{m['zeta_max']:.4g}",
             f"{m['zeta']:.4f}", f"{m['pole'][0]:.4g} {m['pole'][1]:+.4g}j"] for i, m in enumerate(a["modes"])]
    return table(["mode", "ω open loop (1/s)", "IFF zero z (1/s)", "ζ_max = (ω − z)/(2z)", "ζ achieved", "pole (1/s)"],
                 rows, "per mode, nominal plant: Preumont's estimate of the largest damping IFF can give, and the "
                 "damping the chosen gain gives (the mode's root-locus branch)")


def _margin_rows(a: dict) -> str:
    m = a["margins"]
    fmt = lambda v, f: "∞" if v is None else format(v, f)  # noqa: E731
    head = (f"<p>Balanced disk margin α = {fmt(m.get('disk_margin'), '.3g')}: simultaneous gain change at every "
            f"actuator within ×{fmt(m.get('disk_gain_margin'), '.3g')} ({fmt(m.get('disk_gain_margin_db'), '.3g')} dB) or "
            f"phase ±{fmt(m.get('disk_phase_margin_deg'), '.3g')}° {esc(m.get('disk_margin_note', ''))}; "
            f"input-sensitivity peak {m['sensitivity_peak']:.4g} at {m['sensitivity_peak_omega']:.4g} 1/s.</p>")
    rows = [[lp["actuator"], fmt(lp["gain_margin"], ".4g"), fmt(lp["phase_margin_deg"], ".4g")] for lp in m["loops"]]
    if not rows:
        return head + f"<p>{esc(m.get('loops_note', 'no per-loop margins'))}</p>"
    return head + table(["loop (others closed)", "gain margin (×)", "phase margin (°)"], rows)


def _summary(a: dict) -> str:
    zf = len(a["zero_frequency_poles"])
    return (f"<p class='note'>{esc(a['structure'])}, objective {esc(a['objective'])}: gain <b>{a['gain']:.5g} "
            f"{esc(a['gain_unit'])}</b>" + (f", corner ω_c {a['corner']:.4g} 1/s" if a.get("corner") else "") +
            f". Worst smallest damping ratio over the mass scales {a['mass_scales']}: "
            f"<b>{a['worst_case_min_damping_ratio']:.4f}</b> (scale {a['worst_case_scale']:g}); nominal "
            f"{a['nominal_min_damping_ratio']:.4f}; {zf} zero-frequency poles. Stability: {esc(a['stability'])}.</p>"
            f"<p>{esc(a['static_stiffness'])}</p>")


def render_struts(a: dict, plant: StrutPlant, d: StrutDesign, locus_png: bytes, title: str) -> str:
    """The self-contained HTML page of :func:`analyse_struts`'s ``a``."""
    omega = frequency_grid(a["resonances"], n=600)
    sections = [section("summary", "Summary", _summary(a)),
                section("modes", "Modes: open loop, IFF zeros, achievable and achieved damping", _mode_table(a)),
                section("locus", "Root locus", figure(png_img(base64.b64encode(locus_png).decode(), "root locus"),
                        f"root locus: poles against the gain ({a['gain_unit']}), chosen gain marked")),
                section("responses", "Transmissibility and compliance", _figures(plant, d.controller, omega, a)),
                section("margins", "Stability margins (loop broken at the actuators)", _margin_rows(a))]
    return page(title, sections, subtitle="vibmodel damp (actuated struts)", data=a)


def _figures(plant: StrutPlant, K: Any, omega: np.ndarray, a: dict) -> str:
    """Transmissibility and compliance, open vs closed loop (inline SVG)."""
    r = _responses(plant, K, omega)
    figs = [figure(_response_figure(omega, r["C_open"][:, VERTICAL, F_Z], r["C_closed"][:, VERTICAL, F_Z],
                                    "m/N", "compliance δZ / F_Z", a["resonances"]),
                   "platform vertical displacement per vertical force at O, open vs closed loop")]
    if "T_open" in r:
        figs.insert(0, figure(_response_figure(omega, r["T_open"][:, VERTICAL, VERTICAL],
                                               r["T_closed"][:, VERTICAL, VERTICAL], "m/m",
                                               "transmissibility δZ / δZ_base", a["resonances"]),
                              "platform vertical motion per vertical base motion, open vs closed loop"))
    return "".join(figs)


def _loop_figures(plant: StrutPlant, K: Any, omega: np.ndarray) -> dict:
    L = length_scale(plant)
    r = _responses(plant, K, omega)
    out = dict(compliance=dict(open=_peaks(r["C_open"], omega, L, True), closed=_peaks(r["C_closed"], omega, L, True)))
    if "T_open" in r:
        out["transmissibility"] = dict(open=_peaks(r["T_open"], omega, L), closed=_peaks(r["T_closed"], omega, L))
    return out


def analyse_general(plants: list, nominal: int, K: Any, design: Any, sensors: str, reference: float) -> dict:
    """The numbers of a CasADi design on the strut sensors (``K`` reads ``N_*`` or ``v_*``; ``plants`` the
    robust set, ``plants[nominal]`` the nominal one; ``reference`` the one-gain design's worst ζ)."""
    p = plants[nominal]
    w = open_loop_pulsations(p)
    w = w[w > 0]
    omega = frequency_grid(list(w), n=600)
    wz = zero_threshold(p)
    per = [min_damping(np.linalg.eigvals(loop_io(q, None, controller=K).A), wz) for q in plants]
    a = dict(structure=design.structure, objective=design.objective, sensors=sensors, order=int(design.controller.nstates),
             controller_states=int(K.nstates), mass_scales=[float(q.scale) for q in plants],
             min_damping_by_scale=per, worst_case_min_damping_ratio=float(min(per)),
             worst_case_scale=float(plants[int(np.argmin(per))].scale), nominal_min_damping_ratio=float(per[nominal]),
             one_gain_reference_worst_case=reference, h2=list(design.h2), status=design.status,
             iterations=design.iterations, design_time_s=design.solve_time, resonances=[float(v) for v in w],
             margins=safe_margins(p, K, margin_grid(list(w))), controls=list(K.output_labels), measurements=list(K.input_labels),
             guaranteed_stable=False, length_scale=length_scale(p), **_loop_figures(p, K, omega))
    return finite_or_none(a)


def render_general(a: dict, plant: StrutPlant, K: Any, title: str) -> str:
    """The HTML page of :func:`analyse_general`."""
    omega = frequency_grid(a["resonances"], n=600)
    head = (f"<p class='note'>{esc(a['structure'])} controller ({esc(a['objective'])}) on the struts' "
            f"{esc(a['sensors'])}, {a['controller_states']} states: worst smallest damping ratio over the mass scales "
            f"{a['mass_scales']} <b>{a['worst_case_min_damping_ratio']:.4f}</b> (scale {a['worst_case_scale']:g}); "
            f"nominal {a['nominal_min_damping_ratio']:.4f}; the one-gain design on the same sensors "
            f"{a['one_gain_reference_worst_case']:.4f}. IPOPT {esc(a['status'])}, {a['iterations']} iterations, "
            f"{a['design_time_s']:.1f} s. Not a passive loop: stability holds for this plant set, checked, not "
            f"guaranteed.</p>")
    sections = [section("summary", "Summary", head),
                section("responses", "Transmissibility and compliance", _figures(plant, K, omega, a)),
                section("margins", "Stability margins (loop broken at the actuators)", _margin_rows(a))]
    return page(title, sections, subtitle="vibmodel damp (actuated struts, CasADi)", data=a)
