"""Co-simulation steps equal a 40-digit mpmath solution of the FMU's own matrices (issue 9).

Random step sequences log-uniform over 1e-6 … 10 s and random inputs; per output channel the
largest error is ≤ 1e-11 of the channel's peak, FMI 2 and FMI 3.  Models: the paper's platform
(cases i and iv), a hexapod, a stiff platform (one chain with E, G × 1e6), a controller-like random
stable system, a defective system (Jordan blocks, dense-block path) and an undamped oscillator
stepped with h up to 1e8 s.
"""
from __future__ import annotations

import control
import numpy as np
import pytest
from _fmu_helpers import mechanical_system
from _mpref import channel_errors, random_steps, reference_run, run_fmu

import fmu

TOL = 1e-11


def _statespace(model, **kw):
    try:
        from vibmodel.system import statespace  # after the architecture move
    except ImportError:
        from vibmodel.statespace import statespace
    return statespace(model, **kw)


def paper_sys(case: int) -> control.StateSpace:
    try:
        from vibmodel.presets.paper import paper_case
    except ImportError:
        from vibmodel.loads import paper_case
    return _statespace(paper_case(case).platform().model())


def hexapod_sys() -> control.StateSpace:
    from vibmodel.presets.hexapod import hexapod_platform
    return _statespace(hexapod_platform().model(), damping=0.02)


def stiff_sys() -> control.StateSpace:
    from vibmodel.presets.paper import paper_platform
    plat = paper_platform(E=(2.1e17, 2.1e11, 2.1e11), G=(8e16, 8e10, 8e10))
    return _statespace(plat.model())


def controller_like_sys(seed: int = 5) -> control.StateSpace:
    """Random stable 10-state, 3-in 3-out system with poles from 0.1 to 1e3 rad/s, in a random basis."""
    rng = np.random.default_rng(seed)
    blocks = []
    for w in (0.1, 3.0, 40.0, 1e3):
        z = rng.uniform(0.05, 0.7)
        blocks.append(np.array([[-z * w, w * np.sqrt(1 - z * z)], [-w * np.sqrt(1 - z * z), -z * w]]))
    blocks += [np.array([[-5.0]]), np.array([[-200.0]])]
    from scipy.linalg import block_diag
    T = block_diag(*blocks)
    Q = np.linalg.qr(rng.normal(size=(10, 10)))[0] @ np.diag(rng.uniform(0.5, 2.0, 10))
    A = Q @ T @ np.linalg.inv(Q)
    return control.ss(A, rng.normal(size=(10, 3)), rng.normal(size=(3, 10)), rng.normal(size=(3, 3)) * 0.1,
                      inputs=["e1", "e2", "e3"], outputs=["f1", "f2", "f3"], states=[f"xc{i}" for i in range(10)])


def defective_sys() -> control.StateSpace:
    """Jordan blocks (−1 of size 3, a double integrator) and an oscillator, in a random basis."""
    rng = np.random.default_rng(11)
    J = np.zeros((7, 7))
    J[:3, :3] = [[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, -1.0]]
    J[3:5, 3:5] = [[0.0, 1.0], [0.0, 0.0]]
    J[5:, 5:] = [[-0.1, 7.0], [-7.0, -0.1]]
    Q = np.eye(7) + 0.3 * rng.normal(size=(7, 7))
    A = Q @ J @ np.linalg.inv(Q)
    return control.ss(A, rng.normal(size=(7, 2)), rng.normal(size=(2, 7)), np.zeros((2, 2)),
                      inputs=["u1", "u2"], outputs=["y1", "y2"], states=[f"s{i}" for i in range(7)])


def base_motion_sys() -> control.StateSpace:
    """A hexapod on flexures with sprung actuators under wrench and base-acceleration inputs, its absolute
    accelerations among the outputs (the real-strut issue)."""
    from vibmodel.presets.hexapod import hexapod_platform
    plat = hexapod_platform(flexure=(236.0, 33.0, 33.0, 1.2e8, 1e7, 1e7), actuator_stiffness=3e7)
    return _statespace(plat.model(), inputs=["wrench", "base"], outputs=("displacement", "rate"), damping=0.02)


