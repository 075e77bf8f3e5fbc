"""Pins of the pre-refactor outputs: the layered package computes what the code computed before.

These are NOT comparisons with the paper (tests/test_paper_published.py and tests/test_fe_crosscheck.py
compare with the published table and with an independent frame FE model). They pin, to 1e-12 relative,
headline numbers recorded from commit 468e1cf (before issue 12 moved modules between layers) in
``tests/data/pre_refactor_pins.json``: the eigenpulsations of the four paper cases in both readings and
both situations, the gap to the frame FE model, a batched diameter sweep, a Figure 8 study, a static
displacement and two state-space norms. A refactor that changes any of them changed the physics.
The active-damping figures (ζ_min) are pinned by the controller tests.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from reference import frame_fe as fe

import vibmodel
from vibmodel.presets.paper import PAPER_CASES, paper_figure

PINS = json.loads((Path(__file__).parent / "data" / "pre_refactor_pins.json").read_text())
RTOL = 1e-12


def close(got, pinned, rtol=RTOL):
    got, pinned = np.asarray(got, dtype=float), np.asarray(pinned, dtype=float)
    assert got.shape == pinned.shape
    assert np.all(np.abs(got - pinned) <= rtol * np.maximum(np.abs(pinned), 1e-300)), (got, pinned)


@pytest.mark.parametrize("reading", ["published", "consistent"])
@pytest.mark.parametrize("case", list(PAPER_CASES))
@pytest.mark.parametrize("situation,rigid", [("a", None), ("b", 1)])
def test_paper_eigenpulsations_unchanged(case, reading, situation, rigid):
    spec = PAPER_CASES[case]
    p = vibmodel.paper_platform(spec["l"], spec["d"], rigid_chain=rigid, reading=reading).model().modes()
    close(p.eigenpulsations, PINS[f"modes/{reading}/{case}/{situation}"])


@pytest.mark.parametrize("case", ["i", "iv"])
@pytest.mark.parametrize("rigid", [None, 1])
def test_frame_fe_agreement_unchanged(case, rigid):
    spec = PAPER_CASES[case]
    ref = fe.eigenpulsations(fe.paper_doc(spec["l"], spec["d"], rigid_chain=rigid))
    got = vibmodel.paper_platform(spec["l"], spec["d"], rigid_chain=rigid).model().modes().eigenpulsations
    gap = float(np.max(np.abs(got - ref) / np.abs(ref)))
    # the gap itself is ~1e-13; pin it to within 1e-14 absolute (it is a difference of near-equal numbers)
    assert abs(gap - PINS[f"fe/{case}/{rigid}"]) < 1e-14


def test_sweep_and_figure_unchanged():
    sw = vibmodel.sweep(vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02)), "chains[1].bars[*].section.circle",
                        np.geomspace(0.001, 0.05, 5))
    close(sw.eigenpulsations, PINS["sweep/d2"])
    fig = paper_figure(8, points=3)
    got = {f"{k[0]}|{k[1]}": v.eigenpulsations for k, v in fig.sweeps.items()}
    assert sorted(got) == sorted(PINS["figure8"])
    for key, value in got.items():
        close(value, PINS["figure8"][key])


def test_static_and_state_space_unchanged():
    model = vibmodel.paper_platform().model()
    close(model.static([1, 2, 3, 0.1, 0.2, 0.3]).delta, PINS["static/i"])
    ss = vibmodel.statespace(model, inputs="wrench", damping=0.01)
    close(np.abs(ss.A).sum(), PINS["ss/A_sum"])
    close(np.abs(ss.B).sum(), PINS["ss/B_sum"])
