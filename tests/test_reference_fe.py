"""Tests of the independent reference models (tests/reference): frame FE vs OpenSeesPy,
and closed-form checks.  Nothing here imports vibmodel."""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from reference import frame_fe as fe  # noqa: E402
from reference.platform_docs import hexapod_doc, mixed_doc, platform_doc, random_chain, unit  # noqa: E402

PAPER_CASES = {
    "i": (0.2, (0.01, 0.01, 0.01)),
    "ii": (0.5, (0.01, 0.01, 0.01)),
    "iii": (0.2, (0.03, 0.01, 0.01)),
    "iv": (0.2, (0.03, 0.01, 0.02)),
}
AGREE = 1e-8  # frame_fe vs OpenSees, relative


# ----------------------------------------------------------------------------- helpers
def _scale(lc):
    return np.diag([1.0, 1.0, 1.0, 1.0 / lc, 1.0 / lc, 1.0 / lc])


def rel_diff_K(k1, k2, lc):
    """Relative Frobenius difference with rotations scaled by the length scale."""
    d = _scale(lc)
    den = np.linalg.norm(d @ k1 @ d)
    return np.linalg.norm(d @ (k1 - k2) @ d) / den if den > 0 else np.linalg.norm(k1 - k2)


def rel_diff_p(p1, p2):
    p1, p2 = np.asarray(p1), np.asarray(p2)
    assert p1.shape == p2.shape
    return float(np.max(np.abs(p1 - p2) / np.maximum(np.abs(p1), 1e-300 + np.max(np.abs(p1)) * 1e-12)))


# ----------------------------------------------------------------------------- FE vs OpenSees
# OpenSeesPy (and the system libblas3 it needs) is installed by .ci/run: a missing engine is a
# failure, not a skip.
from reference import opensees_platform as ops_mod  # noqa: E402


def _compare(doc, tol=AGREE):
    return _compare_engines(doc, tol)


def _compare_engines(doc, tol):
    a = fe.platform_stiffness(doc)
    b = ops_mod.platform_stiffness(doc)
    lc = a["length_scale"]
    worst = 0.0
    for ca, cb in zip(a["chains"], b["chains"], strict=True):
        r = rel_diff_K(ca["K"], cb["K"], lc)
        worst = max(worst, r)
        assert r < tol, (ca["name"], r)
    assert rel_diff_K(a["K"], b["K"], lc) < tol
    pa, pb = fe.eigenpulsations_from(a), fe.eigenpulsations_from(b)
    assert pa.shape == pb.shape
    assert rel_diff_p(pa, pb) < tol
    return worst, pa


@pytest.mark.parametrize("case", list(PAPER_CASES))
def test_paper_a_fe_vs_opensees(case):
    l, d = PAPER_CASES[case]
    _, p = _compare(fe.paper_doc(l, d))
    assert p.shape == (6,) and np.all(p > 0)


@pytest.mark.parametrize("case", ["i", "iv"])
def test_paper_b_fe_vs_opensees(case):
    l, d = PAPER_CASES[case]
    _, p = _compare(fe.paper_doc(l, d, rigid_chain=1))
    assert p.shape == (4,) and np.all(p > 0)


def test_hexapod_fe_vs_opensees():
    _, p = _compare(hexapod_doc())
    assert p.shape == (6,) and np.all(p > 0)


def test_mixed_joints_fe_vs_opensees():
    _, p = _compare(mixed_doc())
    assert p.shape == (6,)


def test_two_rigid_chains_fe_vs_opensees():
    doc = fe.paper_doc(0.2, (0.03, 0.01, 0.02))
    doc["chains"][0]["rigid"] = True
    doc["chains"][1]["rigid"] = True
    _, p = _compare(doc)
    st = fe.platform_stiffness(doc)
    assert st["P"].shape == (6, 2)  # 6 - 2 - 2 constraints
    assert p.shape == (2,) and np.all(p > 0)


