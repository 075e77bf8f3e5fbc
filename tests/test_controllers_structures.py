"""Every (structure × objective) of ``controllers.design`` on case (iv), collocated joint rates,
checked against independent truth: python-control's interconnection and ``control.damp``,
``scipy.linalg.solve_continuous_lyapunov`` / ``control.norm`` for H2, dense scans of the same
structure, a random-restart Nelder–Mead baseline (scipy), the decentralised design (static
diagonal and joint-damper special cases) and the LQR lower bound of any state feedback."""
import itertools

import control
import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import minimize

from controllers import design, plant
from controllers.closedloop import split
from vibmodel import paper_platform

CASE_IV = dict(l=0.2, d=(0.03, 0.01, 0.02))
# the paper's data (eq. 27 point loads, eq. 29 loads) come from the presets, as the CLI passes them
from vibmodel.presets.paper import paper_point_loads

F123 = paper_point_loads(0.2)
ZMIN = 0.005          # damping ratio kept by the H2 designs
BOUNDS = (1e-3, 1e2)  # decentralised H2: gains within [1e-3, 1e2]·H_ii/ω_ref (H2 falls as B1 locks)


@pytest.fixture(scope="module")
def p4():
    return plant(paper_platform(**CASE_IV).model(), sensors=("joint_rate",), disturbances=F123, damping=0.005)


@pytest.fixture(scope="module")
def P(p4):
    return split(p4, list(p4.measurements))


@pytest.fixture(scope="module")
def dec(p4):
    return design(p4, "decentralised", "min-damping")


@pytest.fixture(scope="module")
def static_md(p4):
    return design(p4, "static", "min-damping")


@pytest.fixture(scope="module")
def static_h2(p4):
    return design(p4, "static", "h2", min_damping=ZMIN)


@pytest.fixture(scope="module")
def dec_h2(p4):
    return design(p4, "decentralised", "h2", min_damping=ZMIN, gain_bounds=BOUNDS)


def loop(p4, K):
    """Closed loop by python-control's own interconnection (signal names), not by our assembly."""
    return control.interconnect([p4.sys, K], inplist=list(p4.disturbances), outlist=list(p4.performance))


def zeta_min(sys):
    _, z, _ = control.damp(sys, doprint=False)
    return float(np.min(z))


def h2_lyap(sys):
    A, B, C = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C))
    W = sla.solve_continuous_lyapunov(A, -B @ B.T)
    return float(np.sqrt(np.trace(C @ W @ C.T)))


def zs_static(P, K):
    ev = np.linalg.eigvals(P["A"] - P["Bu"] @ K @ P["Cy"])
    return float(np.min(-ev.real / np.abs(ev)))


def h2_static(P, K):
    A = P["A"] - P["Bu"] @ K @ P["Cy"]
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return np.inf
    W = sla.solve_continuous_lyapunov(A, -P["Bd"] @ P["Bd"].T)
    return float(np.sqrt(np.trace(P["Cz"] @ W @ P["Cz"].T)))


def test_static_min_damping(p4, P, dec, static_md):
    """Full 3×3 static matrix: verified poles; ≥ the diagonal special case (dense scan), ≥ the
    decentralised joint-damper design, ≥ 12 random restarts of Nelder–Mead."""
    d = static_md
    K = -np.asarray(d.controller.D)
    assert d.controller.nstates == 0 and K.shape == (3, 3) and np.count_nonzero(np.abs(K) > 1e-12 * np.abs(K).max()) > 3
    z = zeta_min(loop(p4, d.controller))
    assert z == pytest.approx(d.min_damping_ratio, rel=1e-6)
    assert z >= dec.min_damping_ratio
    # dense scan of the diagonal special case u_i = −g_i ẏ_i
    g_ref = np.sqrt(np.abs(np.diag(K)).mean() * np.abs(K).max())
    grid = g_ref * np.logspace(-3, 1.5, 13)
    best_diag = max(zs_static(P, np.diag(g)) for g in itertools.product(grid, repeat=3))
    assert z >= best_diag
    # random restarts (own seed and scaling: √(H_i H_j)/ω_ref), each a Nelder–Mead run from a stable start
    rng = np.random.default_rng(12345)
    H = np.diag(p4.actuator_stiffness)
    S = np.sqrt(np.outer(H, H)) / 80.0
    f = lambda x: -zs_static(P, S * x.reshape(3, 3))  # noqa: E731
    best_nm, runs = 0.0, 0
    while runs < 10:
        x0 = rng.standard_normal(9) * 10 ** rng.uniform(-3, 0)
        if f(x0) >= 0:
            continue
        runs += 1
        res = minimize(f, x0, method="Nelder-Mead", options=dict(maxiter=3000, xatol=1e-8, fatol=1e-10))
        best_nm = max(best_nm, -res.fun)
    assert best_nm > 0.0 and z >= best_nm


