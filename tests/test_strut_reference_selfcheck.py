"""The strut reference (tests/reference/strut_fe.py) checked against closed forms and, for massless
bars, against the existing vibmodel model: the truth the real-struts tests (test_struts_reference.py)
are measured against must itself be right.

Closed forms: clamped–free bar (axial, torsion, two bending planes), a bar carrying a rigid tip body
(axial and torsion ``x tan x = ρ·/tip``, bending from the exact 2×2 boundary determinant), the series
law of a prismatic spring on a massless bar, the locked-joint limit (error ∝ 1/k), a rigid bar on a
flexure equal to the elastic bar it replaces, ``T(0) = I`` and ``T = (K − ω²M)⁻¹K`` for massless bars.
"""
from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from reference import strut_assembly as sa  # noqa: E402
from reference import strut_fe as sf  # noqa: E402
from reference import strut_spec as ss  # noqa: E402

E, G, RHO = 2.1e11, 8.0e10, 7850.0


def doc(chains, mass=2.0, inertia=(0.003, 0.005, 0.002), centre=(0.0, 0.0, 0.0), rho=RHO):
    return {"schema": "vibmodel/1", "body": {"mass": mass, "inertia": list(inertia), "centre": list(centre)},
            "materials": {"steel": {"E": E, "G": G, "density": rho}, "massless": {"E": E, "G": G}},
            "chains": chains}


def roots(f, hi, lo=1e-3, n=4000):
    """All sign changes of ``f`` on ``(lo, hi)``, refined by brentq (no pole crossings: |f| small)."""
    x = np.linspace(lo, hi, n)
    y = np.array([f(v) for v in x])
    out = []
    for a, b, fa, fb in zip(x[:-1], x[1:], y[:-1], y[1:], strict=True):
        if np.sign(fa) != np.sign(fb) and np.isfinite(fa) and np.isfinite(fb):
            r = brentq(f, a, b, xtol=1e-15, rtol=1e-15)
            if abs(f(r)) < 1e-6 * (abs(fa) + abs(fb)):       # a root, not a pole of tan
                out.append(r)
    return np.array(out)


def extrapolated(spec, levels, upto, n_zero=0):
    per = []
    for n in levels:
        w = sf.eigenpulsations(sf.reduce_system(sa.assemble(spec, n)), upto=upto)
        per.append(w[n_zero:])
    k = min(len(p) for p in per)
    per = np.array([p[:k] for p in per])
    return sf.richardson(per), sf.observed_order(per)


# ----------------------------------------------------------------------------- clamped–free bar
def test_clamped_free_bar_axial_torsion_and_both_bending_planes():
    """A skew bar with a rectangular section: free at its body end (a flexure without any spring:
    all six relative motions released, so the body floats: six zero modes), clamped at the base."""
    L, b, h = 0.5, 0.02, 0.012
    p0 = np.array([0.1, -0.2, 0.3])
    axis = np.array([0.3, -0.5, -0.8]) / np.linalg.norm([0.3, -0.5, -0.8])
    p1 = p0 + L * axis
    chain = {"joints": [{"type": "flexure", "at": p0.tolist(), "stiffness": 0.0}],
             "bars": [{"from": p0.tolist(), "to": p1.tolist(), "material": "steel",
                       "section": {"rectangle": [b, h], "y": [1.0, 0.2, 0.1]}}]}
    spec = ss.spec_from_doc(doc([chain]))
    bar = spec.chains[0].bars[0]
    c = math.sqrt(E / RHO)
    w_ax = (2 * np.arange(1, 3) - 1) * math.pi / (2 * L) * c
    top = 1.5 * w_ax[0]
    w_tor = (2 * np.arange(1, 8) - 1) * math.pi / (2 * L) * math.sqrt(G * bar.Ix / (RHO * (bar.Iy + bar.Iz)))
    bl = roots(lambda x: (1.0 + math.cos(x) * math.cosh(x)) * math.exp(-x), 30.0)      # scaled: no overflow
    assert np.allclose(bl[:3], [1.8751040687, 4.6940911330, 7.8547574382], rtol=1e-9)
    w_b = [(bl / L) ** 2 * math.sqrt(E * I / (RHO * bar.A)) for I in (bar.Iy, bar.Iz)]
    exact = np.sort(np.concatenate([w_ax, w_tor] + w_b))
    exact = exact[exact <= top]
    ext, orders = extrapolated(spec, (16, 32, 64, 128), top * 1.05, n_zero=6)
    ext = ext[: len(exact)]
    assert np.max(np.abs(ext - exact) / exact) < 1e-9
    # convergence orders: h² for the linear axial/torsion elements, h⁴ for Hermite bending
    bending = np.isin(np.arange(len(exact)), [np.argmin(abs(exact - w)) for w in np.concatenate(w_b)])
    assert np.all(np.abs(orders[: len(exact)][~bending] - 2.0) < 0.1)
    assert np.all(np.abs(orders[: len(exact)][bending] - 4.0) < 0.3)


