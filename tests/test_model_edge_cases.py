"""Edge cases of the model found by attacking it: a chain named ``rigid``, bars a hair from vertical,
near-parallel joint screws far from O (each reproduces a defect named in its docstring)."""
from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
from reference import frame_fe as fe

import vibmodel
from vibmodel import config


def test_chain_named_rigid_keeps_its_wrench():
    """DEFECT: ``StaticResult.chain_wrenches["rigid"]`` (the rigid chains' reaction) overwrites
    the wrench of an elastic chain that is legitimately named ``rigid``."""
    p = vibmodel.paper_platform(rigid_chain=1)
    p = dataclasses.replace(p, chains=(p.chains[0], dataclasses.replace(p.chains[1], name="rigid"), p.chains[2]))
    m = p.model()
    st = m.static([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    own = vibmodel.mechanics.screws.ETA @ (m.chain_stiffness[1] @ st.delta)
    np.testing.assert_allclose(st.chain_wrenches["rigid"], own, atol=1e-12)


def _vertical_doc(eps):
    chains = []
    for i in range(3):
        a = 2 * np.pi * i / 3
        p0 = [0.2 * np.cos(a), 0.2 * np.sin(a), 0.0]
        p1 = [p0[0], p0[1] + (eps if i == 0 else 0.0), -1.0]
        chains.append({"name": f"c{i}", "joints": [{"type": "spherical", "at": p0}],
                       "bars": [{"from": p0, "to": p1, "material": "s", "section": {"rectangle": [0.01, 0.03]}}]})
    return {"schema": "vibmodel/1", "body": {"mass": 5.0, "inertia": [0.1, 0.1, 0.15]},
            "materials": {"s": {"E": 2e11, "G": 8e10}}, "chains": chains}


@pytest.mark.parametrize("eps", [1e-11, 1e-10, 5e-10])
def test_nearly_vertical_rectangular_bar_matches_frame_fe(eps):
    """DEFECT: a bar tilted by 1e-12..1e-9 from vertical gets the fallback local y (e_Y) in
    ``screws.frame_from_x`` (threshold 1e-9) but e_Z × x in frame_fe (threshold 1e-12): the
    rectangle is turned 90°, eigenpulsations differ by 36 %."""
    doc = _vertical_doc(eps)
    p = config.from_dict(doc).model().modes().eigenpulsations
    np.testing.assert_allclose(p, fe.eigenpulsations(doc), rtol=1e-6)


def test_near_parallel_prismatic_pair_translation_invariant():
    """DEFECT: the rank decision for a chain's joint screws (``chains.span_basis``:
    ``s > 1e-9·max(1, s0)`` on screws whose translations are scaled by 1/ℓ, ℓ = distance of
    the chain from O) depends on where O is: two prismatic joints 3e-8 rad apart are independent
    near O and 'redundant' 100 m away, so translating the platform changes the eigenpulsations
    (3 zero modes appear / disappear)."""
    doc = config.to_dict(vibmodel.paper_platform(0.2))
    for c in doc["chains"]:
        ax = np.array(c["joints"][1]["axis"])
        perp = np.cross(ax, [0.0, 0.0, 1.0])
        b = ax + 3e-8 * perp / np.linalg.norm(perp)
        c["joints"].append({"type": "prismatic", "at": c["joints"][1]["at"], "axis": (b / np.linalg.norm(b)).tolist()})
    far = copy.deepcopy(doc)
    t = np.array([100.0, 0.0, 0.0])
    for c in far["chains"]:
        for j in c["joints"]:
            j["at"] = (np.array(j["at"]) + t).tolist()
        for bar in c["bars"]:
            bar["from"], bar["to"] = (np.array(bar["from"]) + t).tolist(), (np.array(bar["to"]) + t).tolist()
    far["body"]["centre"] = t.tolist()
    a = config.from_dict(doc).model().modes()
    b = config.from_dict(far).model().modes()
    assert a.mechanism_dof == b.mechanism_dof
    np.testing.assert_allclose(a.eigenpulsations, b.eigenpulsations, rtol=1e-6)
