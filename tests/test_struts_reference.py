"""Real struts (issue 25) against the independent frame-FE reference (tests/reference/strut_fe.py).

Written against the public contract before the implementation: ``vibmodel.loads(text).model().modes()``
(``eigenpulsations`` descending, ``kinds`` per mode: ``"platform"``, ``"strut <chain>"``, ``"zero"``) and
``vibmodel.transmissibility(model, omega)`` (complex ``(len(omega), 6, 6)``, platform absolute motion
screw about O per unit base motion screw about O). Six platforms cover every joint type (spherical,
universal, revolute, prismatic, cylindrical, planar, flexure, clamped), springs and dampers in every
shape (one number, one per freedom, a rigid chain sprung on some or all six freedoms), steel and
aluminium struts, an off-centre body and a hexapod whose legs spin freely (six genuine zero modes).

Pass marks (the issue's "Must show"): every mode below the cut (5 × the highest platform mode, read
as 0.98 × 5 × the smaller of the reference's massless-bar highest and the implementation's highest
``"platform"`` mode) within 1e-6 relative; ``T(ω)`` within 1e-6 (relative Frobenius) at pulsations
≥ 2 % from every eigenpulsation; ``T(0) = I``; joints locked by a stiffness 10⁶ × the chain's own
converge to the clamped joint, with an error ∝ 1/k. The reference's own accuracy (estimated ≤ 1e-7,
checked in test_strut_reference_selfcheck.py against closed forms) is asserted before it is used.
"""
from __future__ import annotations

import functools
import math
import os
import re
import sys
import tomllib

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import strut_geometries as geo  # noqa: E402
from reference import strut_fe as sf  # noqa: E402
from reference import strut_spec as ss  # noqa: E402

import vibmodel  # noqa: E402

MODE_RTOL = 1e-6
T_RTOL = 1e-6
AWAY = 0.02            # T is compared this far (relative) from every eigenpulsation
REF_TOL = 1e-7         # the reference must be at least this accurate (its own estimate)


@functools.cache
def paper_dumped() -> str:
    return vibmodel.dumps(vibmodel.paper_platform(0.2))


CASES = {
    "paper steel, sprung": lambda: geo.paper_text(paper_dumped()),
    "paper, rigid chain sprung": lambda: geo.paper_text(paper_dumped(), rigid_first=True),
    "UPS flexure hexapod": geo.ups_flexure_hexapod,
    "SPS hexapod": geo.sps_hexapod,
    "revolute cylindrical planar": geo.mixed_joints,
    "off-centre body": geo.off_centre,
}


@functools.cache
def text(name: str) -> str:
    return CASES[name]()


@functools.cache
def reference(name: str) -> sf.Reference:
    return sf.Reference(ss.spec_from_toml(text(name)))


@functools.cache
def implementation(name: str):
    model = vibmodel.loads(text(name)).model()
    return model, model.modes()


def ascending(modes) -> tuple[np.ndarray, np.ndarray]:
    """The implementation's eigenpulsations ascending, and their kinds in the same order."""
    w = np.asarray(modes.eigenpulsations, float)
    order = np.argsort(w, kind="stable")
    return w[order], np.asarray(modes.kinds, dtype=object)[order]


def cut_of(name: str) -> float:
    ref = reference(name)
    _, modes = implementation(name)
    w, kinds = ascending(modes)
    top = float(np.max(ref.massless_omega))
    platform = w[kinds == "platform"]
    if len(platform):
        top = min(top, float(np.max(platform)))
    return 0.98 * 5.0 * top


def compared_modes(name: str) -> tuple[np.ndarray, np.ndarray]:
    """(reference, implementation) nonzero eigenpulsations below the cut, ascending."""
    res = reference(name).modes()
    cut = cut_of(name)
    ref = res.omega[res.n_zero:]
    ref = ref[ref <= cut]
    w, kinds = ascending(implementation(name)[1])
    mine = w[kinds != "zero"]
    assert len(mine) >= len(ref), f"{name}: {len(mine)} modes, the reference has {len(ref)} below {cut:.6g} 1/s"
    return ref, mine[: len(ref)]


@pytest.mark.parametrize("name", list(CASES))
def test_reference_is_converged(name):
    res = reference(name).modes()
    assert np.max(res.error, initial=0.0) <= REF_TOL
    # linear axial/torsion elements converge as h², Hermite bending as h⁴ (orders of the three finest
    # meshes; nan where a difference is at round-off)
    finite = res.orders[np.isfinite(res.orders) & (res.error > 1e-11)]
    assert np.all(finite > 1.7)


@pytest.mark.parametrize("name", list(CASES))
def test_modes_below_the_cut_match_the_reference(name):
    ref, mine = compared_modes(name)
    assert len(ref) >= 6
    rel = np.abs(mine - ref) / ref
    assert np.max(rel) <= MODE_RTOL, f"worst mode {np.argmax(rel)}: {mine[np.argmax(rel)]!r} vs {ref[np.argmax(rel)]!r}"


