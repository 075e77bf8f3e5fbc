"""Properties of the screw model on random platforms and under symmetry, scale and stiffness limits.

Random platforms (3–7 chains, every joint and section kind, offset centre, full inertia) agree with the
independent frame FE model; a rigid chain's index is a relabelling under the 120° symmetry; closed-form
scaling laws hold; files round-trip exactly; modes are mass-normalised with small residuals; a stiffened
chain converges to the rigid-chain model at rate 1/s.
"""
from __future__ import annotations

import copy

import numpy as np
import pytest
from reference import frame_fe as fe
from reference.platform_docs import random_doc

import vibmodel
from vibmodel import config
from vibmodel.mechanics.screws import ETA


def fe_eigenpulsations(doc):
    """frame_fe eigenpulsations, with the rigid-chain motion space found with an absolute floor
    (frame_fe's relative-only tolerance calls a fully mobile rigid chain 'locked')."""
    st = fe.platform_stiffness(doc)
    rig = [c["K"] for c in st["chains"] if c["rigid"]]
    if rig:
        lc = st["length_scale"]
        d = np.diag([1.0] * 3 + [1.0 / lc] * 3)
        ks = sum(d @ k @ d for k in rig)
        w, v = np.linalg.eigh(0.5 * (ks + ks.T))
        st["P"] = d @ v[:, w <= 1e-10 * max(np.max(np.abs(w)), 1.0 / lc)]
    return st, fe.eigenpulsations_from(st)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("scale", [1e-3, 1.0, 10.0])
def test_random_platforms_every_joint_type_match_frame_fe(seed, scale):
    """Chain stiffnesses (ηK = Πᵀ K_FE Π) and eigenpulsations agree with frame_fe to 1e-6."""
    rng = np.random.default_rng(1000 * seed + int(np.log10(scale) + 3))
    for nrigid in (0, 1, 2):
        doc = random_doc(rng, scale=scale, nrigid=nrigid, max_joints=6 if nrigid else 4)
        plat = config.from_dict(doc)
        try:
            model = plat.model()
        except vibmodel.LockedError:
            st, pf = fe_eigenpulsations(doc)
            assert pf.size == 0
            continue
        st, pf = fe_eigenpulsations(doc)
        p = model.modes().eigenpulsations
        typical = max([np.linalg.norm(k["K"]) for k in st["chains"] if not k["rigid"]] + [0.0])
        for ch, kfe, ks in zip(plat.chains, st["chains"], model.chain_stiffness, strict=True):
            if ks is not None:
                ref = ETA @ kfe["K"] @ ETA
                den = max(np.linalg.norm(ref), 1e-12 * typical)
                if den > 1e-6:       # (a fully mobile chain has K = 0 up to rounding)
                    assert np.linalg.norm(ks - ref) / den < 1e-6, ch.name
        assert p.shape == pf.shape
        if pf.size and pf.max() > 1e-6:
            nz = pf > 1e-9 * pf.max()
            np.testing.assert_allclose(p[nz], pf[nz], rtol=1e-6)
            assert np.all(p[~nz] == 0)


@pytest.mark.parametrize("reading", ["consistent", "published"])
@pytest.mark.parametrize("d", [(0.01, 0.01, 0.01), (0.03, 0.01, 0.02)])
def test_rigid_chain_index_is_a_relabelling(reading, d):
    """By the 120° symmetry, chain k rigid with diameters d equals chain 1 rigid with d rotated."""
    p1 = vibmodel.paper_platform(0.2, d, rigid_chain=1, reading=reading).model().modes().eigenpulsations
    for k in (2, 3):
        dk = tuple(np.roll(d, k - 1))
        pk = vibmodel.paper_platform(0.2, dk, rigid_chain=k, reading=reading).model().modes().eigenpulsations
        np.testing.assert_allclose(pk, p1, rtol=1e-12)


def test_scaling_laws():
    """p ∝ 1/√m (J ∝ m), p ∝ √E (G alike), p ∝ √s under full geometric similarity (l, d × s)."""
    ref = vibmodel.paper_platform(0.2).model().modes().eigenpulsations
    np.testing.assert_allclose(vibmodel.paper_platform(0.2, m=40.0).model().modes().eigenpulsations, ref / 2, rtol=1e-12)
    np.testing.assert_allclose(vibmodel.paper_platform(0.2, E=8.4e11, G=3.2e11).model().modes().eigenpulsations,
                               2 * ref, rtol=1e-12)
    np.testing.assert_allclose(vibmodel.paper_platform(2.0, (0.1,) * 3).model().modes().eigenpulsations,
                               np.sqrt(10) * ref, rtol=1e-12)


def test_random_round_trip_exact():
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = config.from_dict(random_doc(rng, nrigid=int(rng.integers(0, 2))))
        text = config.dumps(p)
        p2 = config.loads(text)
        assert p2 == p
        assert config.dumps(p2) == text


def test_modes_mass_normalised_and_residuals_on_random_platforms():
    rng = np.random.default_rng(7)
    for it in range(15):
        try:
            m = config.from_dict(random_doc(rng, nrigid=it % 3)).model()
        except vibmodel.LockedError:
            continue
        md = m.modes()
        phi, p = md.shapes, md.eigenpulsations
        assert np.all(np.isfinite(p)) and np.all(np.diff(p) <= 0)
        np.testing.assert_allclose(phi.T @ m.mass @ phi, np.eye(m.dof), atol=1e-9)
        r = m.stiffness @ phi - m.mass @ phi * p**2
        assert np.max(np.abs(r)) <= 1e-12 * np.abs(m.stiffness).max() * max(1.0, np.abs(phi).max())
        assert len(md.blocks) == 1   # no symmetry: one block


def test_rigid_limit_on_random_platform():
    """Stiffening one chain by s: the low eigenpulsations converge to the rigid-chain ones with an
    error ∝ 1/s (checked from 1e12 to 1e14) and are within 1e-9 at s = 1e16."""
    rng = np.random.default_rng(11)
    done = 0
    while done < 3:
        doc = random_doc(rng)
        doc["materials"]["stiff"] = {"E": 2.1e11, "G": 8e10}
        for b in doc["chains"][0]["bars"]:
            b["material"] = "stiff"
        rig = copy.deepcopy(doc)
        rig["chains"][0]["rigid"] = True
        try:
            pr = config.from_dict(rig).model().modes().eigenpulsations
        except vibmodel.LockedError:
            continue
        if pr.size == 6 or pr.min() <= 0:
            continue
        err = []
        for s in (1e12, 1e14, 1e16):
            doc["materials"]["stiff"] = {"E": 2.1e11 * s, "G": 8e10 * s}
            pe = config.from_dict(doc).model().modes().eigenpulsations
            err.append(np.max(np.abs(pe[6 - pr.size:] - pr) / pr))
        assert err[2] < 1e-9
        assert 80 < err[0] / err[1] < 120
        done += 1
