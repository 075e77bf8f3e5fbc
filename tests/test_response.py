"""Closed-form forced responses vs independent solutions.

Truths used: scipy DOP853 on the first-order system (rtol 1e-12), python-control's exact
matrix-exponential propagation of an augmented autonomous system (plant + exosystem generating the
loads), ``control.forced_response`` (first-order hold: exact for piecewise-linear inputs, so its
error is the O(ω²h²) input interpolation), textbook SDOF formulas (resonant secular solution) and
50-digit mpmath evaluation of the naive non-resonant formula near resonance.
"""
import control
import mpmath
import numpy as np
import pytest
import scipy.integrate as si

from vibmodel import paper_platform
from vibmodel.analysis.response import closed_form, modal_system, phi1, phi2, simulate
from vibmodel.errors import InputError
from vibmodel.mechanics.platform import Platform
from vibmodel.presets.paper import paper_case, paper_loads
from vibmodel.system import InputLoad, Loads, Sinusoid, statespace


def rel_err(a, b):
    """Max error per output row relative to that row's max magnitude.

    Rows that are round-off of the largest row (below 1e-6 of it: decoupled outputs) are measured
    against 1e-6 of the global maximum instead.
    """
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    scale = np.max(np.abs(b), axis=1, keepdims=True)
    scale = np.maximum(scale, 1e-6 * np.max(scale))
    return float(np.max(np.abs(a - b) / scale))


def glob_err(a, b):
    """Max error relative to the global max magnitude."""
    return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))


def ivp_truth(model, loads, t, outputs, damping=None, x0=None):
    sys = statespace(model, inputs=loads.system_inputs(), outputs=outputs, damping=damping)
    A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    names = sys.input_labels

    def f(tt, x):
        return A @ x + B @ loads.evaluate([tt], names)[:, 0]

    X0 = np.zeros(A.shape[0]) if x0 is None else x0
    sol = si.solve_ivp(f, (0, t[-1]), X0, method="DOP853", rtol=1e-12, atol=1e-18, t_eval=t)
    assert sol.success
    return C @ sol.y + D @ loads.evaluate(t, names)


def exosystem_truth(model, loads, t, outputs, damping=None, x0=None):
    """python-control: plant driven by an exosystem; U = 0, so forced_response propagates by expm exactly."""
    sys = statespace(model, inputs=loads.system_inputs(), outputs=outputs, damping=damping)
    A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    c, terms = loads.matrix(sys.input_labels)
    nw = 1 + 2 * len(terms)
    Aw = np.zeros((nw, nw))
    Cw = np.zeros((len(sys.input_labels), nw))
    w0 = np.zeros(nw)
    w0[0] = 1.0
    Cw[:, 0] = c
    for m, (j, a, om, ph) in enumerate(terms):
        i = 1 + 2 * m                     # z1 = sin(ωt+φ), z2 = cos(ωt+φ)
        Aw[i, i + 1], Aw[i + 1, i] = om, -om
        w0[i], w0[i + 1] = np.sin(ph), np.cos(ph)
        Cw[j, i] += a
    n = A.shape[0]
    Aa = np.block([[A, B @ Cw], [np.zeros((nw, n)), Aw]])
    Ca = np.hstack([C, D @ Cw])
    aug = control.ss(Aa, np.zeros((n + nw, 1)), Ca, np.zeros((Ca.shape[0], 1)))
    X0 = np.concatenate([np.zeros(n) if x0 is None else x0, w0])
    return np.asarray(control.initial_response(aug, T=t, X0=X0).outputs)


@pytest.mark.parametrize("rigid", [None, 1])
@pytest.mark.parametrize("damping", [None, 0.03, {"alpha": 0.5, "beta": 1e-4}])
def test_closed_form_matches_dop853_and_control(rigid, damping):
    pc = paper_case(4)
    model = pc.platform(rigid_chain=rigid).model()
    t = np.linspace(0.0, 1.0, 1501)
    rng = np.random.default_rng(1)
    x0 = rng.normal(size=2 * model.dof) * 1e-4
    outs = ("displacement", "rate", "acceleration") + (("coordinates",) if rigid else ())
    r = closed_form(model, pc.loads, t, outputs=outs, damping=damping, x0=x0)
    assert rel_err(r.outputs, ivp_truth(model, pc.loads, t, outs, damping, x0)) < 1e-8
    assert rel_err(r.outputs, exosystem_truth(model, pc.loads, t, outs, damping, x0)) < 1e-8


