"""FRF (modal form) vs the independent dynamic-stiffness solve, python-control, SDOF formulas."""
import warnings

import control
import numpy as np
import pytest

from vibmodel import paper_platform
from vibmodel.analysis.frequency import frequency_response, resonances
from vibmodel.errors import InputError
from vibmodel.mechanics.screws import ETA
from vibmodel.presets.paper import paper_case, paper_point_loads
from vibmodel.system import statespace


def grid_spanning(p):
    """Log grid a decade around the modes, nudged off the undamped poles."""
    w = np.logspace(np.log10(p[p > 0].min() / 10), np.log10(p.max() * 10), 3001)
    for pk in p:
        w = w[np.abs(w / pk - 1) > 1e-6]
    return np.sort(np.concatenate([w, p[p > 0] * (1 + 1e-4), p[p > 0] * (1 - 3e-4)]))


def off_poles(w, p, gap=1e-2):
    """Mask of the grid points at least ``gap`` (relative) from every eigenpulsation."""
    return np.min(np.abs(w[:, None] / p[None, :] - 1), axis=1) > gap


def fresp(sys, w):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        return np.asarray(control.frequency_response(sys, w).fresp)


def ss_frf_direct(sys, w):
    """C (iωI − A)⁻¹ B + D of the StateSpace's own matrices, by one LU solve per frequency."""
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    return np.stack([C @ np.linalg.solve(1j * wk * np.eye(n) - A, B) + D for wk in w], axis=-1)


def rel(a, b):
    """Per input/output pair: max over ω of |a − b| / s_pair, with s_pair = max over ω of
    max(|b_pair(ω)|, 1e-3·max_pairs |b(ω)|): pairs far below the largest one (decoupled blocks, whose
    entries are round-off or 1e-12-level couplings amplified near the poles) are measured against 1e-3
    of the largest response at that frequency (i.e. 1e-11 norm-wise)."""
    mag = np.abs(b)
    floor = 1e-3 * mag.max(axis=(0, 1), keepdims=True)
    scale = np.max(np.maximum(mag, floor), axis=-1, keepdims=True)
    return float(np.max(np.abs(a - b) / scale))


@pytest.mark.parametrize("case", ["i", "iv"])
@pytest.mark.parametrize("reading", ["consistent", "published"])
def test_frf_equals_dynamic_stiffness_all_elastic(case, reading):
    from vibmodel.presets.paper import PUBLISHED
    spec = PUBLISHED[case]
    model = paper_platform(spec["l"], spec["d"], reading=reading).model()
    p = model.modes().eigenpulsations
    w = grid_spanning(p)
    truth = np.stack([np.linalg.solve(model.eta_K - wk**2 * model.eta_M, ETA) for wk in w], axis=-1)
    fr = frequency_response(model, w)
    assert fr.H.shape == (6, 6, w.size)
    assert rel(fr.H, truth) < 1e-8
    # python-control evaluates the 12-state realisation; its round-off grows like the condition of
    # (iωI − A) near the poles, so it is held to 1e-8 at 1 % or more from every eigenpulsation (the modal form: everywhere)
    sys = statespace(model, outputs=("displacement",))
    # the StateSpace itself, evaluated exactly, meets 1e-8 everywhere (1e-4 from the poles included)
    assert rel(ss_frf_direct(sys, w), truth) < 1e-8
    far = off_poles(w, p)
    assert rel(fresp(sys, w)[:, :, far], truth[:, :, far]) < 1e-8


@pytest.mark.parametrize("case", ["i", "iv"])
def test_frf_equals_dynamic_stiffness_rigid_chain(case):
    from vibmodel.presets.paper import PUBLISHED
    spec = PUBLISHED[case]
    model = paper_platform(spec["l"], spec["d"], rigid_chain=1).model()
    # U_r: the rigid chain's joint screws (spherical at A1 + prismatic at B1), eq. 22
    Ur = model.platform.chains[0].joint_screws()
    w = grid_spanning(model.modes().eigenpulsations)
    truth = np.stack([Ur @ np.linalg.solve(Ur.T @ (model.eta_K - wk**2 * model.eta_M) @ Ur, Ur.T @ ETA) for wk in w], axis=-1)
    assert rel(frequency_response(model, w).H, truth) < 1e-8
    assert rel(ss_frf_direct(statespace(model, outputs=("displacement",)), w), truth) < 1e-8
    far = off_poles(w, model.modes().eigenpulsations)
    assert rel(fresp(statespace(model, outputs=("displacement",)), w)[:, :, far], truth[:, :, far]) < 1e-8


