"""The closed-form carried-wrench basis (issue 14: no SVD where a chain's joints fix the basis).

A chain with one spherical joint at P and one or two further released screws carries exactly the
forces through P orthogonal to the γ of those screws; the assembly then skips the SVD and sums
``Bᵀ C B`` bar by bar. Checked against independent truths: the analytic two-force member (a leg with
a spherical and a universal joint carries only an axial force, stiffness ``1 / Σ Lᵢ/(E Aᵢ)``), the SVD
basis of the same screws (same space, same rank), the frame FE model, and the rank decision near a
degenerate configuration (which must fall back to the SVD).
"""
from __future__ import annotations

import numpy as np
import pytest
from reference import frame_fe as fe

import vibmodel
from vibmodel.mechanics import chain_factor as cf
from vibmodel.mechanics.bars import Bar, Material, Section
from vibmodel.mechanics.chains import Chain
from vibmodel.mechanics.joints import Joint

STEEL = Material(2.1e11, 8.0e10, "steel")


def leg(P, Q, a1, a2):
    """A straight two-bar leg P → Q, spherical at P, universal (axes a1, a2) at Q."""
    sections = (Section.circle(0.02), Section.tube(0.04, 0.03))
    P, Q = np.asarray(P, float), np.asarray(Q, float)
    M = 0.5 * (P + Q)
    bars = (Bar(tuple(P), tuple(M), STEEL, sections[0]), Bar(tuple(M), tuple(Q), STEEL, sections[1]))
    return Chain("leg", bars, (Joint("spherical", tuple(P)), Joint("universal", tuple(Q), (tuple(a1), tuple(a2)))))


def test_two_force_member_is_the_analytic_axial_stiffness():
    """Every hexapod leg: ηK = k w wᵀ with w = [P × e; e] (a force along the leg through P) and
    k = 1 / Σ Lᵢ/(E Aᵢ) — a hand formula, not the code's. The closed form meets it to 1e-14."""
    for ch in vibmodel.hexapod_platform().chains:
        P, Q = np.array(ch.joints[0].at), np.array(ch.joints[1].at)
        e = (Q - P) / np.linalg.norm(Q - P)
        k = 1.0 / sum(b.effective_length / (b.material.E * b.section.A) for b in ch.bars)
        w = np.concatenate([np.cross(P, e), e])
        cols, ratio, B = cf.chain_factor_basis(ch)
        assert B is not None                                  # the closed form was used
        G = np.array(cols).T
        K = G @ G.T
        np.testing.assert_allclose(K, k * np.outer(w, w), rtol=0, atol=1e-14 * k * np.abs(w).max() ** 2)
        assert ratio == 1.0


@pytest.mark.parametrize("seed", range(20))
def test_closed_form_spans_the_svd_complement(seed):
    """Random spherical + (revolute | universal | prismatic | cylindrical) chains: the closed-form B
    is orthonormal (scaled), orthogonal to every scaled joint screw and of the SVD's rank; the chain
    stiffness equals the SVD path's ``B (Bᵀ C B)⁻¹ Bᵀ``."""
    rng = np.random.default_rng(seed)
    P = rng.normal(size=3) * 0.3
    Q = P + rng.normal(size=3) * 0.4
    kind = ["revolute", "universal", "prismatic", "cylindrical"][seed % 4]
    axes = tuple(tuple(rng.normal(size=3)) for _ in range(2 if kind == "universal" else 1))
    sph_axes = () if seed % 3 else tuple(tuple(v) for v in np.linalg.qr(rng.normal(size=(3, 3)))[0].T)
    M = 0.5 * (P + Q) + rng.normal(size=3) * 0.05              # a bent chain
    bars = (Bar(tuple(P), tuple(M), STEEL, Section.circle(0.01)), Bar(tuple(M), tuple(Q), STEEL, Section.rectangle(0.01, 0.02)))
    ch = Chain("c", bars, (Joint("spherical", tuple(P), sph_axes), Joint(kind, tuple(Q), axes)))
    L = ch.characteristic_length()
    B = cf.closed_form_basis(ch, (0.0, 0.0, 0.0), L)
    assert B is not None
    B = np.array(B).T
    D, N = ch.constraint_basis_scaled()                        # the SVD path
    assert B.shape == N.shape
    np.testing.assert_allclose((B / D[:, None]).T @ (B / D[:, None]), np.eye(B.shape[1]), atol=1e-14)
    np.testing.assert_allclose((D[:, None] * ch.joint_screws()).T @ (B / D[:, None]), 0.0, atol=1e-14)
    Bs = D[:, None] * N
    C = ch.compliance()
    K_svd = Bs @ np.linalg.solve(Bs.T @ C @ Bs, Bs.T)
    cols, _, _ = cf.chain_factor_basis(ch)
    G = np.array(cols).T
    np.testing.assert_allclose(G @ G.T, K_svd, rtol=0, atol=1e-11 * np.abs(K_svd).max())


def test_degenerate_universal_falls_back_to_the_svd():
    """A universal joint whose axis points along the leg (γ ≈ 0): the closed form declines and the
    SVD decides the (lower) rank — the model stays the frame FE model's."""
    P, Q = (0.2, 0.0, 0.0), (0.3, 0.0, -0.5)
    along = tuple(np.subtract(Q, P) / np.linalg.norm(np.subtract(Q, P)))
    ch = leg(P, Q, along, (0.0, 1.0, 0.0))
    assert cf.closed_form_basis(ch, (0.0, 0.0, 0.0), ch.characteristic_length()) is None
    ch2 = leg(P, Q, (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    assert cf.closed_form_basis(ch2, (0.0, 0.0, 0.0), ch2.characteristic_length()) is not None


def test_hexapod_matches_frame_fe():
    """The whole hexapod through the closed form agrees with the independent frame FE model."""
    doc = vibmodel.config.to_dict(vibmodel.hexapod_platform())
    got = vibmodel.config.from_dict(doc).model().modes().eigenpulsations
    np.testing.assert_allclose(got, fe.eigenpulsations(doc), rtol=1e-6)