@pytest.mark.timeout(120)
def test_closed_form_matches_forced_response_fine_grid():
    # FOH error of sin(ωt) interpolation: ω²h²/8 = (50π)²(1e-6)²/8 ≈ 3e-9 of the input amplitude.
    pc = paper_case(1)
    model = pc.platform().model()
    t = np.linspace(0.0, 0.2, 200001)
    r = closed_form(model, pc.loads, t, outputs=("displacement",))
    s = simulate(model, pc.loads, t, outputs=("displacement",))
    assert s.method == "forced_response"
    assert rel_err(r.outputs, s.outputs) < 1e-8
    # and the error really is the interpolation error: a 10x coarser grid is ~100x worse
    tc = t[::10]
    sc = simulate(model, pc.loads, tc, outputs=("displacement",))
    e_c = rel_err(closed_form(model, pc.loads, tc).outputs, sc.outputs)
    assert 1e-8 < e_c < 1e-5


def test_all_seven_paper_cases_rigid_chain_vs_dop853():
    for case in range(1, 8):
        pc = paper_case(case)
        model = pc.platform(rigid_chain=1, reading="published").model()
        t = np.linspace(0, 0.5, 301)
        r = closed_form(model, pc.loads, t, outputs=("coordinates",))
        assert r.output_names == model.coordinates
        assert rel_err(r.outputs, ivp_truth(model, pc.loads, t, ("coordinates",))) < 1e-8, case


def _single_mode_loads(model, k, omega, amp=1.0, phase=0.0, constant=0.0):
    """A wrench proportional to M φ_k pattern excites mode k only (modal force = amp)."""
    md = model.modes()
    w = model.eta_M @ (model.U @ md.shapes[:, k])       # η F = ηM U φ_k  →  φ_jᵀ Uᵀ η F = δ_jk
    from vibmodel.mechanics.screws import ETA
    F = np.linalg.solve(ETA, w)
    ins = []
    names = ("F_X", "F_Y", "F_Z", "M_X", "M_Y", "M_Z")
    for nm, f in zip(names, F):
        ins.append(InputLoad(nm, constant * f, (Sinusoid(amp * f, omega, phase),) if omega else ()))
    return Loads(tuple(ins)), md


@pytest.mark.parametrize("rigid", [None, 1])
def test_exact_resonance_secular_solution(rigid):
    model = paper_platform(rigid_chain=rigid).model()
    k = 1
    p = model.modes().eigenpulsations[k]
    loads, md = _single_mode_loads(model, k, p)
    t = np.linspace(0, 3.0, 4001)
    r = closed_form(model, loads, t, outputs=("coordinates",))
    # textbook: η̈ + p²η = sin(pt) from rest → η = (sin pt − pt cos pt)/(2p²)
    eta = (np.sin(p * t) - p * t * np.cos(p * t)) / (2 * p**2)
    truth = np.outer(md.shapes[:, k], eta)
    assert glob_err(r.outputs, truth) < 1e-10


@pytest.mark.parametrize("eps", [1e-12, 1e-9, 1e-6, 1e-3])
def test_near_resonance_no_cancellation(eps):
    model = paper_platform().model()
    k = 3
    p = model.modes().eigenpulsations[k]
    w = p * (1 + eps)
    loads, md = _single_mode_loads(model, k, w, phase=0.4)
    t = np.linspace(0, 2.0, 41)
    r = closed_form(model, loads, t, outputs=("coordinates",))
    mpmath.mp.dps = 50
    P, W, ph = mpmath.mpf(p), mpmath.mpf(w), mpmath.mpf(0.4)
    eta = []
    for tt in t:
        T = mpmath.mpf(tt)
        # naive formula, fine at 50 digits: particular + free part matching rest
        x = (mpmath.sin(W * T + ph) - mpmath.sin(ph) * mpmath.cos(P * T) - W / P * mpmath.cos(ph) * mpmath.sin(P * T)) / (P**2 - W**2)
        eta.append(float(x))
    truth = np.outer(md.shapes[:, k], np.array(eta))
    assert glob_err(r.outputs, truth) < 1e-10