@pytest.mark.parametrize("damping", [0.02, [0.01, 0.02, 0.03, 0.04, 0.05, 0.06], {"alpha": 0.3, "beta": 2e-4}])
def test_frf_matches_control_damped_all_outputs(damping):
    model = paper_platform(0.2, (0.03, 0.01, 0.02)).model()
    w = np.logspace(0, 3, 2000)
    outs = ("displacement", "rate", "acceleration", "joints", "chain_wrenches")
    fr = frequency_response(model, w, outputs=outs, damping=damping)
    sys = statespace(model, outputs=outs, damping=damping)
    assert fr.output_names == tuple(sys.output_labels)
    assert rel(fr.H, fresp(sys, w)) < 1e-8
    # point-load inputs (eq. 27)
    fr = frequency_response(model, w, inputs=paper_point_loads(0.2), damping=damping)
    assert rel(fr.H, fresp(statespace(model, inputs=paper_point_loads(0.2), outputs=("displacement",), damping=damping), w)) < 1e-8


def test_resonance_table_sdof_block_analytic():
    # M_Z → θ_Z is a single-mode block of the paper platform: H = (1/J_Z)/(p² − ω² + 2iζpω)
    model = paper_platform().model()
    zeta = 0.02
    JZ = 10.0 * 0.2**2 / 16
    pz = np.sqrt(model.eta_K[2, 2] / JZ)
    res = resonances(model, damping=zeta, pairs=[("M_Z", "theta_Z")])
    (row,) = res.rows
    assert row.eigenpulsation == pytest.approx(pz, rel=1e-10)
    assert row.peak_frequency == pytest.approx(pz * np.sqrt(1 - 2 * zeta**2), rel=1e-8)
    assert row.peak_gain == pytest.approx(1 / (JZ * 2 * zeta * pz**2 * np.sqrt(1 - zeta**2)), rel=1e-10)
    w1, w2 = (pz * np.sqrt(1 - 2 * zeta**2 + s * 2 * zeta * np.sqrt(1 - zeta**2)) for s in (-1, 1))
    assert row.bandwidth == pytest.approx(w2 - w1, rel=1e-8)
    assert row.participation == pytest.approx(1.0) and not row.infinite
    # undamped: flagged infinite at p
    (row,) = resonances(model, pairs=[("M_Z", "theta_Z")]).rows
    assert row.infinite and row.peak_gain == np.inf and row.peak_frequency == pytest.approx(pz, rel=1e-12)


def test_resonance_participation_and_margins():
    pc = paper_case(3)
    model = pc.platform(reading="published").model()
    res = resonances(model, loads=pc.loads, damping=0.01)
    # participation: shares of the quasi-static compliance — compare with the static solve
    for inp, out in {(r.input, r.output) for r in res.rows}:
        rows = [r for r in res.rows if (r.input, r.output) == (inp, out)]
        assert sum(r.participation for r in rows) == pytest.approx(1.0)
    # in the symmetric case (i) the pair F1 → delta_Z is decoupled ({θY, δX} vs {δZ}): no row
    res1 = resonances(paper_case(1).platform().model(), loads=paper_case(1).loads)
    assert not [r for r in res1.rows if (r.input, r.output) == ("F1", "delta_Z")]
    assert [r for r in res1.rows if (r.input, r.output) == ("F1", "delta_X")]
    # margins: nearest eigenpulsation of every forcing pulsation
    p = model.modes().eigenpulsations
    assert [m.omega for m in res.margins] == pytest.approx(sorted({20 * np.pi, 30 * np.pi, 40 * np.pi, 50 * np.pi}))
    for m in res.margins:
        assert m.nearest_eigenpulsation == pytest.approx(p[np.argmin(np.abs(p - m.omega))])
        assert m.relative_gap == pytest.approx((m.omega - m.nearest_eigenpulsation) / m.nearest_eigenpulsation)
    d = res.to_dict()
    assert d["rows"] and d["forcing_margins"] and "| input |" in res.to_markdown()


def test_degenerate_pair_merged():
    model = paper_platform().model()          # 42.85 (x2) and 12.32 (x2) are degenerate
    res = resonances(model, pairs=[("M_X", "theta_X")])
    assert [r.modes for r in res.rows] == [(0, 1), (4, 5)]


def test_plots():
    import matplotlib
    matplotlib.use("Agg")
    model = paper_platform().model()
    fr = frequency_response(model, np.logspace(0, 3, 200), damping=0.02)
    ax_m, ax_p = fr.plot([("M_Z", "theta_Z"), ("F_X", "delta_X")])
    assert ax_m.get_xscale() == "log" and ax_m.get_yscale() == "log" and len(ax_m.lines) >= 2
    res = resonances(model, damping=0.02)
    assert len(res.plot()) == 2


def test_bad_input():
    model = paper_platform().model()
    with pytest.raises(InputError, match="omega"):
        frequency_response(model, [])
    with pytest.raises(InputError, match="omega"):
        frequency_response(model, [-1.0, 2.0])
    with pytest.raises(InputError, match="damping"):
        frequency_response(model, [1.0], damping=-0.01)
    with pytest.raises(InputError, match=r"outputs\[0\]"):
        resonances(model, pairs=[("F_X", "theta_Q")])
    with pytest.raises(InputError, match=r"inputs\[0\]"):
        frequency_response(model, [1.0]).pair("F_Q", "theta_X")
