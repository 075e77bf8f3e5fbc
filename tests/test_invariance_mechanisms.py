"""Rigid-motion invariance, positivity and rank of ηK, mechanisms, rigid limit (docs/method.md §4, §8)."""
import copy
import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference.platform_docs import hexapod_doc, mixed_doc
from scipy.spatial.transform import Rotation

import vibmodel
from vibmodel import config


def _transform_doc(doc, R, t):
    """Rotate by R and translate by t every point, axis, y hint, inertia and the centre of mass."""
    d = copy.deepcopy(doc)
    P = lambda v: (R @ np.asarray(v, float) + t).tolist()   # noqa: E731
    V = lambda v: (R @ np.asarray(v, float)).tolist()       # noqa: E731
    b = d["body"]
    J = np.asarray(b["inertia"], float)
    J = np.diag(J) if J.ndim == 1 else J
    b["inertia"] = (R @ J @ R.T).tolist()
    b["centre"] = P(b.get("centre", [0, 0, 0]))
    for c in d["chains"]:
        for j in c.get("joints", []):
            j["at"] = P(j["at"])
            for key in ("axis", "normal"):
                if key in j:
                    j[key] = V(j[key])
            if "axes" in j:
                j["axes"] = [V(a) for a in j["axes"]]
        for bar in c["bars"]:
            bar["from"], bar["to"] = P(bar["from"]), P(bar["to"])
            sec = bar.get("section", {})
            if "y" in sec:   # non-circular sections carry their y axis along (see _with_explicit_y)
                sec["y"] = V(sec["y"])
    return d


def _with_explicit_y(doc):
    d = copy.deepcopy(doc)
    for c in d["chains"]:
        for bar in c["bars"]:
            sec = bar.get("section", {})
            if ("rectangle" in sec or "A" in sec) and "y" not in sec:
                x = np.subtract(bar["to"], bar["from"])
                sec["y"] = np.cross([0.0, 0.0, 1.0], x).tolist() if np.linalg.norm(np.cross([0, 0, 1], x)) > 1e-6 \
                    else [0.0, 1.0, 0.0]
    return d


GEOMETRIES = {
    "paper_iv_consistent": lambda: config.to_dict(vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02))),
    "paper_i_published_rigid": lambda: config.to_dict(vibmodel.paper_platform(0.2, rigid_chain=1, reading="published")),
    "hexapod_fe": hexapod_doc,
    "mixed": mixed_doc,
    "hexapod_sps": lambda: config.to_dict(vibmodel.hexapod_platform(legs="SPS", rigid_leg=2)),
}


@pytest.mark.parametrize("name", list(GEOMETRIES))
@given(rotvec=st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
       shift=st.lists(st.floats(-30.0, 30.0), min_size=3, max_size=3))
@settings(max_examples=15, deadline=None)
def test_rotation_translation_invariance(name, rotvec, shift):
    doc = _with_explicit_y(GEOMETRIES[name]())
    p0 = config.from_dict(doc).model().modes().eigenpulsations
    R = Rotation.from_rotvec(rotvec).as_matrix()
    p1 = config.from_dict(_transform_doc(doc, R, np.asarray(shift))).model().modes().eigenpulsations
    assert np.allclose(p1, p0, rtol=1e-9, atol=0)


@pytest.mark.parametrize("name", list(GEOMETRIES))
def test_eta_K_symmetric_psd_and_chain_ranks(name):
    plat = config.from_dict(GEOMETRIES[name]())
    model = plat.model()
    for chain, S in zip(plat.chains, model.chain_stiffness):
        if S is None:
            continue
        assert np.allclose(S, S.T, rtol=0, atol=1e-12 * np.abs(S).max())
        ev = np.linalg.eigvalsh(S)
        assert ev.min() >= -1e-10 * ev.max()
        rank = int(np.sum(ev > 1e-9 * ev.max()))
        assert rank == 6 - chain.mobility()
    ev = np.linalg.eigvalsh(model.stiffness)
    assert ev.min() >= -1e-10 * ev.max()