# ----------------------------------------------------------------------------- bar + tip body
def _bending_tip(beta_l, mu, j):
    """Boundary determinant of a clamped beam with a tip mass ``mu = m/(ρAL)`` and rotary inertia
    ``j = J/(ρAL³)`` (x = βL; EI w'' = ω²J w', EI w''' = −ω²m w at the tip), scaled by e^{-x}."""
    x = beta_l
    s, co, sh, ch = math.sin(x), math.cos(x), math.sinh(x), math.cosh(x)
    f1 = (co - ch, -(s + sh), -(co + ch), s - sh)          # f, f'/β, f''/β², f'''/β³
    f2 = (s - sh, co - ch, -(s + sh), -(co + ch))
    row1 = [f[2] - x**3 * j * f[1] for f in (f1, f2)]
    row2 = [f[3] + x * mu * f[0] for f in (f1, f2)]
    return (row1[0] * row2[1] - row1[1] * row2[0]) * math.exp(-2 * x)


def test_bar_carrying_the_platform_matches_the_tip_body_closed_forms():
    L, d, m, J = 0.4, 0.02, 2.0, (0.003, 0.005, 0.002)
    chain = {"bars": [{"from": [0.0, 0.0, 0.0], "to": [0.0, 0.0, -L], "material": "steel",
                       "section": {"circle": d}}]}
    spec = ss.spec_from_doc(doc([chain], mass=m, inertia=J))
    bar = spec.chains[0].bars[0]
    ref = sf.Reference(spec)
    res = ref.modes()
    rAL = RHO * bar.A * L
    assert np.allclose(_bending_tip(1.8751040687, 0.0, 0.0) / _bending_tip(1.0, 0.0, 0.0), 0.0, atol=1e-8)
    hi = 60.0
    ax = roots(lambda x: x * math.sin(x) - rAL / m * math.cos(x), hi) / L * math.sqrt(E / RHO)
    Ip = bar.Iy + bar.Iz
    tor = roots(lambda x: x * math.sin(x) - RHO * Ip * L / J[2] * math.cos(x), hi) / L \
        * math.sqrt(G * bar.Ix / (RHO * Ip))
    bend = [(roots(lambda x, jj=jj: _bending_tip(x, m / rAL, jj / (rAL * L**2)), 25.0) / L) ** 2
            * math.sqrt(E * bar.Iy / (RHO * bar.A)) for jj in (J[0], J[1])]
    exact = np.sort(np.concatenate([ax, tor] + bend))
    exact = exact[exact <= res.cut]
    assert len(exact) == len(res.omega) >= 8
    assert np.max(np.abs(res.omega - exact) / exact) < 1e-8
    assert np.max(res.error) < 1e-6          # the estimate (of the less accurate extrapolation)


# ----------------------------------------------------------------------------- series law
def test_prismatic_spring_in_series_with_a_massless_bar():
    L, d, m, J = 0.4, 0.01, 3.0, (0.02, 0.03, 0.01)
    A, I = math.pi * d**2 / 4, math.pi * d**4 / 64
    k_bar = E * A / L
    k_a = 0.7 * k_bar
    chain = {"joints": [{"type": "prismatic", "at": [0.0, 0.0, 0.0], "axis": [0.0, 0.0, 1.0], "stiffness": k_a}],
             "bars": [{"from": [0.0, 0.0, 0.0], "to": [0.0, 0.0, -L], "material": "steel",
                       "section": {"circle": d}}]}
    w = sf.Reference(ss.spec_from_doc(doc([chain], mass=m, inertia=J, rho=0.0))).massless_omega
    series = 1.0 / (1.0 / k_bar + 1.0 / k_a)
    exact = [math.sqrt(series / m), math.sqrt(G * 2 * I / L / J[2])]
    for Jb in (J[0], J[1]):          # bending: tip stiffness EI/L³ [[12, 6L], [6L, 4L²]] on (u, θ)
        kb = E * I / L**3 * np.array([[12.0, 6 * L], [6 * L, 4 * L**2]])
        s = np.diag(1.0 / np.sqrt([m, Jb]))
        lam = np.linalg.eigvalsh(s @ kb @ s)
        exact += list(np.sqrt(lam))
    assert np.allclose(np.sort(w), np.sort(exact), rtol=1e-12)