def test_damped_resonance_vs_textbook():
    model = paper_platform().model()
    k, zeta = 2, 0.01
    p = model.modes().eigenpulsations[k]
    loads, md = _single_mode_loads(model, k, p)
    t = np.linspace(0, 5, 2001)
    r = closed_form(model, loads, t, outputs=("coordinates",), damping=zeta)
    # textbook (Rao): steady state x_p = −cos(pt)/(2ζp²); free part matching rest
    wd = p * np.sqrt(1 - zeta**2)
    xp0, vp0 = -1 / (2 * zeta * p**2), 0.0
    A_ = -xp0                                  # x_h(0) = −x_p(0)
    B_ = (zeta * p * A_ - vp0) / wd            # ẋ_h(0) = −ζ p A + ω_d B = −ẋ_p(0)
    eta = -np.cos(p * t) / (2 * zeta * p**2) + np.exp(-zeta * p * t) * (A_ * np.cos(wd * t) + B_ * np.sin(wd * t))
    assert glob_err(r.outputs, np.outer(md.shapes[:, k], eta)) < 1e-9


def test_mechanism_modes_polynomial_in_t():
    pl = paper_platform()
    model = Platform(pl.body, pl.chains[:2], name="two chains").model()
    assert model.mechanism_dof == 2
    loads = Loads((InputLoad("F_X", 0.5, (Sinusoid(0.3, 7.0, 0.2),)), InputLoad("M_Z", -0.01, (Sinusoid(0.02, 40.0),))))
    t = np.linspace(0, 1.0, 801)
    x0 = np.r_[np.zeros(6), 1e-3 * np.arange(1, 7)]
    outs = ("displacement", "rate")
    r = closed_form(model, loads, t, outputs=outs, x0=x0)
    assert rel_err(r.outputs, ivp_truth(model, loads, t, outs, None, x0)) < 1e-8
    # and with Rayleigh mass-proportional damping (c = α on the mechanism modes)
    r = closed_form(model, loads, t, outputs=outs, x0=x0, damping={"alpha": 2.0, "beta": 0.0})
    assert rel_err(r.outputs, ivp_truth(model, loads, t, outs, {"alpha": 2.0, "beta": 0.0}, x0)) < 1e-8


def test_overdamped_modes():
    model = paper_platform().model()
    loads = paper_loads(1)
    t = np.linspace(0, 0.5, 501)
    r = closed_form(model, loads, t, damping=[1.5, 0.2, 0.0, 3.0, 0.9, 0.999])
    assert rel_err(r.outputs, ivp_truth(model, loads, t, ("displacement",), [1.5, 0.2, 0.0, 3.0, 0.9, 0.999])) < 1e-8


def test_arbitrary_time_grid_and_phi_functions():
    model = paper_platform().model()
    loads = paper_loads(3)
    t = np.sort(np.random.default_rng(0).uniform(0, 1, 300))[::-1]    # unsorted, non-uniform
    r = closed_form(model, loads, t)
    assert rel_err(r.outputs, ivp_truth(model, loads, np.sort(t), ("displacement",))[:, ::-1]) < 1e-8
    z = np.array([0, 1e-9j, 0.3 + 0.2j, 2j, -3.0])
    mpmath.mp.dps = 40
    for zz, a, b in zip(z, phi1(z), phi2(z)):
        Z = mpmath.mpc(zz)
        e1 = mpmath.mpf(1) if zz == 0 else (mpmath.exp(Z) - 1) / Z
        e2 = mpmath.mpf(0.5) if zz == 0 else (mpmath.exp(Z) - 1 - Z) / Z**2
        assert abs(a - complex(e1)) < 1e-15 * abs(complex(e1))
        assert abs(b - complex(e2)) < 1e-15 * abs(complex(e2))