# ----------------------------------------------------------------------------- closed form
def _tip_stiffness_local(L, E, G, A, J, Iy, Iz):
    """docs/method.md section 3: cantilever clamped at x = +L, loaded at x = 0, FE ordering."""
    k = np.zeros((6, 6))
    k[0, 0] = E * A / L
    k[3, 3] = G * J / L
    k[1, 1], k[1, 5], k[5, 1], k[5, 5] = (12 * E * Iz / L**3, 6 * E * Iz / L**2,
                                          6 * E * Iz / L**2, 4 * E * Iz / L)
    k[2, 2], k[2, 4], k[4, 2], k[4, 4] = (12 * E * Iy / L**3, -6 * E * Iy / L**2,
                                          -6 * E * Iy / L**2, 4 * E * Iy / L)
    return k


def _transport(p):
    x, y, z = p
    s = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    t = np.eye(6)
    t[:3, 3:] = -s
    return t


def test_cantilever_closed_form():
    E, G = 2.1e11, 8.0e10
    P, Q = np.array([0.3, 0.1, -0.05]), np.array([0.5, -0.2, -0.6])
    b, h = 0.02, 0.01
    yh = np.array([0.2, 1.0, 0.4])
    doc = platform_doc([{"bars": [{"from": P.tolist(), "to": Q.tolist(), "material": "steel",
                           "section": {"rectangle": [b, h], "y": yh.tolist()}}]}])
    K = fe.platform_stiffness(doc)["chains"][0]["K"]
    L = np.linalg.norm(Q - P)
    x = (Q - P) / L
    y = unit(yh - (yh @ x) * x)
    z = np.cross(x, y)
    lam = np.vstack([x, y, z])
    aa, cc = max(b, h), min(b, h)
    J = aa * cc**3 * (1 / 3 - 0.21 * cc / aa * (1 - cc**4 / (12 * aa**4)))
    k = _tip_stiffness_local(L, E, G, b * h, J, b * h**3 / 12, h * b**3 / 12)
    L6 = np.zeros((6, 6))
    L6[:3, :3] = lam
    L6[3:, 3:] = lam
    Kp = L6.T @ k @ L6
    Kexp = _transport(P).T @ Kp @ _transport(P)
    assert rel_diff_K(K, Kexp, 1.0) < 1e-12


def test_spherical_at_platform_no_moment_stiffness():
    A, B, C = [0.2, 0.1, 0.0], [0.4, 0.0, -0.4], [0.2, -0.1, -0.6]
    doc = platform_doc([{"joints": [{"type": "spherical", "at": A}],
                 "bars": [{"from": A, "to": B, "material": "steel", "section": {"circle": 0.01}},
                          {"from": B, "to": C, "material": "steel",
                           "section": {"tube": [0.012, 0.008]}}]}])
    K = fe.platform_stiffness(doc)["chains"][0]["K"]
    sA = np.array([[0, -A[2], A[1]], [A[2], 0, -A[0]], [-A[1], A[0], 0]])
    rot_about_A = np.vstack([sA, np.eye(3)])  # u_O = A x theta keeps A fixed
    assert np.linalg.norm(K @ rot_about_A) < 1e-12 * np.linalg.norm(K)
    assert np.linalg.matrix_rank(K, tol=1e-9 * np.linalg.norm(K)) == 3


def test_axial_strut_rank_one():
    E, d = 2.1e11, 0.01
    A, B = np.array([0.1, -0.2, 0.05]), np.array([0.3, 0.1, -0.5])
    doc = platform_doc([{"joints": [{"type": "spherical", "at": A.tolist()},
                            {"type": "spherical", "at": B.tolist()}],
                 "bars": [{"from": A.tolist(), "to": B.tolist(), "material": "steel",
                           "section": {"circle": d}}]}])
    K = fe.platform_stiffness(doc)["chains"][0]["K"]
    L = np.linalg.norm(B - A)
    n = (B - A) / L
    w = np.concatenate([n, np.cross(A, n)])  # line (Pluecker) coordinates, FE ordering
    Kexp = E * math.pi * d**2 / 4 / L * np.outer(w, w)
    assert rel_diff_K(K, Kexp, 1.0) < 1e-12


