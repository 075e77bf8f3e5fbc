"""Real struts (bar mass, joint springs and dampers, flexures, base motion) against independent truth:
closed-form bar frequencies, the series-stiffness law of two-force legs, locked-joint and rigid-bar
limits, T(0) = I, T = (K − ω²M)⁻¹K for massless bars, and direct complex solves."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import vibmodel
from vibmodel.errors import InputError
from vibmodel.analysis.transfer import frf, transmissibility
from vibmodel.mechanics.bars import Bar, Material, Section
from vibmodel.mechanics.body import Body
from vibmodel.mechanics.chains import Chain
from vibmodel.mechanics.joints import Joint
from vibmodel.mechanics.platform import Platform
from vibmodel.mechanics.struts import joint_slots, needs_strut_model
from vibmodel.presets.hexapod import hexapod_platform, hexapod_points
from vibmodel.system.damping import damping_matrix
from vibmodel.system.state_space import base_inertia

E, G, RHO = 2.1e11, 8e10, 7850.0
FLEX = (236.0, 33.0, 33.0, 1.2e8, 1e7, 1e7)


def cantilever(L: float = 0.8, d: float = 0.02, direction=(0.3, 0.2, -0.93)) -> Platform:
    """One steel bar clamped at the base, joined to a light platform by a flexure without stiffness:
    the platform is free (six zero modes) and the bar is a fixed–free beam."""
    n = np.asarray(direction) / np.linalg.norm(direction)
    bar = Bar((0.0, 0.0, 0.0), tuple(L * n), Material(E, G, "steel", RHO), Section.circle(d))
    chain = Chain("c", (bar,), (Joint("flexure", (0.0, 0.0, 0.0)),))
    return Platform(Body.from_principal(1.0, (0.01, 0.01, 0.01)), (chain,))


def nearest_rel(p: np.ndarray, target: float) -> float:
    return float(np.min(np.abs(p - target)) / target)


@pytest.mark.parametrize("k", [1, 2, 3])
def test_fixed_free_bar_closed_forms(k):
    L, d = 0.8, 0.02
    p = np.sort(cantilever(L, d).model(strut_order=16).modes().eigenpulsations)
    A, I = np.pi * d**2 / 4, np.pi * d**4 / 64
    axial = (2 * k - 1) * np.pi / (2 * L) * np.sqrt(E / RHO)
    torsion = (2 * k - 1) * np.pi / (2 * L) * np.sqrt(G / RHO)         # circle: Ix = Iy + Iz
    beta = [1.8751040687119611, 4.6940911329741746, 7.8547574382376126][k - 1]
    bending = beta**2 / L**2 * np.sqrt(E * I / (RHO * A))
    assert nearest_rel(p, axial) < 1e-9
    assert nearest_rel(p, torsion) < 1e-9
    assert nearest_rel(p, bending) < 1e-8


def test_free_platform_gives_six_zero_modes_labelled_zero():
    md = cantilever().model(strut_order=8).modes()
    assert md.mechanism_dof == 6
    zero = [i for i, kind in enumerate(md.kinds) if kind == "zero"]
    assert len(zero) == 6 and np.all(md.eigenpulsations[zero] == 0.0)
    assert {kind for i, kind in enumerate(md.kinds) if i not in zero} == {"strut c"}


def two_force_stiffness(platform: Platform, k_series: list[float]) -> np.ndarray:
    """Σ k_s j jᵀ with j = [P × n; n] the leg's line (θ first): the J-matrix model of a hexapod of
    two-force legs, written independently of the screw-chain code."""
    K = np.zeros((6, 6))
    for ch, k in zip(platform.chains, k_series, strict=True):
        P, B = np.asarray(ch.bars[0].start), np.asarray(ch.bars[-1].end)
        n = (B - P) / np.linalg.norm(B - P)
        j = np.concatenate([np.cross(P, n), n])
        K += k * np.outer(j, j)
    return K


def bar_axial(b: Bar) -> float:
    return b.material.E * b.section.A / b.length


@pytest.mark.parametrize("legs", ["UPS", "SPS"])
@pytest.mark.parametrize("k_a", [3e6, 2e7, 4e8])
def test_series_stiffness_law(legs, k_a):
    hx = hexapod_platform(legs=legs, actuator_stiffness=k_a)
    model = hx.model()
    ks = []
    for ch in hx.chains:
        k_bars = 1.0 / sum(1.0 / bar_axial(b) for b in ch.bars)
        ks.append(1.0 / (1.0 / k_bars + 1.0 / k_a))
    K_ref = two_force_stiffness(hx, ks)
    assert model.coordinates[:6] == vibmodel.mechanics.platform.DELTA_LABELS
    assert np.linalg.norm(model.stiffness - K_ref) <= 1e-9 * np.linalg.norm(K_ref)


def test_locked_joint_limit_converges_like_one_over_k():
    locked = np.sort(hexapod_platform().model().modes().eigenpulsations)
    k_bars = 1.0 / sum(1.0 / bar_axial(b) for b in hexapod_platform().chains[0].bars)
    errors = []
    for s in (1e3, 1e4, 1e5):
        p = np.sort(hexapod_platform(actuator_stiffness=s * k_bars).model().modes().eigenpulsations)
        errors.append(np.max(np.abs(p - locked) / locked))
    assert errors[-1] < 1e-5
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 8) & (ratios < 12))          # error ∝ 1/k


def test_rigid_chain_with_a_flexure_is_an_elastic_chain():
    """A rigid bar with a flexure at its base: the chain's stiffness is U⁻ᵀ S U⁻¹ (U the flexure's six
    screws at O, S its 6×6 spring matrix), so the modes are those of (U⁻ᵀ S U⁻¹, ηM)."""
    S = np.diag(FLEX)
    rng = np.random.default_rng(3)
    S = S + 0.1 * np.sqrt(np.outer(FLEX, FLEX)) * (lambda X: X @ X.T)(rng.normal(size=(6, 6))) / 6
    flex = Joint("flexure", (0.1, 0.0, -0.4), ((0.2, 0.1, -1.0),), stiffness=tuple(map(tuple, S)))
    bar = Bar((0.1, 0.0, 0.0), (0.1, 0.0, -0.4), rigid=True)
    body = Body.from_principal(3.0, (0.02, 0.03, 0.04))
    model = Platform(body, (Chain("r", (bar,), (flex,), rigid=True),)).model()
    U = flex.screws()
    K_ref = np.linalg.solve(U.T, np.linalg.solve(U.T, S.T).T)          # U⁻ᵀ S U⁻¹
    p_ref = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(body.mass_matrix(), K_ref)).real))
    p = np.sort(np.asarray(model.modes().eigenpulsations))
    assert np.max(np.abs(p - p_ref) / p_ref) < 1e-9


def test_rigid_chain_with_sprung_joints_is_the_limit_of_stiff_bars():
    def platform(rigid: bool, scale: float = 1.0) -> Platform:
        base = vibmodel.paper_platform(0.2)
        ch = base.chains[0]
        joints = (dataclasses.replace(ch.joints[0], stiffness=(50.0,)), dataclasses.replace(ch.joints[1], stiffness=(4e4,)))
        mat = Material(E * scale, G * scale, "stiff")
        bars = tuple(dataclasses.replace(b, material=mat) for b in ch.bars)
        return dataclasses.replace(base, chains=(dataclasses.replace(ch, joints=joints, bars=bars, rigid=rigid),
                                                 *base.chains[1:]))
    rigid = platform(True).model()
    assert rigid.dof == 4 and rigid.coordinates[0].startswith("A1B1C1_")
    p_rigid = np.sort(rigid.modes().eigenpulsations)
    errors = []
    for scale in (1e3, 1e4, 1e5):            # bars 10⁵ times stiffer than steel: 2e11 times the springs
        p = np.sort(platform(False, scale).model().modes().eigenpulsations)[:4]
        errors.append(np.max(np.abs(p - p_rigid) / p_rigid))
    assert errors[-1] < 5e-4
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 8) & (ratios < 12))          # error ∝ 1/s: the rigid chain is the limit


def test_transmissibility_massless_is_the_closed_form_and_starts_at_identity():
    model = hexapod_platform(flexure=FLEX).model()
    w = np.array([0.0, 37.0, 400.0, 2500.0, 7000.0])
    T = transmissibility(model, w)
    assert np.array_equal(T[0], np.eye(6))
    M, K = model.mass, model.stiffness
    for wi, Ti in zip(w, T, strict=True):
        ref = np.linalg.solve(K - wi**2 * M, K)
        assert np.linalg.norm(Ti - ref) <= 1e-10 * np.linalg.norm(ref)


@pytest.mark.parametrize("kw", [dict(density=RHO, flexure=FLEX), dict(density=RHO, actuator_stiffness=2e7, actuator_damping=300.0)])
def test_transmissibility_with_mass_equals_direct_solve(kw):
    model = hexapod_platform(**kw).model(strut_order=4)
    w = np.array([0.0, 61.0, 450.0])
    T = transmissibility(model, w, damping=0.01)
    assert np.allclose(T[0], np.eye(6), atol=1e-12)
    C = damping_matrix(model, 0.01)
    for wi, Ti in zip(w[1:], T[1:], strict=True):
        H = np.linalg.solve(model.stiffness - wi**2 * model.mass + 1j * wi * C, base_inertia(model))
        ref = np.eye(6) + wi**2 * model.U @ H
        assert np.linalg.norm(Ti - ref) <= 1e-7 * np.linalg.norm(ref)


def test_base_statespace_frequency_response_equals_transmissibility():
    model = hexapod_platform(flexure=FLEX, actuator_stiffness=5e7).model()
    sys = vibmodel.statespace(model, inputs=["wrench", "base"], outputs=("displacement",), damping=0.02)
    assert sys.input_labels[6:] == [f"base_{s}_ddot" for s in model.coordinates[:6]]
    rows = [sys.output_labels.index(f"abs_{s}_ddot") for s in model.coordinates[:6]]
    w = np.array([80.0, 900.0])
    T = transmissibility(model, w, damping=0.02)
    H, outs, ins = frf(model, w, inputs=["wrench", "base"], outputs=("displacement",), damping=0.02)
    for k, wi in enumerate(w):
        Hss = sys(1j * wi)[rows][:, 6:]              # acceleration per acceleration = motion per motion
        assert np.linalg.norm(Hss - T[k]) <= 1e-9 * np.linalg.norm(T[k])
        assert np.linalg.norm(H[k][rows][:, 6:] - T[k]) <= 1e-12 * np.linalg.norm(T[k])


def test_sps_legs_with_mass_spin_as_genuine_zero_modes():
    md = hexapod_platform(legs="SPS", density=RHO).model(strut_order=3).modes()
    assert md.mechanism_dof == 0
    assert md.kinds.count("zero") == 6                          # one spin per leg
    assert sum(k == "platform" for k in md.kinds) == 6
    assert np.all(md.eigenpulsations[np.array(md.kinds) != "zero"] > 0)


def test_paper_idealisation_keeps_the_paper_path():
    hx = hexapod_platform()
    assert not needs_strut_model(hx.chains)
    explicit = dataclasses.replace(hx, chains=tuple(dataclasses.replace(
        c, bars=tuple(dataclasses.replace(b, material=dataclasses.replace(b.material, density=0.0)) for b in c.bars))
        for c in hx.chains))
    a, b = hx.model(), explicit.model()
    assert a.struts is None and b.struts is None
    for name in ("mass", "stiffness", "U", "eta_K", "ref_factor"):
        assert np.array_equal(getattr(a, name), getattr(b, name))


def test_joint_slots_take_the_nearest_boundary():
    ch = hexapod_platform(actuator_stiffness=1e7).chains[0]
    assert joint_slots(ch) == [0, 1, 2]


def test_strut_modes_converge_with_the_order():
    """The automatic order against a much finer one: every mode below five times the highest platform
    mode within 1e-6."""
    hx = hexapod_platform(density=RHO, flexure=FLEX)
    auto = hx.model().modes()
    fine = hx.model(strut_order=24).modes()
    platform_max = max(p for p, k in zip(auto.eigenpulsations, auto.kinds, strict=True) if k == "platform")
    a = np.sort(auto.eigenpulsations[auto.eigenpulsations < 5 * platform_max])
    f = np.sort(fine.eigenpulsations)[: a.size]
    assert np.max(np.abs(a - f) / f) < 1e-6


def test_hexapod_points_are_shared_by_the_presets():
    legs = hexapod_points(0.5, 0.3, 0.6, np.radians(15), np.radians(15))
    chains = hexapod_platform(density=RHO).chains
    for (P, B), ch in zip(legs, chains, strict=True):
        assert np.allclose(ch.bars[0].start, P) and np.allclose(ch.bars[-1].end, B)


def test_joint_dashpot_on_massless_bars_is_refused_naming_the_joint():
    """A dashpot in series with massless bars has no mass to follow it (a first-order element): refused,
    never silently dropped."""
    p = vibmodel.hexapod_platform(flexure=(1.2e8, 1.2e8, 1.2e8, 33.0, 33.0, 236.0), actuator_stiffness=2e6,
                                  actuator_damping=50.0)
    with pytest.raises(InputError, match=r"^chains\[0\]\.joints\[1\]\.damping: .*without mass"):
        p.model()


def test_joint_dashpot_of_a_rigid_chain_acts_on_its_joint_coordinates():
    """One rigid chain's joint coordinates are the model's coordinates: its dashpots enter the damping
    matrix as given, on those coordinates."""
    from dataclasses import replace as _replace
    p = vibmodel.paper_platform(0.2, rigid_chain=1)          # chain 1 of the paper: chains[0]
    ch = p.chains[0]
    assert ch.rigid
    joints = (_replace(ch.joints[0], damping=(0.5, 0.7, 0.9)),) + ch.joints[1:]
    p = _replace(p, chains=(_replace(ch, joints=joints),) + p.chains[1:])
    m = p.model()
    labels = list(m.coordinates)
    names = [lab for lab in labels if "theta" in lab][:3]
    idx = [labels.index(n) for n in names]
    D = m.struts.damping
    assert np.allclose(np.diag(D)[idx], [0.5, 0.7, 0.9], rtol=1e-12)
    assert np.count_nonzero(np.abs(D) > 1e-12 * np.abs(D).max()) == 3


def test_condensation_keeps_a_soft_actuator_behind_stiff_bars_exact():
    """A soft prismatic spring (30 N/m) in series with stiff steel bars and stiff spherical springs (1e6
    N·m/rad): the condensed stiffness in every mode direction equals the Schur complement
    ``Kbb − Kbz Kzz⁻¹ Kzb`` of the strain factor computed in 40-digit arithmetic (mpmath), to 2e-13 — the
    condensation subtracts no large stiffness from another (a pseudo-inverse of ``Kzz`` was 4.4e-12 off,
    9.2e-10 on the flexure hexapod)."""
    from dataclasses import replace as _replace

    import mpmath
    import scipy.linalg as sla

    from vibmodel.mechanics.struts import compact, strut_structure

    p = vibmodel.paper_platform(0.2)
    chains = tuple(_replace(ch, joints=tuple(_replace(j, stiffness=(1e6,) if j.type == "spherical" else (30.0,))
                                             for j in ch.joints)) for ch in p.chains)
    p = _replace(p, chains=chains)
    model = p.model()
    st = strut_structure(p, massless=True)
    cols_b, cols_z = [], []
    for term in st.terms:
        if term.kind == "K":
            cols, A = compact(term)
            cols_b.append((A @ st.kept[cols]).T @ term.factor)
            cols_z.append((A @ st.free[cols]).T @ term.factor)
    with mpmath.workdps(40):
        Gb, Gz = mpmath.matrix(np.hstack(cols_b).tolist()), mpmath.matrix(np.hstack(cols_z).tolist())
        Kzz, Kzb = Gz * Gz.T, Gz * Gb.T
        X = mpmath.matrix(Kzz.rows, Kzb.cols)
        for j in range(Kzb.cols):
            c = mpmath.lu_solve(Kzz, Kzb[:, j])
            for i in range(Kzz.rows):
                X[i, j] = c[i]
        Kref = np.array((Gb * Gb.T - Kzb.T * X).tolist(), dtype=float)
    lam, V = sla.eigh(Kref, model.mass)
    err = np.abs(np.einsum("ij,ij->j", V, model.stiffness @ V) - lam) / lam
    assert np.max(err) < 2e-13, np.max(err)