def test_response_object():
    pc = paper_case(2)
    r = closed_form(pc.platform().model(), pc.loads, np.linspace(0, 1, 101), outputs=("displacement", "rate"))
    d = r.to_dict(max_points=50)
    assert len(d["t"]) <= 51 and d["units"]["theta_X"] == "rad" and d["units"]["delta_X_dot"] == "m/s"
    assert np.array_equal(r["delta_Z"], r.outputs[5])
    import matplotlib
    matplotlib.use("Agg")
    axes = r.plot()
    assert len(axes) == 4           # rad, m, rad/s, m/s


def test_bad_input():
    model = paper_platform().model()
    with pytest.raises(InputError, match=r"loads.inputs\[0\].name"):
        Loads((InputLoad("F_Q", 1.0),))
    with pytest.raises(InputError, match="damping.zeta"):
        closed_form(model, paper_loads(1), [0.0, 1.0], damping=-0.1)
    with pytest.raises(InputError, match="loads.case"):
        paper_loads(8)
    with pytest.raises(InputError, match=r"sinusoids\[0\].omega"):
        Loads((InputLoad("F_X", 0.0, (Sinusoid(1.0, -3.0),)),))
    with pytest.raises(InputError, match="^t"):
        closed_form(model, paper_loads(1), [-1.0, 1.0])
    with pytest.raises(InputError, match="outputs"):
        closed_form(model, paper_loads(1), [0.0, 1.0]).__getitem__("nope")
    with pytest.raises(InputError, match="x0"):
        closed_form(model, paper_loads(1), [0.0, 1.0], x0=[1.0])
    # a load on an input the system does not have
    with pytest.raises(InputError, match=r"loads.inputs\[0\].name"):
        closed_form(model, Loads((InputLoad("F_X", 1.0),)), [0.0, 1.0], inputs=paper_loads(1).point_loads)


def test_paper_loads_eq29():
    pc = paper_case(6)
    t = np.linspace(0, 1, 7)
    u = pc.loads.evaluate(t)
    w = 20 * np.pi
    assert np.allclose(u[0], np.sin(w * t))
    assert np.allclose(u[1], 2 * (1 + np.sin(w * t)))
    assert np.allclose(u[2], 3 * (1 + 2 * np.sin(w * t)))
    # the wrench at O of the paper's eq. 27 for case 1 (l = 0.2)
    from vibmodel.system import input_matrix
    Bw, names, _ = input_matrix(None, list(paper_case(1).loads.point_loads))
    F1, F2, F3 = 1.0, 2.0, 3.0
    l = 0.2
    assert np.allclose(Bw @ [F1, F2, F3], [F1, F2, F3, -F3 * l * np.sqrt(3) / 4, F3 * l / 4, -F2 * l / 4])
    assert paper_case(7).l == 0.5 and paper_case(7).d == (0.03, 0.01, 0.02)


def test_million_point_response_bounded_memory_and_exact():
    """1e6 points of load case 4: traced peak ≤ 150 MB, the temporaries O(chunk) beside the result."""
    import tracemalloc
    pc = paper_case(4)
    model = pc.platform().model()
    ms = modal_system(model, pc.loads.system_inputs(), ("displacement",), None)
    t = np.linspace(0.0, 1.0, 1_000_001)
    tracemalloc.start()
    try:
        r = closed_form(model, pc.loads, t, modal=ms)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak <= 150e6
    assert peak - r.outputs.nbytes <= 16e6          # temporaries do not grow with len(t)
    sub = slice(0, None, 1000)                      # the grid's every 1000th point: 0, 1 ms, ..., 1 s
    assert rel_err(r.outputs[:, sub], ivp_truth(model, pc.loads, t[sub], ("displacement",))) < 1e-8