def strut_mass_sys() -> control.StateSpace:
    """One steel bar (two bubbles per field) under a platform on a sprung, damped spherical joint: the
    bar's own coordinates are states, the joint damper makes the damping non-classical."""
    from vibmodel.mechanics.bars import Bar, Material, Section
    from vibmodel.mechanics.body import Body
    from vibmodel.mechanics.chains import Chain
    from vibmodel.mechanics.joints import Joint
    from vibmodel.mechanics.platform import Platform
    bar = Bar((0.05, 0.0, 0.0), (0.1, 0.05, -0.4), Material(2.1e11, 8e10, "steel", 7850.0), Section.circle(0.01))
    top = Joint("spherical", (0.05, 0.0, 0.0), stiffness=(40.0, 60.0, 80.0), damping=(0.02,))
    plat = Platform(Body.from_principal(0.5, (1e-3, 1e-3, 2e-3)), (Chain("c", (bar,), (top,)),))
    return _statespace(plat.model(strut_order=2), inputs=["wrench", "base"], outputs=("displacement",), damping=0.01)


MODELS = {
    "six_dof": lambda: mechanical_system(),
    "paper_i": lambda: paper_sys(1),
    "paper_iv": lambda: paper_sys(4),
    "hexapod": hexapod_sys,
    "stiff": stiff_sys,
    "controller": controller_like_sys,
    "base_motion": base_motion_sys,
    "strut_mass": strut_mass_sys,
}


@pytest.fixture(scope="module")
def cache() -> dict:
    return {}


def _check(sys, tmp_path, version, seed, n_steps=30, defective=False, lo=1e-6, hi=10.0, x0=None):
    rng = np.random.default_rng(seed)
    steps = random_steps(rng, n_steps, lo, hi)
    u = rng.normal(size=(n_steps, sys.ninputs))
    x0 = np.zeros(sys.nstates) if x0 is None else x0
    path = fmu.export(sys, tmp_path / f"m{version}.fmu", fmi_version=version, start_state=x0)
    y = run_fmu(str(path), version, list(sys.input_labels), list(sys.output_labels), steps, u)
    ref = reference_run(sys, x0, steps, u, defective=defective)
    return channel_errors(y, ref)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name", list(MODELS))
@pytest.mark.timeout(300)
def test_random_steps_match_40_digit_reference(name, version, tmp_path):
    sys = MODELS[name]()
    err = _check(sys, tmp_path, version, seed=hash((name, version)) % 2**32)
    worst = int(np.argmax(err))
    assert err.max() <= TOL, f"{sys.output_labels[worst]}: {err.max():.3g} of its peak"


def test_stiff_platform_is_stiff():
    w = np.abs(np.linalg.eigvals(np.asarray(stiff_sys().A)))
    assert w.max() / w.min() >= 1e3


@pytest.mark.parametrize("version", [2, 3])
def test_defective_dense_block(version, tmp_path):
    sys = defective_sys()
    from fmu._realize import KIND_DENSE, realise
    assert any(b.kind == KIND_DENSE for b in realise(np.asarray(sys.A)).blocks)
    err = _check(sys, tmp_path, version, seed=3, n_steps=15, defective=True, hi=5.0,
                 x0=np.linspace(-1, 1, 7))
    assert err.max() <= TOL, err


@pytest.mark.parametrize("version", [2, 3])
def test_undamped_huge_steps_are_exact(version, tmp_path):
    """An undamped oscillator (ω = 2π·7.3 rad/s) stepped with h from 1 s to 1e8 s: the phase ω h is
    up to 4.6e9 rad, resolved exactly thanks to the double-double eigenvalue and phase reduction."""
    w = 2 * np.pi * 7.3
    sys = control.ss([[0.0, 1.0], [-w * w, 0.0]], [[0.0], [1.0]], [[1.0, 0.0], [0.0, 1.0]], [[0.0], [0.0]],
                     inputs=["F"], outputs=["q", "v"], states=["qs", "vs"])
    err = _check(sys, tmp_path, version, seed=8, n_steps=20, lo=1.0, hi=1e8, x0=np.array([1e-3, 0.0]))
    assert err.max() <= TOL, err


@pytest.mark.parametrize("h", [1e-9, 1e-7])
@pytest.mark.parametrize("name", ["six_dof", "paper_i", "stiff"])
def test_runs_of_tiny_steps(name, h, tmp_path):
    """Only tiny steps (the outputs are then of order h²): still ≤ 1e-11 of each channel's peak.
    These steps use Taylor sums in balanced state coordinates instead of the modal sum."""
    sys = MODELS[name]()
    rng = np.random.default_rng(4)
    steps = np.full(12, h)
    u = rng.normal(size=(12, sys.ninputs))
    path = fmu.export(sys, tmp_path / "t.fmu", fmi_version=2)
    y = run_fmu(str(path), 2, list(sys.input_labels), list(sys.output_labels), steps, u)
    err = channel_errors(y, reference_run(sys, np.zeros(sys.nstates), steps, u))
    assert err.max() <= TOL, err