def test_mass_matrix_parallel_axis_and_kinetic_energy():
    m, c = 7.0, np.array([0.1, -0.2, 0.3])
    Jc = np.array([[0.4, 0.02, -0.01], [0.02, 0.5, 0.03], [-0.01, 0.03, 0.6]])
    M = fe.mass_matrix({"mass": m, "inertia": Jc.tolist(), "centre": c.tolist()})
    assert np.allclose(M, M.T, rtol=0, atol=1e-15)
    assert np.allclose(M[3:, 3:], Jc + m * (c @ c * np.eye(3) - np.outer(c, c)), atol=1e-14)
    rng = np.random.default_rng(1)
    for _ in range(5):
        v = rng.normal(size=6)
        vc = v[:3] + np.cross(v[3:], c)
        T = 0.5 * m * vc @ vc + 0.5 * v[3:] @ Jc @ v[3:]
        assert math.isclose(0.5 * v @ M @ v, T, rel_tol=1e-13)
    M0 = fe.mass_matrix({"mass": m, "inertia": [1.0, 2.0, 3.0]})
    assert np.allclose(M0, np.diag([m, m, m, 1.0, 2.0, 3.0]))


def test_element_factor_is_exact():
    props = fe.section_properties({"rectangle": [0.02, 0.01]})
    p0, p1 = np.array([0.1, 0.2, 0.3]), np.array([-0.2, 0.5, -0.4])
    k = fe.bar_stiffness_global(p0, p1, 2.1e11, 8e10, props, [0.0, 1.0, 1.0])
    f = fe._bar_factor(p0, p1, 2.1e11, 8e10, props, [0.0, 1.0, 1.0])
    assert np.linalg.norm(f.T @ f - k) < 1e-12 * np.linalg.norm(k)
    # six rigid-body modes
    for j in range(6):
        r = np.concatenate([fe.transport(p0)[:, j], fe.transport(p1)[:, j]])
        assert np.linalg.norm(k @ r) < 1e-12 * np.linalg.norm(k)


def test_paper_consistent_i_a_sanity():
    p = fe.eigenpulsations(fe.paper_doc(0.2, (0.01, 0.01, 0.01)))
    assert p.shape == (6,) and np.all(np.isfinite(p)) and np.all(p > 0)
    assert np.all(np.diff(p) <= 0)
    # 120-degree symmetry: two degenerate pairs
    assert math.isclose(p[0], p[1], rel_tol=1e-8)
    assert math.isclose(p[4], p[5], rel_tol=1e-8)


def test_paper_rigid_chain_motion_space():
    l = 0.2
    doc = fe.paper_doc(l, (0.01, 0.01, 0.01), rigid_chain=1)
    P = fe.platform_stiffness(doc)["P"]
    A1 = np.array([l / 2, 0.0, 0.0])
    a = np.array([-0.5, 0.0, -math.sqrt(3) / 2])  # B1C1
    sA = np.array([[0, -A1[2], A1[1]], [A1[2], 0, -A1[0]], [-A1[1], A1[0], 0]])
    U = np.hstack([np.vstack([sA, np.eye(3)]), np.concatenate([a, np.zeros(3)])[:, None]])
    assert P.shape == (6, 4)
    # same subspace: U lies in span(P) and P in span(U)
    for X, Y in ((U, P), (P, U)):
        res = X - Y @ np.linalg.lstsq(Y, X, rcond=None)[0]
        assert np.linalg.norm(res) < 1e-9 * np.linalg.norm(X)


def test_mechanism_gives_zero_not_nan():
    doc = fe.paper_doc(0.2)
    doc["chains"] = doc["chains"][:1]  # a single chain: 4 zero-stiffness motions
    p = fe.eigenpulsations(doc)
    assert p.shape == (6,) and np.all(np.isfinite(p))
    assert np.count_nonzero(p == 0.0) == 4 and np.all(p[:2] > 0)


def test_locked_platform_and_published_reading():
    doc = fe.paper_doc(0.2)
    for ch in doc["chains"]:
        ch["rigid"] = True
        for b in ch["bars"]:  # rigid chains may omit material data
            b.pop("material")
            b.pop("section")
    assert fe.platform_stiffness(doc)["P"].shape == (6, 0)
    assert fe.eigenpulsations(doc).shape == (0,)
    doc = fe.paper_doc(0.2)
    doc["chains"][0]["bars"][0]["stiffness_length"] = 0.2
    with pytest.raises(NotImplementedError):
        fe.platform_stiffness(doc)


