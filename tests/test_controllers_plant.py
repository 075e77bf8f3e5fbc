"""Actuators in the chains: the joint-force formula by three methods, exact massless coordinates."""
import numpy as np
import pytest

from controllers import JointActuator, PointActuator, closed_loop, plant, prismatic_actuators
from controllers.decentralised import DecentralisedParam
from controllers.design import collocated_measurements
from controllers.plant import locked_stiffness
from vibmodel import paper_platform
from vibmodel.errors import InputError
from vibmodel.mechanics.chains import Chain
from vibmodel.mechanics.platform import Platform

CASE_IV = dict(l=0.2, d=(0.03, 0.01, 0.02))


@pytest.fixture(scope="module")
def model():
    return paper_platform(**CASE_IV).model()


@pytest.mark.parametrize("ci", [0, 1])
def test_joint_force_three_methods(model, ci):
    """w for given (Δ, τ): saddle point [[C, U], [Uᵀ, 0]] vs the issue's formula vs locked-joint route."""
    chain = model.platform.chains[ci]
    C, U = chain.compliance(), chain.joint_screws()
    rng = np.random.default_rng(1)
    delta = rng.normal(size=6) * np.array([1e-3] * 3 + [1e-4] * 3)
    tau = 7.5  # N, generalised force on the prismatic coordinate (column 3)
    t = np.zeros(U.shape[1]); t[3] = tau
    # (1) saddle point: Δ = C w + U ξ, Uᵀ w = t
    S = np.block([[C, U], [U.T, np.zeros((4, 4))]])
    sol = np.linalg.solve(S, np.concatenate([delta, t]))
    w1 = sol[:6]
    # (2) issue formula, symmetric form: w = K_chain Δ + K̃ U (Uᵀ K̃ U)⁻¹ τ, K̃ = C⁻¹
    Kt = np.linalg.inv(C)
    w2 = chain.stiffness() @ delta + Kt @ U @ np.linalg.solve(U.T @ Kt @ U, t)
    # (3) plant route: w = K_f (Δ − U_a ξ_a), ξ_a = H⁻¹(U_aᵀ K_f Δ + u), u = −τ
    Kf = locked_stiffness(chain, [3])
    Ua = U[:, [3]]
    xi = np.linalg.solve(Ua.T @ Kf @ Ua, Ua.T @ Kf @ delta - tau)
    w3 = Kf @ (delta - Ua @ xi)
    scale = np.linalg.norm(w1)
    assert np.linalg.norm(w2 - w1) / scale < 1e-8
    assert np.linalg.norm(w3 - w1) / scale < 1e-8
    # the joint equilibrium holds and the actuated coordinate equals the saddle-point ξ
    assert np.allclose(U.T @ w3, t, atol=1e-8 * abs(tau))
    assert xi[0] == pytest.approx(sol[6 + 3], rel=1e-8)


def test_open_loop_is_the_free_platform(model):
    p = plant(model)
    ev = np.linalg.eigvals(np.asarray(p.sys.A))
    om = np.sort(np.abs(ev.imag[ev.imag > 0]))
    assert np.allclose(om, np.sort(model.modes().eigenpulsations), rtol=1e-9)


def test_locked_joints_equal_platform_without_prismatic_joints(model):
    """k_a → ∞ and c_a → ∞ both lock B_i; a platform built without the B_i joints is the truth."""
    plat = model.platform
    chains = tuple(Chain(c.name, c.bars, tuple(j for j in c.joints if j.type != "prismatic")) for c in plat.chains)
    truth = np.sort(Platform(plat.body, chains).model().modes().eigenpulsations)
    for kw in (dict(stiffness=1e14), dict(damping=1e14)):
        p = plant(model, actuators=prismatic_actuators(plat, **kw))
        ev = np.linalg.eigvals(np.asarray(p.sys.A))
        om = np.sort(np.abs(ev.imag[np.abs(ev.imag) > 1e-3]))[::2]
        assert np.allclose(om, truth, rtol=1e-6)


