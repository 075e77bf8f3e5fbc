"""The consistent reading agrees with an independent frame finite-element model (and OpenSeesPy).

The reference models in tests/reference were written separately from the screw code (direct
stiffness method with releases; OpenSeesPy). Agreement to 1e-6 relative is required; we see ~1e-13.
"""
import numpy as np
import pytest
from reference import frame_fe as fe
from reference import opensees_platform as ose
from reference.platform_docs import hexapod_doc, mixed_doc, platform_doc, random_chain

import vibmodel

TOL = 1e-6
PAPER_CASES = {"i": (0.2, (0.01, 0.01, 0.01)), "ii": (0.5, (0.01, 0.01, 0.01)),
               "iii": (0.2, (0.03, 0.01, 0.01)), "iv": (0.2, (0.03, 0.01, 0.02))}
PI = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])   # [θ;δ] → [u;θ]


def _rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-12 * np.max(np.abs(b)))))


@pytest.mark.parametrize("case", list(PAPER_CASES))
@pytest.mark.parametrize("rigid", [None, 1, 2, 3])
def test_paper_consistent_reading_matches_frame_fe(case, rigid):
    l, d = PAPER_CASES[case]
    ref = fe.eigenpulsations(fe.paper_doc(l, d, rigid_chain=rigid))
    got = vibmodel.paper_platform(l, d, rigid_chain=rigid).model().modes().eigenpulsations
    assert got.shape == ref.shape
    assert _rel(got, ref) < TOL


@pytest.mark.parametrize("case", ["i", "iv"])
def test_paper_chain_stiffness_matches_opensees(case):
    """Each chain's ηK (screw model) equals Πᵀ K_FE Π of OpenSeesPy's static condensation."""
    l, d = PAPER_CASES[case]
    ref = ose.platform_stiffness(fe.paper_doc(l, d))
    model = vibmodel.paper_platform(l, d).model()
    for Kref, Kscrew in zip((c["K"] for c in ref["chains"]), model.chain_stiffness):
        expected = PI.T @ Kref @ PI
        assert np.abs(Kscrew - expected).max() < TOL * np.abs(expected).max()


def _check_doc(doc, tol=TOL):
    ref = fe.platform_stiffness(doc)
    model = vibmodel.config.from_dict(doc).model()
    assert np.abs(model.eta_M - PI.T @ ref["M"] @ PI).max() < 1e-12 * np.abs(ref["M"]).max()
    for c, Kscrew in zip(ref["chains"], model.chain_stiffness):
        if Kscrew is not None:
            expected = PI.T @ c["K"] @ PI
            assert np.abs(Kscrew - expected).max() < tol * np.abs(expected).max(), c["name"]
    got = model.modes().eigenpulsations
    want = fe.eigenpulsations_from(ref)
    assert got.shape == want.shape
    nz = want > 1e-9 * want.max()
    assert _rel(got[nz], want[nz]) < tol
    assert np.all(got[~nz] == 0.0)
    return got


def test_general_hexapod_with_bent_leg_and_full_inertia():
    _check_doc(hexapod_doc())


def test_mixed_joint_types_offset_centre():
    _check_doc(mixed_doc())


@pytest.mark.parametrize("seed", range(8))
def test_random_platforms(seed):
    rng = np.random.default_rng(100 + seed)
    doc = platform_doc([random_chain(rng) for _ in range(int(rng.integers(3, 6)))],
               body={"mass": float(rng.uniform(1, 30)), "inertia": list(rng.uniform(0.05, 0.1, 3)),
                     "centre": list(rng.uniform(-0.05, 0.05, 3))})
    if rng.random() < 0.5:
        doc["chains"][0]["rigid"] = True
    if fe.platform_stiffness(doc)["P"].shape[1] == 0:      # the FE says: locked
        with pytest.raises(vibmodel.LockedError):
            vibmodel.config.from_dict(doc).model()
        return
    _check_doc(doc)


@pytest.mark.parametrize("legs", ["UPS", "SPS"])
def test_hexapod_preset_matches_frame_fe(legs):
    """SPS legs have a redundant spin (linearly dependent joint screws): still exact."""
    plat = vibmodel.hexapod_platform(legs=legs, platform_half_angle=np.radians(20), centre=(0, 0, 0.05))
    got = _check_doc(vibmodel.config.to_dict(plat))
    assert got.size == 6 and np.all(got > 0)
    assert all(c.redundancy() == (1 if legs == "SPS" else 0) for c in plat.chains)


def test_two_rigid_chains_intersection_matches_fe():
    doc = fe.paper_doc(0.2, (0.03, 0.01, 0.02))
    doc["chains"][0]["rigid"] = True
    doc["chains"][1]["rigid"] = True
    got = _check_doc(doc)
    assert got.size == 2
