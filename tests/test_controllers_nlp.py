"""The reduced-space H2 problem's values and analytic gradients against independent truth: central
differences, python-control's impulse response (H2 by simulation), scipy's Lyapunov solver."""
import control
import numpy as np
import pytest
import scipy.linalg as sla

from controllers import plant
from controllers.closedloop import split
from controllers.h2 import (
    Modal,
    damping_constraint,
    force_constraints,
    h2_cost,
    lqr_gain,
    lyapunov_pair,
    peak_constraints,
    platform_measurements,
)
from controllers.nlp import load_terms
from vibmodel import paper_platform
from vibmodel.presets.paper import eq29_loads, paper_output_points, paper_point_loads

RHO = 1e-8


@pytest.fixture(scope="module")
def P():
    p = plant(paper_platform(0.2, (0.03, 0.01, 0.02)).model(), sensors=("platform_point", "platform_point_rate"),
              performance=("points",), points=paper_output_points(0.2), disturbances=paper_point_loads(0.2),
              damping=0.005)
    return split(p, platform_measurements(p))


@pytest.fixture(scope="module")
def Kx(P):
    """A gain near the α-LQR start (the region the optimiser visits), fixed seed."""
    K0 = lqr_gain(P, RHO, 20.0)
    return K0 * (1 + 0.05 * np.random.default_rng(3).standard_normal(K0.shape))


def central(f, K, h=1e-6):
    """Central differences of the scalar or vector ``f`` w.r.t. each entry of K, relative step ``h``."""
    out = []
    for idx in np.ndindex(K.shape):
        d = h * max(abs(K[idx]), 1e-3 * np.abs(K).max())
        Kp, Km = K.copy(), K.copy()
        Kp[idx] += d
        Km[idx] -= d
        out.append((np.asarray(f(Kp)) - np.asarray(f(Km))) / (2 * d))
    return np.moveaxis(np.array(out).reshape(K.shape + np.shape(f(K))), (0, 1), (-2, -1))


def rel_err(a, b):
    """‖a − b‖ / ‖b‖ (Frobenius over all entries)."""
    return float(np.linalg.norm(np.asarray(a) - b) / np.linalg.norm(b))


def test_lyapunov_pair_equals_scipy(P, Kx):
    A = P["A"] - P["Bu"] @ Kx
    Q, R = P["Bd"] @ P["Bd"].T, P["Cz"].T @ P["Cz"]
    W, L = lyapunov_pair(A, Q, R)
    assert np.allclose(W, sla.solve_continuous_lyapunov(A, -Q), rtol=1e-9, atol=1e-12 * np.abs(W).max())
    assert np.allclose(L, sla.solve_continuous_lyapunov(A.T, -R), rtol=1e-9, atol=1e-12 * np.abs(L).max())


def test_h2_cost_equals_impulse_response_energy(P, Kx):
    """J = Σ_j ∫ ‖[z; √ρ u](t)‖² dt for a unit impulse on each disturbance (python-control, trapezoid)."""
    J, _ = h2_cost(P, Kx, RHO)
    sys = control.ss(P["A"] - P["Bu"] @ Kx, P["Bd"], np.vstack([P["Cz"], np.sqrt(RHO) * Kx]), 0)
    t = np.linspace(0.0, 3.0, 300001)
    y = control.impulse_response(sys, t).outputs           # (outputs, inputs, time)
    energy = float(np.sum(np.trapezoid(y ** 2, t, axis=-1)))
    assert energy == pytest.approx(J, rel=1e-4)


def modal_of(P, K):
    return Modal.of(*np.linalg.eig(P["A"] - P["Bu"] @ K))


@pytest.mark.parametrize("modal", [False, True])
def test_h2_gradient(P, Kx, modal):
    """Both paths (Schur/dtrsyl and modal) give the value of scipy's Lyapunov solver and gradients
    equal to central differences."""
    mo = (lambda K: modal_of(P, K)) if modal else (lambda K: None)
    assert (mo(Kx) is not None) == modal                   # the modal path is really taken here
    J, G = h2_cost(P, Kx, RHO, mo(Kx))
    A = P["A"] - P["Bu"] @ Kx
    W = sla.solve_continuous_lyapunov(A, -P["Bd"] @ P["Bd"].T)
    Cw = np.vstack([P["Cz"], np.sqrt(RHO) * Kx])
    assert J == pytest.approx(float(np.trace(Cw @ W @ Cw.T)), rel=1e-9)
    num = central(lambda K: h2_cost(P, K, RHO, mo(K))[0], Kx)
    assert rel_err(G, num) < 1e-5


def test_damping_gradient(P, Kx):
    c, G = damping_constraint(P, Kx, 0.10)
    ev = np.linalg.eigvals(P["A"] - P["Bu"] @ Kx)
    assert c >= 0.10 - np.min(-ev.real / np.abs(ev)) - 1e-15             # the smooth max bounds the max
    num = central(lambda K: damping_constraint(P, K, 0.10)[0], Kx)
    assert rel_err(G, num) < 1e-5


@pytest.mark.parametrize("modal", [False, True])
def test_peak_gradient(P, Kx, modal):
    w = np.array([14.9, 64.3, 255.9])
    b = np.ones(3) * 1e-12
    mo = (lambda K: modal_of(P, K)) if modal else (lambda K: None)
    v, G = peak_constraints(P, Kx, w, b, mo(Kx))
    Acl = P["A"] - P["Bu"] @ Kx
    direct = [np.sum(np.abs(P["Cz"] @ np.linalg.solve(1j * wk * np.eye(12) - Acl, P["Bd"])) ** 2) / 1e-12 - 1 for wk in w]
    assert np.allclose(v, direct, rtol=1e-10)
    num = central(lambda K: peak_constraints(P, K, w, b, mo(K))[0], Kx)
    assert rel_err(G, num) < 1e-5


def test_force_gradient(P, Kx):
    terms = load_terms(eq29_loads(0.2), ["F1", "F2", "F3"])
    v, G = force_constraints(P, Kx, terms, 5.0)
    num = central(lambda K: force_constraints(P, K, terms, 5.0)[0], Kx)
    assert rel_err(G, num) < 1e-5