def test_collocation_reciprocity(model):
    """u → ξ (joint motion) is a symmetric transfer matrix (Maxwell–Betti), with D = H⁻¹ > 0."""
    p = plant(model, sensors=("joint",))
    G = p.sys[list(p.measurements), list(p.controls)]
    for w in (5.0, 40.0, 300.0):
        Gw = np.asarray(G(1j * w))
        # undamped: real up to the roundoff of the complex solve (≈ 5e-12 of the largest entry)
        assert np.max(np.abs(Gw.imag)) < 1e-10 * np.abs(Gw).max()
        assert np.allclose(Gw.real, Gw.real.T, rtol=1e-9, atol=1e-12 * np.abs(Gw).max())
    assert np.allclose(np.asarray(G.D), np.linalg.inv(p.actuator_stiffness), rtol=1e-9)


def test_velocity_feedback_equals_joint_dampers(model):
    """Decentralised u = −g ξ̇ (strictly proper form) ≡ passive dampers c_a = g (first-order states)."""
    p = plant(model, sensors=("joint_rate",))
    meas = collocated_measurements(p)
    g = np.array([50.0, 700.0, 3.0])
    par = DecentralisedParam(p, len(meas), 80.0)
    import control
    Ac, Bc, Cc, Dc = par.controller(g)
    K = control.ss(Ac, Bc, Cc, Dc, inputs=meas, outputs=list(p.controls))
    cl = closed_loop(p, K)
    acts = [JointActuator(a.chain, a.joint, 0, 0.0, float(gi)) for a, gi in zip(p.actuators, g, strict=True)]
    passive = plant(model, actuators=acts, sensors=("joint",))
    e1 = np.sort_complex(np.linalg.eigvals(np.asarray(cl.A)))
    e2 = np.sort_complex(np.linalg.eigvals(np.asarray(passive.sys.A)))
    assert np.allclose(e1, e2, rtol=1e-7)
    # same frequency response disturbance → platform motion
    z = list(p.performance)
    for w in (10.0, 64.0, 250.0):
        a = np.asarray(cl[z, list(p.disturbances)](1j * w))
        b = np.asarray(passive.sys[z, list(p.disturbances)](1j * w))
        assert np.allclose(a, b, rtol=1e-7, atol=1e-12 * np.abs(b).max())


def test_point_actuator_generalised_force(model):
    pa = PointActuator("P", (0.1, 0.0, 0.0), (0.0, 0.0, 2.0))
    p = plant(model, actuators=[pa], sensors=("point_rate",))
    Bu = np.asarray(p.sys.B)[6:, -1]
    from vibmodel.mechanics.screws import point_wrench
    expect = np.linalg.solve(model.mass, model.generalized_load(point_wrench(np.array([0, 0, 1.0]), np.array([0.1, 0, 0]))))
    assert np.allclose(Bu, expect, rtol=1e-12)


@pytest.mark.parametrize("act, path", [
    (JointActuator("A1B1C1", "B7"), "actuators.B7.joint"),
    (JointActuator("nope", "B1"), "actuators.chain"),
    (JointActuator(1, "B1", component=2), "actuators.B1.component"),
    (JointActuator(1, "B1", damping=-1.0), "actuators.B1.damping"),
])
def test_bad_actuators(model, act, path):
    with pytest.raises(InputError) as e:
        plant(model, actuators=[act])
    assert e.value.path == path
    assert "B7" in str(e.value) or "nope" in str(e.value) or "2" in str(e.value) or "-1" in str(e.value)


def test_rigid_chain_actuator_rejected():
    m = paper_platform(**CASE_IV, rigid_chain=1).model()
    with pytest.raises(InputError, match="rigid"):
        plant(m, actuators=[JointActuator("A1B1C1", "B1")])