def test_strut_in_series_with_cantilever_internal_spin():
    """S-bar-S-bar-clamped: the first bar spins freely (internal zero-energy mode) and
    is an axial strut in series with the cantilever's force-only compliance at B."""
    E, G, d1, d2 = 2.1e11, 8e10, 0.004, 0.02
    A, B, C = np.array([0.1, 0.0, 0.0]), np.array([0.3, 0.05, -0.35]), np.array([0.2, 0.1, -0.6])
    doc = platform_doc([{"joints": [{"type": "spherical", "at": A.tolist()},
                            {"type": "spherical", "at": B.tolist()}],
                 "bars": [{"from": A.tolist(), "to": B.tolist(), "material": "steel",
                           "section": {"circle": d1}},
                          {"from": B.tolist(), "to": C.tolist(), "material": "steel",
                           "section": {"circle": d2}}]}])
    K = fe.platform_stiffness(doc)["chains"][0]["K"]
    L1, L2 = np.linalg.norm(B - A), np.linalg.norm(C - B)
    n = (B - A) / L1
    x = (C - B) / L2
    y = unit(np.cross([0.0, 0.0, 1.0], x))
    lam = np.vstack([x, y, np.cross(x, y)])
    I2 = math.pi * d2**4 / 64
    k = _tip_stiffness_local(L2, E, G, math.pi * d2**2 / 4, 2 * I2, I2, I2)
    L6 = np.zeros((6, 6))
    L6[:3, :3] = lam
    L6[3:, 3:] = lam
    h = np.linalg.inv(L6.T @ k @ L6)[:3, :3]  # translation under a pure force at B
    flex = L1 / (E * math.pi * d1**2 / 4) + n @ h @ n
    w = np.concatenate([n, np.cross(A, n)])
    assert rel_diff_K(K, np.outer(w, w) / flex, 1.0) < 1e-10


def test_joint_releases_add_up():
    a = unit([0.3, -0.2, 1.0])
    A, B, C = [0.2, 0.0, 0.0], [0.3, 0.1, -0.4], [0.1, 0.0, -0.7]

    def chain(joints):
        return {"joints": joints,
                "bars": [{"from": A, "to": B, "material": "steel", "section": {"circle": 0.01}},
                         {"from": B, "to": C, "material": "steel", "section": {"circle": 0.01}}]}

    k_cyl = fe.chain_stiffness(chain([{"type": "cylindrical", "at": B, "axis": a.tolist()}]),
                               platform_doc([])["materials"])
    k_sum = fe.chain_stiffness(chain([{"type": "revolute", "at": B, "axis": a.tolist()},
                                      {"type": "prismatic", "at": B, "axis": (-a).tolist()}]),
                               platform_doc([])["materials"])
    assert rel_diff_K(k_cyl, k_sum, 1.0) < 1e-12
    with pytest.raises(ValueError):
        fe.chain_stiffness(chain([{"type": "spherical", "at": [9.0, 9.0, 9.0]}]),
                           platform_doc([])["materials"])


def test_paper_doc_geometry():
    l = 0.3
    doc = fe.paper_doc(l, (0.01, 0.02, 0.03), rigid_chain=2)
    assert [c["rigid"] for c in doc["chains"]] == [False, True, False]
    for ch in doc["chains"]:
        A, B = (np.array(p) for p in (ch["bars"][0]["from"], ch["bars"][0]["to"]))
        C = np.array(ch["bars"][1]["to"])
        assert math.isclose(np.linalg.norm(A[:2]), l / 2) and A[2] == 0
        assert math.isclose(np.linalg.norm(B - A), 2 * l)
        assert math.isclose(np.linalg.norm(C - B), l)
        assert math.isclose(np.linalg.norm(C[:2]), l)
        cosang = (A - B) @ (C - B) / (2 * l * l)
        assert math.isclose(cosang, -0.5, abs_tol=1e-12)  # interior angle 120 deg
    assert np.allclose(doc["body"]["inertia"], [10 * l**2 / 32, 10 * l**2 / 32, 10 * l**2 / 16])


@pytest.mark.parametrize("seed", range(6))
def test_random_chains_fe_vs_opensees(seed):
    rng = np.random.default_rng(seed)
    doc = platform_doc([random_chain(rng) for _ in range(4)])
    _compare(doc)