def test_paper_chain_mobility_is_four():
    for chain in vibmodel.paper_platform().chains:
        assert chain.mobility() == 4 and chain.redundancy() == 0
        assert np.linalg.matrix_rank(chain.stiffness(), tol=1e-6 * np.abs(chain.stiffness()).max()) == 2


def test_two_paper_chains_are_a_two_dof_mechanism(tmp_path):
    doc = config.to_dict(vibmodel.paper_platform())
    doc["chains"] = doc["chains"][:2]
    path = tmp_path / "two_chains.toml"
    path.write_text(config.dumps(config.from_dict(doc)))
    r = subprocess.run([sys.executable, "-m", "vibmodel.cli", "modes", str(path), "--json"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["mechanism_dof"] == 2 and out["dof"] == 6
    assert out["eigenpulsations"][-2:] == [0.0, 0.0] and min(out["eigenpulsations"][:4]) > 1.0
    assert "mechanism" in r.stderr
    # the free motions are exactly those both chains' joints allow: zero strain energy
    model = config.load(path).model()
    for z in model.mechanism.T:
        for S in model.chain_stiffness:
            assert abs(z @ S @ z) < 1e-9 * np.abs(S).max() * (z @ z)
    # statics of a mechanism is an error naming the free motions, exit 2
    r = subprocess.run([sys.executable, "-m", "vibmodel.cli", "static", str(path), "--wrench", "1,0,0,0,0,0"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "free motion" in r.stderr and "Traceback" not in r.stderr


def _scaled_chain1(s, l=0.2, d=(0.03, 0.01, 0.02)):
    return vibmodel.paper_platform(l, d, E=(2.1e11 * s, 2.1e11, 2.1e11), G=(8e10 * s, 8e10, 8e10))


@pytest.mark.parametrize("case", [(0.2, (0.03, 0.01, 0.02)), (0.2, (0.01, 0.01, 0.01)), (0.5, (0.01, 0.03, 0.02))])
def test_rigid_limit_is_the_limit_of_the_elastic_model(case):
    """docs/method.md §8: the paper's claim is wrong — scaling chain 1 by s, the four lowest converge to
    the rigid-chain values with error ∝ 1/s, the two others grow like √s."""
    l, d = case
    rigid = vibmodel.paper_platform(l, d, rigid_chain=1).model().modes().eigenpulsations
    errors, highs = [], []
    scales = [1e2, 1e4, 1e6, 1e8, 1e10]
    for s in scales:
        p = _scaled_chain1(s, l, d).model().modes().eigenpulsations
        errors.append(np.max(np.abs(p[2:] / rigid - 1)))
        highs.append(p[:2] / np.sqrt(s))
    assert errors[3] < 1e-5                          # s = 1e8: the requirement
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 80) & (ratios < 120)), ratios   # error ∝ 1/s (factor 100 per decade pair)
    assert np.allclose(highs[-1], highs[-2], rtol=1e-6)     # the two others ∝ √s


def test_rigid_chain_statics_is_the_stiff_limit():
    F = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.05])
    rigid = vibmodel.paper_platform(rigid_chain=1).model().static(F)
    stiff = _scaled_chain1(1e8, d=(0.01, 0.01, 0.01)).model().static(F)
    assert np.allclose(stiff.delta, rigid.delta, rtol=1e-6, atol=1e-9 * np.abs(rigid.delta).max())
    assert np.allclose(stiff.chain_wrenches["A1B1C1"], rigid.rigid_reaction, rtol=1e-5, atol=1e-8)


def test_locked_solid_is_reported():
    doc = config.to_dict(vibmodel.paper_platform())
    for c in doc["chains"]:
        c["rigid"] = True
    with pytest.raises(vibmodel.LockedError, match="locked"):
        config.from_dict(doc).model()