# ----------------------------------------------------------------------------- flexure = bar
def test_rigid_bar_on_a_flexure_equals_the_elastic_bar():
    """A rigid chain whose only joint is a flexure at the base with the bar's own cantilever
    stiffness (transported to the base, in a tilted flexure frame) is the elastic chain it replaces."""
    p0, p1 = np.array([0.05, 0.02, 0.0]), np.array([0.2, -0.1, -0.45])
    other = [{"bars": [{"from": [-0.1, 0.1 * s, 0.0], "to": [-0.2, 0.25 * s, -0.4], "material": "steel",
                        "section": {"circle": 0.008}}],
              "joints": [{"type": "spherical", "at": [-0.1, 0.1 * s, 0.0]}]} for s in (1.0, -1.0)]
    section = {"rectangle": [0.012, 0.007], "y": [0.0, 1.0, 0.3]}
    elastic = {"bars": [{"from": p0.tolist(), "to": p1.tolist(), "material": "massless", "section": section}]}
    bar = ss.spec_from_doc(doc([elastic], rho=0.0)).chains[0].bars[0]
    T = np.kron(np.eye(4), bar.axes)
    kss = (T.T @ sa.local_stiffness(bar.length, E, G, bar.A, bar.Ix, bar.Iy, bar.Iz) @ T)[:6, :6]
    axes = [[0.3, -0.2, 0.9], [1.0, 0.4, 0.0]]
    F = ss.frame(*axes)
    S = np.block([[np.zeros((3, 3)), F.T], [F.T, np.zeros((3, 3))]])      # q = [θ; δ] in the frame
    W = sa.transport(p0 - p1) @ S
    Kf = W.T @ kss @ W
    flex = {"rigid": True, "bars": [{"from": p0.tolist(), "to": p1.tolist()}],
            "joints": [{"type": "flexure", "at": p1.tolist(), "axes": axes, "stiffness": Kf.tolist()}]}
    w_el = sf.Reference(ss.spec_from_doc(doc([elastic] + other, rho=0.0))).massless_omega
    w_fx = sf.Reference(ss.spec_from_doc(doc([flex] + other, rho=0.0))).massless_omega
    assert np.allclose(w_fx, w_el, rtol=1e-10)
    # and with the other chains massive: same again on one mesh (the rigid chain is massless)
    w_el, w_fx = (sf.eigenpulsations(sf.reduce_system(sa.assemble(ss.spec_from_doc(doc([c] + other)), 8)),
                                     count=30) for c in (elastic, flex))
    assert np.allclose(w_fx, w_el, rtol=1e-9)


# ----------------------------------------------------------------------------- locked joint
def test_locked_joint_limit_is_the_welded_chain_with_error_proportional_to_1_over_k():
    L = 0.4
    bars = [{"from": [0.0, 0.0, 0.0], "to": [0.0, 0.0, -L / 2], "material": "steel", "section": {"circle": 0.01}},
            {"from": [0.0, 0.0, -L / 2], "to": [0.0, 0.1, -L], "material": "steel", "section": {"circle": 0.01}}]

    def omega(k):
        joints = [] if k is None else [{"type": "spherical", "at": [0.0, 0.0, -L / 2], "stiffness": k}]
        spec = ss.spec_from_doc(doc([{"bars": bars, "joints": joints}]))
        return sf.eigenpulsations(sf.reduce_system(sa.assemble(spec, 6)), count=12)

    k0 = E * math.pi * 0.01**4 / 64 / (L / 2)            # the bar's own bending stiffness E I / l
    welded = omega(None)
    e4 = np.abs(omega(1e4 * k0) - welded) / welded
    e6 = np.abs(omega(1e6 * k0) - welded) / welded
    assert np.max(e6) < 1e-6
    assert np.allclose(e4 / e6, 100.0, rtol=2e-3)


# ----------------------------------------------------------------------------- vs vibmodel (massless)
import vibmodel  # noqa: E402  (validating the reference against the existing massless model)


def _massless_cases():
    return {"paper": vibmodel.paper_platform(0.2), "paper rigid 1": vibmodel.paper_platform(0.2, rigid_chain=1),
            "paper rigid 3, published": vibmodel.paper_platform(0.5, (0.03, 0.01, 0.02), rigid_chain=3,
                                                                reading="published"),
            "hexapod": vibmodel.hexapod_platform()}


@pytest.mark.parametrize("name", list(_massless_cases()))
def test_massless_reference_equals_vibmodel(name):
    platform = _massless_cases()[name]
    spec = ss.spec_from_toml(vibmodel.dumps(platform))
    w = sf.Reference(spec).massless_omega
    expected = np.sort(platform.model().modes().eigenpulsations)
    assert len(w) == len(expected)
    assert np.max(np.abs(w - expected) / expected) < 1e-9


@pytest.mark.parametrize("name", ["paper", "hexapod"])
def test_massless_transmissibility_is_K_minus_w2M_inverse_K(name):
    platform = _massless_cases()[name]
    model = platform.model()
    K, M = model.eta_K, model.eta_M
    system = sf.reduce_system(sa.assemble(ss.spec_from_toml(vibmodel.dumps(platform)), 1))
    w = np.sort(model.modes().eigenpulsations)
    omega = np.array([0.0, 0.3 * w[0], np.sqrt(w[2] * w[3]), 1.7 * w[-1], 10 * w[-1]])
    T = sf.transmissibility(system, omega)
    for Ti, wi in zip(T, omega, strict=True):
        expected = np.linalg.solve(K - wi**2 * M, K)
        assert np.linalg.norm(Ti - expected) / np.linalg.norm(expected) < 1e-9
    assert np.abs(T[0] - np.eye(6)).max() < 1e-9