def test_decentralised_h2_beats_dense_scan(p4, P, dec_h2):
    """Decentralised joint dampers, H2: verified H2 (scipy Lyapunov and control.norm) and not worse
    than a dense scan of the three gains (every scanned point with damping ≥ ZMIN)."""
    from controllers.closedloop import closed_loop_matrices
    from controllers.decentralised import DecentralisedParam
    from controllers.design import collocated_measurements
    d = dec_h2
    cl = loop(p4, d.controller)
    assert zeta_min(cl) >= ZMIN - 1e-9
    h = h2_lyap(cl)
    assert h == pytest.approx(d.h2[0], rel=1e-6)
    assert control.norm(cl, 2) == pytest.approx(h, rel=1e-6)
    par = DecentralisedParam(p4, len(collocated_measurements(p4)), 80.0)
    ev0 = np.abs(np.linalg.eigvals(P["A"]))
    g_ref = np.diag(p4.actuator_stiffness) / np.exp(np.mean(np.log(ev0)))      # H_ii/ω_ref, as in design
    best = np.inf
    for e in itertools.product(np.linspace(np.log10(BOUNDS[0]), np.log10(BOUNDS[1]), 16), repeat=3):
        Acl, Bcl, Czcl, *_ = closed_loop_matrices(P, *par.controller(g_ref * 10 ** np.array(e)))
        ev = np.linalg.eigvals(Acl)
        if np.min(-ev.real / np.abs(ev)) < ZMIN:
            continue
        W = sla.solve_continuous_lyapunov(Acl, -Bcl @ Bcl.T)
        best = min(best, float(np.sqrt(np.trace(Czcl @ W @ Czcl.T))))
    assert np.isfinite(best) and h <= best * (1 + 1e-9)


def test_static_h2(p4, P, dec_h2, static_h2):
    """Full static matrix, H2: verified value; ≤ the decentralised H2 design and the best diagonal
    static gain of a dense scan; ≥ the LQR bound of any state feedback (Riccati, control.lqr)."""
    d = static_h2
    cl = loop(p4, d.controller)
    assert zeta_min(cl) >= ZMIN - 1e-9
    h = h2_lyap(cl)
    assert h == pytest.approx(d.h2[0], rel=1e-6)
    assert h <= dec_h2.h2[0]
    K = -np.asarray(d.controller.D)
    g_ref = np.abs(K).max()
    best_diag = np.inf
    for g in itertools.product(g_ref * np.logspace(-3, 1, 11), repeat=3):
        if zs_static(P, np.diag(g)) >= ZMIN:
            best_diag = min(best_diag, h2_static(P, np.diag(g)))
    assert h <= best_diag
    # any state feedback u = −K_x x: ‖z‖² + ρ‖u‖² ≥ trace(B_dᵀ X B_d), X the LQR Riccati solution
    rho = 1e-12
    _, X, _ = control.lqr(P["A"], P["Bu"], P["Cz"].T @ P["Cz"], rho * np.eye(3))
    A = P["A"] - P["Bu"] @ K @ P["Cy"]
    W = sla.solve_continuous_lyapunov(A, -P["Bd"] @ P["Bd"].T)
    u2 = float(np.trace(K @ P["Cy"] @ W @ P["Cy"].T @ K.T))
    assert h ** 2 + rho * u2 >= np.trace(P["Bd"].T @ X @ P["Bd"]) * (1 - 1e-9)


def test_dynamic_min_damping_contains_static_and_decentralised(p4, dec, static_md):
    """Order-3 controller warm-started from the static optimum (realised at order 3 with fast
    unobservable poles, so the start is the same loop): verified poles, at least as damped as the
    static design and hence as the decentralised one."""
    d = design(p4, "dynamic", "min-damping", order=3, warm_start=[static_md])
    assert d.controller.nstates == 3
    assert list(d.controller.input_labels) == list(p4.measurements)
    z = zeta_min(loop(p4, d.controller))
    assert z == pytest.approx(d.min_damping_ratio, rel=1e-6)
    assert z >= static_md.min_damping_ratio * (1 - 1e-9) and z >= dec.min_damping_ratio


def test_dynamic_h2_not_worse_than_static(p4, static_h2):
    d = design(p4, "dynamic", "h2", order=3, min_damping=ZMIN, warm_start=[static_h2], max_iter=15)
    cl = loop(p4, d.controller)
    assert zeta_min(cl) >= ZMIN - 1e-9
    h = h2_lyap(cl)
    assert h == pytest.approx(d.h2[0], rel=1e-6)
    assert h <= static_h2.h2[0] * (1 + 1e-9)


def test_refinement_reproducible(p4, static_md):
    """Same inputs, same controller bit for bit (fixed seed, deterministic IPOPT)."""
    a = design(p4, "dynamic", "min-damping", order=3, warm_start=[static_md], max_iter=5)
    b = design(p4, "dynamic", "min-damping", order=3, warm_start=[static_md], max_iter=5)
    assert a.gains == b.gains and a.min_damping_ratio == b.min_damping_ratio


def test_structure_bad_inputs(p4, dec):
    from vibmodel.errors import InputError
    with pytest.raises(InputError, match="warm_start"):
        design(p4, "static", warm_start=[dec])
    with pytest.raises(InputError, match="order"):
        design(p4, "dynamic", order=0)
    with pytest.raises(InputError) as e:                 # 50 % damping: no start reaches it
        design(p4, "static", "h2", min_damping=0.5)
    assert e.value.path == "min_damping" and "0.5" in str(e.value) and "EXIT" not in str(e.value)
