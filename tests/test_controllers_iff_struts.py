"""IFF and DVF on hexapods against a separate strut-level model, stability for every gain, the DVF
locked limit and the IFF zeros (issue 21).

The strut-level model written here: each leg a two-force member (spherical/universal ends) of axial
stiffness ``k_b = (L₁/(E A₁) + L₂/(E A₂))⁻¹`` (piston rod and cylinder in series) in series with the
actuator's spring ``k_a``; leg extension ``l = J Δ`` with the row ``J_i = [(P_i × n_i)ᵀ, n_iᵀ]``
(``n_i`` unit from base joint to platform joint); a massless junction, so for a force ``u`` in parallel
with ``k_a`` and a dashpot ``c`` the tension is ``N = k_b (l − y) = k_a y + c ẏ − u`` (``y`` the
actuator's extension); the platform ``M Δ̈ = −Jᵀ N`` with ``M`` from the body's kinetic energy
``½ m |δ̇ − S θ̇|² + ½ θ̇ᵀ J_c θ̇`` (``S v = c × v``). The series stiffness ``(1/k_b + 1/k_a)⁻¹`` follows.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from controllers import design_struts, strut_plant
from controllers.root_locus import open_loop_pulsations, poles
from controllers.struts import iff_zeros
from vibmodel.presets.hexapod import hexapod_platform


def skew(c):
    return np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])


def strut_level(plat, ka):
    """``(M, J, k_b)`` of the strut-level model (module docstring)."""
    b = plat.body
    S = skew(np.asarray(b.centre, float))
    M = np.zeros((6, 6))
    M[:3, :3] = np.asarray(b.inertia, float) + b.mass * S.T @ S
    M[:3, 3:] = -b.mass * S.T
    M[3:, :3] = -b.mass * S
    M[3:, 3:] = b.mass * np.eye(3)
    J, kb = [], []
    for ch in plat.chains:
        P, B = np.asarray(ch.bars[0].start, float), np.asarray(ch.bars[-1].end, float)
        n = (P - B) / np.linalg.norm(P - B)
        J.append(np.concatenate([np.cross(P, n), n]))
        kb.append(1.0 / sum(np.linalg.norm(np.subtract(bar.end, bar.start)) / (bar.material.E * bar.section.A) for bar in ch.bars))
    return M, np.array(J), np.array(kb)


def iff_poles(plat, ka, g):
    M, J, kb = strut_level(plat, ka)
    ks, beta = kb * ka / (kb + ka), kb / (kb + ka)          # N = k_s l − β u,  u = g w,  ẇ = N
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((6, 6)), np.eye(6), np.zeros((6, 6))],
                  [-Mi @ J.T @ np.diag(ks) @ J, np.zeros((6, 6)), Mi @ J.T @ np.diag(beta * g)],
                  [np.diag(ks) @ J, np.zeros((6, 6)), -np.diag(beta * g)]])
    return np.linalg.eigvals(A)


def dvf_poles(plat, ka, c):
    M, J, kb = strut_level(plat, ka)                          # c ẏ = k_b (J Δ − y) − k_a y
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((6, 6)), np.eye(6), np.zeros((6, 6))],
                  [-Mi @ J.T @ np.diag(kb) @ J, np.zeros((6, 6)), Mi @ J.T @ np.diag(kb)],
                  [np.diag(kb / c) @ J, np.zeros((6, 6)), -np.diag((kb + ka) / c)]])
    return np.linalg.eigvals(A)


def same_poles(a, b, scale):
    """Largest ``|a − b| / max(|b|, scale)`` over the best pairing (poles relative to their size)."""
    cost = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(cost)
    return float(np.max(cost[r, c] / np.maximum(np.abs(b[c]), scale)))


def random_hexapod(rng, **kw):
    return hexapod_platform(base_radius=rng.uniform(0.3, 0.7), platform_radius=rng.uniform(0.15, 0.35),
                            height=rng.uniform(0.3, 0.9), base_half_angle=np.radians(rng.uniform(8, 25)),
                            platform_half_angle=np.radians(rng.uniform(8, 25)), mass=rng.uniform(5, 40),
                            strut_diameter=rng.uniform(0.01, 0.03), legs=str(rng.choice(["UPS", "SPS"])),
                            centre=tuple(rng.uniform(-0.05, 0.05, 3)), **kw)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_iff_and_dvf_poles_equal_the_strut_level_model(seed):
    rng = np.random.default_rng(seed)
    ka = float(10 ** rng.uniform(6, 8))
    plat = random_hexapod(rng, actuator_stiffness=ka)
    P = strut_plant(plat.model(), damping=0)
    w = open_loop_pulsations(P)
    for g in (0.3 * w[0], 2 * w[-1], 50 * w[-1]):
        assert same_poles(poles(P, "iff", g), iff_poles(plat, ka, g), w[-1]) <= 1e-9
    for c in (0.01 * ka / w[-1], ka / w[0], 100 * ka / w[0]):
        assert same_poles(poles(P, "dvf", c), dvf_poles(plat, ka, c), w[-1]) <= 1e-9


@pytest.mark.parametrize("seed", [3, 4, 5, 6])
def test_iff_is_stable_for_every_gain(seed):
    rng = np.random.default_rng(seed)
    kw = dict(actuator_stiffness=float(10 ** rng.uniform(5.5, 8)))
    if seed % 2:
        kw["flexure"] = [float(v) for v in (rng.uniform(20, 500), rng.uniform(10, 100), rng.uniform(10, 100),
                                            rng.uniform(5e7, 3e8), rng.uniform(1e6, 3e7), rng.uniform(1e6, 3e7))]
    P = strut_plant(random_hexapod(rng, **kw).model(), damping=0.002)
    w = open_loop_pulsations(P)
    for g in np.geomspace(1e-3 * w[0], 1e3 * w[-1], 60):
        for structure, corner in (("iff", None), ("iff-hpf", 0.3 * w[0])):
            lam = poles(P, structure, g, corner)
            nonzero = np.abs(lam) > 1e-6 * w[0]
            assert np.all(lam[nonzero].real < 0), (structure, g)
            assert np.all(np.abs(lam[~nonzero]) < 1e-6 * w[0])


def test_ideal_struts_leave_six_zero_poles_never_counted():
    d = design_struts(strut_plant(hexapod_platform(actuator_stiffness=1e7).model()), "iff")
    w1 = d.modes[0].omega
    assert len(d.zero_frequency_poles) == 6
    assert max(abs(p) for p in d.zero_frequency_poles) < 1e-6 * w1
    assert d.static_stiffness_ratio == 0.0
    assert all(m.zero == 0.0 and math.isinf(m.zeta_max) for m in d.modes)
    assert 0 < d.worst_case_min_damping_ratio <= d.nominal_min_damping_ratio <= 1.0


def test_iff_zeros_are_the_free_actuator_platform():
    flex = [236.0, 33.0, 33.0, 1.2e8, 1e7, 1e7]
    rng = np.random.default_rng(7)
    geo = dict(height=0.55, base_radius=0.45, mass=15.0, centre=(0.0, 0.01, 0.03))
    P = strut_plant(hexapod_platform(actuator_stiffness=float(rng.uniform(1e6, 1e8)), flexure=flex, **geo).model())
    free = hexapod_platform(actuator="free", flexure=flex, **geo).model()
    ref = np.sort(free.modes().eigenpulsations)
    assert np.allclose(iff_zeros(P), ref, rtol=1e-8, atol=0)


def test_dvf_infinite_gain_locks_the_struts():
    flex = [236.0, 33.0, 33.0, 1.2e8, 1e7, 1e7]
    ka = 3e6
    P = strut_plant(hexapod_platform(actuator_stiffness=ka, flexure=flex).model(), damping=0)
    locked = np.sort(hexapod_platform(actuator="locked", flexure=flex).model().modes().eigenpulsations)
    errs = []
    for c in (1e3, 1e5, 1e7):
        c_ = c * ka / locked[0]
        lam = poles(P, "dvf", c_)
        osc = np.sort(lam[lam.imag > 1e-3 * locked[0]].imag)
        errs.append(float(np.max(np.abs(osc - locked) / locked)))
    assert errs[-1] < 1e-9
    assert errs[0] > errs[1] > errs[2]          # converging as c grows
