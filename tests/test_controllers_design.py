"""CasADi designs against closed forms, dense scans and the issue's requirements."""
import itertools

import control
import numpy as np
import pytest

from controllers import Plant, closed_loop, design, min_damping_ratio, placement_controller, plant
from controllers.closedloop import closed_loop_matrices, split
from controllers.decentralised import DecentralisedParam
from controllers.design import collocated_measurements
from vibmodel import paper_platform
from vibmodel.errors import InputError

CASE_IV = dict(l=0.2, d=(0.03, 0.01, 0.02))
# the paper's data (eq. 27 point loads, eq. 29 loads) come from the presets, as the CLI passes them
from vibmodel.presets.paper import eq29_loads, paper_point_loads

F123 = paper_point_loads(0.2)
LOADS = eq29_loads(0.2)


def sdof_plant(m=2.0, k1=1.0e4, k2=4.4e3):
    """Mass m on a spring k1, plus a chain of stiffness k2 in series with a free actuated joint.

    ξ = x + u/k2 (static), the chain passes u to the mass: m ẍ + k1 x = u + d; ẏ₀ = ẋ, H = k2.
    """
    A = np.array([[0.0, 1.0], [-k1 / m, 0.0]])
    B = np.array([[0.0, 0.0], [1 / m, 1 / m]])
    C = np.array([[0.0, 1.0], [1.0, 0.0]])
    sys = control.ss(A, B, C, np.zeros((2, 2)), inputs=["d", "u_a"], outputs=["xi_a_dot", "x"])
    from controllers import JointActuator
    return Plant(sys, ("d",), ("u_a",), ("xi_a_dot",), ("x",), (JointActuator(1, "a", name="a"),),
                 np.array([[k2]]), None)


def test_preumont_closed_form_single_mode():
    """u = −g ξ̇ on a joint in series with k2: root locus 1 + (k2/g)(s²+ω²)/(s(s²+Ω²)) = 0 with
    ω² = k1/m (free joint), Ω² = (k1+k2)/m (locked). Preumont, *Vibration Control of Active
    Structures* (IFF, §7.x): ζ_max = (Ω − ω)/(2ω) at k2/g = Ω√(Ω/ω)."""
    m, k1, k2 = 2.0, 1.0e4, 4.4e3
    w, W = np.sqrt(k1 / m), np.sqrt((k1 + k2) / m)
    d = design(sdof_plant(m, k1, k2), "decentralised", "min-damping")
    assert d.min_damping_ratio == pytest.approx((W - w) / (2 * w), rel=1e-5)
    assert d.gains["g"][0] == pytest.approx(k2 / (W * np.sqrt(W / w)), rel=1e-3)


@pytest.fixture(scope="module")
def p4():
    return plant(paper_platform(**CASE_IV).model(), sensors=("joint_rate",), disturbances=F123, damping=0.005)


@pytest.fixture(scope="module")
def dec(p4):
    return design(p4, "decentralised", "min-damping")


def test_decentralised_beats_dense_scan(p4, dec):
    meas = collocated_measurements(p4)
    P = split(p4, meas)
    par = DecentralisedParam(p4, len(meas), 80.0)
    grid = np.logspace(-1.5, 3.5, 19)
    best = 0.0
    for gs in itertools.product(grid, repeat=3):
        best = max(best, min_damping_ratio(closed_loop_matrices(P, *par.controller(np.array(gs)))[0]))
    assert dec.min_damping_ratio >= best
    assert dec.status.startswith("Solve_Succeeded") or dec.status.startswith("Solved_To_Acceptable")


def test_reproducible(p4, dec):
    d2 = design(p4, "decentralised", "min-damping")
    assert d2.gains == dec.gains and d2.min_damping_ratio == dec.min_damping_ratio


def test_decentralised_limit_is_structural(p4, dec):
    """Decentralised joint velocity feedback ≡ passive joint dampers: its damping is bounded by the
    free→locked frequency shift; the mode near 256 1/s hardly moves when the B_i are locked."""
    from controllers import prismatic_actuators
    lock = plant(p4.model, actuators=prismatic_actuators(p4.model.platform, stiffness=1e14))
    ev = np.linalg.eigvals(np.asarray(lock.sys.A))
    locked = np.sort(np.abs(ev.imag[ev.imag > 0]))
    free = np.sort(p4.model.modes().eigenpulsations)
    assert np.min(np.abs(locked - free[4]) / free[4]) < 1e-3      # a locked mode ≈ the free one
    assert dec.min_damping_ratio < 0.05


def test_robust_over_shell_mass(p4):
    ps = [plant(paper_platform(**CASE_IV, m=mm).model(), sensors=("joint_rate",), disturbances=F123, damping=0.005)
          for mm in (5.0, 20.0)]
    d = design(p4, "decentralised", "min-damping", robust=ps)
    for p in [p4] + ps:
        A = np.asarray(closed_loop(p, d.controller).A)
        assert np.max(np.linalg.eigvals(A).real) < 0
        assert min_damping_ratio(A) >= d.min_damping_ratio - 1e-12


def test_force_limit_respected_and_checked_by_simulation(p4):
    d0 = design(p4, "decentralised", "min-damping", loads=LOADS)
    lim = 0.5 * max(d0.peak_force)
    d = design(p4, "decentralised", "min-damping", max_force=lim, loads=LOADS)
    assert max(d.peak_force) <= lim * (1 + 1e-6)
    # steady-state peak from a long simulation stays below the harmonic-amplitude bound
    t = np.arange(0, 6.0, 2e-4)
    from controllers.verify import load_signal
    U = load_signal(LOADS, p4.disturbances, t)
    cl = closed_loop(p4, d.controller)
    y = control.forced_response(cl, t, U).outputs
    f = y[len(p4.performance):len(p4.performance) + 3, t > 4.0]
    assert np.all(np.max(np.abs(f), axis=1) <= np.array(d.peak_force) * (1 + 1e-3))


def test_infeasible_force_limit_clear_message(p4):
    with pytest.raises(InputError) as e:
        design(p4, "decentralised", "h2", min_damping=0.01, max_force=1e-6, loads=LOADS)
    assert e.value.path == "max_force" and "N" in str(e.value) and "EXIT" not in str(e.value)


def test_bad_structure():
    with pytest.raises(InputError, match="structure"):
        design(sdof_plant(), "fancy")
    with pytest.raises(InputError, match="objective"):
        design(sdof_plant(), "decentralised", "fastest")


def test_full_order_placement_damps_every_mode(p4):
    """Case (iv), actuators in the three B_i only: a full-order observer-based controller reaches
    ≥ 10 % damping on every closed-loop mode (every mode has a non-zero modal input from the actuators). Its peak
    reductions are NOT ≥ 20 dB everywhere (see docs/controllers.md) — only the damping is asserted."""
    from controllers.verify import modal_participation
    assert all(r["relative"] > 1e-3 for r in modal_participation(p4))  # every mode reachable
    meas = collocated_measurements(p4)
    P = split(p4, meas)
    Ac, Bc, Cc = placement_controller(P, 0.15)
    K = control.ss(Ac, Bc, Cc, np.zeros((3, 3)), inputs=meas, outputs=list(p4.controls))
    wn, zeta, _ = control.damp(closed_loop(p4, K), doprint=False)
    assert np.min(zeta) >= 0.10