@pytest.mark.parametrize("name", list(CASES))
def test_mode_kinds(name):
    """As many ``"platform"`` modes as the platform has degrees of freedom (the massless model's count),
    the reference's genuine zero modes labelled ``"zero"`` (never ``"platform"``), strut modes named
    after their chain."""
    _, modes = implementation(name)
    w, kinds = ascending(modes)
    res = reference(name).modes()
    assert np.sum(kinds == "platform") == len(reference(name).massless_omega)
    assert np.sum(kinds == "zero") == res.n_zero
    assert np.all(np.abs(w[kinds == "zero"]) <= 1e-6 * res.cut)
    chains = {c["name"] for c in _chains(text(name))}
    others = {k for k in kinds if k not in ("platform", "zero")}
    assert others <= {f"strut {c}" for c in chains}


def _chains(t: str) -> list:
    return tomllib.loads(t)["chains"]


def pulsations_away(name: str, count: int = 6) -> np.ndarray:
    """Pulsations between the reference's distinct eigenpulsations (geometric means of neighbours at
    least 6 % apart, and 0.4 × the lowest), below the cut / 1.5, ≥ 2 % from every eigenpulsation of
    the reference and of the implementation."""
    res = reference(name).modes()
    w = np.unique(np.round(res.omega[res.n_zero:], 6))
    cand = [0.4 * w[0]] + [math.sqrt(a * b) for a, b in zip(w[:-1], w[1:], strict=True) if b > 1.06 * a]
    cand = np.array([c for c in cand if c < res.cut / 1.5])
    mine = np.abs(np.asarray(implementation(name)[1].eigenpulsations, float))
    poles = np.concatenate([res.omega[res.n_zero:], mine[mine > 0]])
    ok = [c for c in cand if np.min(np.abs(poles - c) / c) >= AWAY]
    pick = np.unique(np.linspace(0, len(ok) - 1, min(count, len(ok))).round().astype(int))
    return np.array(ok)[pick]


@pytest.mark.parametrize("name", list(CASES))
def test_transmissibility_matches_the_reference(name):
    omega = pulsations_away(name)
    assert len(omega) >= 3
    T_ref, err = reference(name).transmissibility(omega)
    assert np.max(err) <= 1e-8, "the reference T is not converged"
    T = np.asarray(vibmodel.transmissibility(implementation(name)[0], omega))
    assert T.shape == (len(omega), 6, 6)
    rel = np.linalg.norm(T - T_ref, axis=(1, 2)) / np.linalg.norm(T_ref, axis=(1, 2))
    assert np.max(rel) <= T_RTOL, f"at {omega[np.argmax(rel)]!r} 1/s: {np.max(rel):.3g}"


@pytest.mark.parametrize("name", list(CASES))
def test_transmissibility_at_zero_is_identity(name):
    T = np.asarray(vibmodel.transmissibility(implementation(name)[0], [0.0]))
    assert T.shape == (1, 6, 6)
    assert np.abs(T[0] - np.eye(6)).max() <= 1e-9


# ----------------------------------------------------------------------------- locked joints
E_STEEL, D, L = 2.1e11, 0.01, 0.2          # the paper's bars: steel, d = 0.01 m, |AB| = 2l, |BC| = l


def locked_paper(factor: float | None) -> str:
    """The sprung paper platform with its spherical joints A and prismatic joints B stiffened to
    ``factor`` × the chain's own stiffness (A: E I/|AB|, B: E A/|BC|); ``None``: both removed (welded)."""
    t = text("paper steel, sprung")
    k_rot = E_STEEL * math.pi * D**4 / 64 / (2 * L)
    k_ax = E_STEEL * math.pi * D**2 / 4 / L
    if factor is None:
        t = re.sub(r'  \{ type = "(spherical|prismatic)", [^\n]*\n', "", t)
        return t
    t = re.sub(r'(name = "A\d"), stiffness = [^}]*\}', rf'\1, stiffness = {factor * k_rot!r} }}', t)
    return re.sub(r'(name = "B\d"), stiffness = [^,]*, damping', rf'\1, stiffness = {factor * k_ax!r}, damping', t)


@functools.cache
def locked_modes(factor: float | None) -> np.ndarray:
    w, kinds = ascending(vibmodel.loads(locked_paper(factor)).model().modes())
    return w[kinds != "zero"]


def test_locked_joints_converge_to_the_clamped_chain():
    """Measured on the reference (8 elements per bar): at 10⁶ × the chain's stiffness the modes lie
    4e-7 … 2e-6 from the welded chain's, and 10× closer at 10⁴ than at 10³ (ratios 9.95 … 9.99)."""
    stiff = sf.Reference(ss.spec_from_toml(locked_paper(1e6))).modes()
    assert np.max(stiff.error) <= REF_TOL
    ref = stiff.omega[stiff.n_zero:]
    mine = locked_modes(1e6)[: len(ref)]
    assert np.max(np.abs(mine - ref) / ref) <= MODE_RTOL          # a stiff joint, modelled as accurately
    welded = sf.Reference(ss.spec_from_toml(locked_paper(None))).modes()
    assert np.max(np.abs(mine - welded.omega[: len(ref)]) / ref) <= 5e-6
    # the error of a finite stiffness is ∝ 1/k (on one discretisation: the implementation against itself)
    base = locked_modes(None)[: len(ref)]
    e3 = np.abs(locked_modes(1e3)[: len(ref)] - base) / base
    e4 = np.abs(locked_modes(1e4)[: len(ref)] - base) / base
    big = e3 > 1e-9
    assert np.any(big)
    assert np.allclose(e3[big] / e4[big], 10.0, rtol=0.05)
