"""Model updating (issue 22): the FRF and its Jacobian against independent computations, recovery of known
parameters, honest confidence intervals (coverage, 1/√N), identifiability, the updated file.

"Measured" data come from the *numeric* model (``Platform.model()`` + :func:`vibmodel.analysis.transfer.frf`,
no CasADi) of platforms built directly by the preset, so the truth never passes through the code under test.
"""
import numpy as np
import pytest
from scipy import stats

import vibmodel
from vibmodel.analysis.calibration import MeasuredFRF, MeasuredModes, calibrate, updated_text
from vibmodel.analysis.calibration.model import derivative_function, frf_and_jacobian, modal_state
from vibmodel.analysis.calibration.problem import make_problem
from vibmodel.analysis.calibration.solver import fit
from vibmodel.analysis.transfer import frf
from vibmodel.system.parametric import parametric_model

PATHS = ["body.mass", "chains[*].bars[*].material.E", "body.inertia[2]", "damping.zeta"]
TRUE = {"body.mass": 21.3, "chains[*].bars[*].material.E": 1.95e11, "body.inertia[2]": 0.87, "damping.zeta": 0.015}
PAIRS = (("delta_X", "F_X"), ("delta_Y", "F_Y"), ("delta_Z", "F_Z"), ("theta_X", "M_X"), ("theta_Y", "M_Y"),
         ("theta_Z", "M_Z"))
BAND = (300.0, 12000.0)          # 1/s: the default hexapod's modes are 1631–7931 1/s


def true_platform(**kw):
    """The perturbed hexapod, built by the preset itself (inertia given explicitly: the default disc
    inertia would follow the mass)."""
    args = dict(mass=TRUE["body.mass"], inertia=(0.45, 0.45, TRUE["body.inertia[2]"]),
                E=TRUE["chains[*].bars[*].material.E"])
    args.update(kw)
    return vibmodel.hexapod_platform(**args)


def measured(platform, n, zeta=TRUE["damping.zeta"], noise=0.0, seed=0, band=BAND):
    w = np.geomspace(*band, n)
    H, outs, ins = frf(platform.model(), w, outputs=("displacement",), damping=zeta)
    Hm = np.column_stack([H[:, outs.index(o), ins.index(i)] for o, i in PAIRS])
    if noise:
        rng = np.random.default_rng(seed)
        Hm = Hm * (1 + noise * (rng.standard_normal(Hm.shape) + 1j * rng.standard_normal(Hm.shape)) / np.sqrt(2))
    return MeasuredFRF(w, PAIRS, Hm)


@pytest.fixture(scope="module")
def nominal():
    return vibmodel.hexapod_platform()


# ------------------------------------------------------------------ the model FRF and its Jacobian
@pytest.mark.parametrize("damping", [0.02, {"alpha": 3.0, "beta": 2e-6}])
def test_frf_equals_the_numeric_model(damping):
    """Every displacement/rate/acceleration channel of an off-centre hexapod (no symmetry) equals the
    numeric model's FRF (its own modal superposition) to 1e-10 of each channel's peak."""
    hx = vibmodel.hexapod_platform(centre=(0.01, 0.02, 0.05), base_half_angle=0.3)
    b = parametric_model(hx, ["body.mass"], outputs=("displacement", "rate", "acceleration"), damping=damping)
    w = np.geomspace(100, 2e4, 300)
    oi, ii = np.repeat(np.arange(18), 6), np.tile(np.arange(6), 18)
    H, _ = frf_and_jacobian(modal_state(derivative_function(b), b.start()), w, oi, ii, jacobian=False)
    ref, outs, ins = frf(hx.model(), w, outputs=("displacement", "rate", "acceleration"), damping=damping)
    assert outs == list(b.output_names)
    R = ref[:, oi, ii]
    assert np.max(np.abs(H - R)) <= 1e-10 * np.max(np.abs(R))
    peak = np.abs(R).max(axis=0)
    live = peak > 1e-8 * peak.max()
    assert np.all(np.abs(H - R).max(axis=0)[live] <= 1e-9 * peak[live])


def test_jacobian_equals_central_differences():
    """dH/dp of mass, inertia, centre, one bar's diameter, the leg modulus and ζ on an off-centre hexapod,
    where the modes are distinct, against central differences of H (step 1e-6 relative)."""
    hx = vibmodel.hexapod_platform(centre=(0.01, 0.02, 0.05))
    paths = ["body.mass", "body.inertia[2]", "body.centre[0]", "chains[0].bars[0].section.circle",
             "chains[*].bars[*].material.E", "damping.zeta"]
    b = parametric_model(hx, paths, outputs=("displacement", "rate", "acceleration"), damping=0.02)
    fn, x = derivative_function(b), b.start()
    w = np.geomspace(300, 12000, 120)
    oi, ii = np.repeat(np.arange(18), 6), np.tile(np.arange(6), 18)
    H, dH = frf_and_jacobian(modal_state(fn, x), w, oi, ii)
    peak = np.abs(H).max(axis=0)
    live = peak > 1e-6 * peak.max()
    for j in range(x.size):
        h = 1e-6 * (abs(x[j]) or 1.0)
        e = np.zeros_like(x)
        e[j] = h
        Hp, _ = frf_and_jacobian(modal_state(fn, x + e), w, oi, ii, jacobian=False)
        Hm, _ = frf_and_jacobian(modal_state(fn, x - e), w, oi, ii, jacobian=False)
        fd = (Hp - Hm) / (2 * h)
        scale = peak / (abs(x[j]) or 1.0)                # |H| per unit relative change
        err = np.abs(fd - dH[:, :, j]).max(axis=0)[live] / scale[live]
        assert err.max() < 1e-6, (paths[j], err.max())


def test_parameter_dependent_output_rows_joint_motions_and_chain_wrenches():
    """Joint motions (eq. 24) and chain wrenches are outputs whose rows depend on the parameters (dCq ≠ 0):
    their FRFs equal the numeric model's, and dH/dp equals central differences."""
    hx = vibmodel.hexapod_platform(centre=(0.01, 0.02, 0.05))
    groups = ("displacement", "rate", "acceleration", "joints", "chain_wrenches")
    paths = ["chains[*].bars[*].material.E", "body.mass", "chains[0].bars[0].section.circle"]
    b = parametric_model(hx, paths, outputs=groups, damping=0.02)
    fn, x = derivative_function(b), b.start()
    st = modal_state(fn, x)
    assert np.abs(st.d_out["dCq"]).max() > 0
    w = np.geomspace(300, 12000, 60)
    ny = len(b.output_names)
    oi, ii = np.repeat(np.arange(18, ny), 6), np.tile(np.arange(6), ny - 18)
    H, dH = frf_and_jacobian(st, w, oi, ii)
    ref, outs, ins = frf(hx.model(), w, outputs=groups, damping=0.02)
    assert outs == list(b.output_names)
    assert np.max(np.abs(H - ref[:, oi, ii])) <= 1e-12 * np.max(np.abs(ref[:, oi, ii]))
    peak = np.abs(H).max(axis=0)
    live = peak > 1e-6 * peak.max()
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = 1e-6 * x[j]
        Hp, _ = frf_and_jacobian(modal_state(fn, x + e), w, oi, ii, jacobian=False)
        Hm, _ = frf_and_jacobian(modal_state(fn, x - e), w, oi, ii, jacobian=False)
        err = np.abs((Hp - Hm) / (2 * e[j]) - dH[:, :, j]).max(axis=0)[live] / (peak[live] / x[j])
        assert err.max() < 1e-6, (paths[j], err.max())


def test_jacobian_is_exact_on_the_symmetric_hexapod_with_repeated_modes(nominal):
    """The default hexapod has three pairs of equal eigenpulsations: the modal-damping derivative stays exact
    there (the residual Jacobian of the whole problem, weights and scaling included, against differences)."""
    d = measured(true_platform(), 60)
    prob, u0 = make_problem(nominal, d, PATHS, 0.01)
    om = modal_state(prob.function, u0 * prob.scale).omega
    assert np.sum(np.diff(om) < 1e-9 * om[1:]) == 2
    J = prob.jacobian(u0)
    for j in range(u0.size):
        e = np.zeros_like(u0)
        e[j] = 1e-6
        fd = (prob.residual(u0 + e) - prob.residual(u0 - e)) / 2e-6
        assert np.max(np.abs(fd - J[:, j])) <= 1e-6 * np.max(np.abs(J[:, j]))


# ------------------------------------------------------------------ recovery and statistics
def test_noise_free_data_are_recovered_from_another_start(nominal):
    r = calibrate(nominal, measured(true_platform(), 200), PATHS, damping=0.01)
    assert r.status == "converged"
    for e in r.estimates:
        assert e.initial != pytest.approx(TRUE[e.name], rel=1e-2)          # a different start
        assert e.value == pytest.approx(TRUE[e.name], rel=1e-6), e.name
    assert r.cost < 1e-12 * r.initial_cost


def test_intervals_cover_the_truth_in_at_least_90_percent_of_50_noisy_trials(nominal):
    """1 % complex Gaussian noise, 50 seeds, one parametric build reused: each true value lies in its 95 %
    interval in ≥ 45 of 50 trials (expected 47.5), and the residual std is the noise's (0.01/√2 a part)."""
    truth = true_platform()
    prob, u0 = make_problem(nominal, measured(truth, 80), PATHS, 0.01)
    hits = dict.fromkeys(PATHS, 0)
    sigmas = []
    for seed in range(50):
        r = fit(prob.with_data(measured(truth, 80, noise=0.01, seed=seed)), u0, PATHS)
        sigmas.append(r.sigma)
        for e in r.estimates:
            hits[e.name] += e.ci95[0] <= TRUE[e.name] <= e.ci95[1]
    assert all(h >= 45 for h in hits.values()), hits
    assert np.median(sigmas) == pytest.approx(0.01 / np.sqrt(2), rel=0.05)


def test_interval_widths_shrink_like_one_over_root_n(nominal):
    """Four times the frequencies on the same band: the 95 % intervals halve (mean over 5 seeds, ±10 %). The
    coarser grid resolves the half-power bands (2ζ = 3 %) already (2.1 % steps), as 1/√N needs."""
    truth = true_platform()
    widths = {}
    for n in (180, 720):
        prob, u0 = make_problem(nominal, measured(truth, n), PATHS, 0.01)
        w = [[e.ci95[1] - e.ci95[0] for e in fit(prob.with_data(measured(truth, n, noise=0.01, seed=s)), u0,
                                                    PATHS).estimates] for s in range(5)]
        widths[n] = np.mean(w, axis=0)
    ratio = widths[180] / widths[720]
    assert np.all(np.abs(ratio - 2.0) < 0.2), ratio


def test_student_t_interval_and_correlation_follow_from_the_covariance(nominal):
    r = calibrate(nominal, measured(true_platform(), 50, noise=0.01, seed=3), PATHS)
    t = stats.t.ppf(0.975, r.dof)
    for k, e in enumerate(r.estimates):
        assert e.std == pytest.approx(np.sqrt(r.covariance[k, k]))
        assert e.ci95[1] - e.value == pytest.approx(t * e.std)
    assert np.allclose(np.diag(r.correlation), 1.0)
    assert r.dof == 2 * 50 * 6 - 4


def test_other_geometry_converges_with_wide_intervals_and_a_misfit_warning(nominal):
    """Data from a model the start file does not describe (radii and height 3–4 % off, a joint spring of
    3e8 N/m in every leg that the file does not have; perturbed mass, modulus, damping): the fit converges
    (the legs' E absorbing the springs); the residual std shows the misfit (over 3× the 1 % noise's), the
    intervals widen, and the residuals' correlation along frequency is flagged (a systematic error, which no
    interval from independent-error statistics covers) — where the right-model fit has none."""
    other = true_platform(base_radius=0.52, platform_radius=0.31, height=0.62, actuator_stiffness=3e8)
    good = calibrate(nominal, measured(true_platform(), 120, noise=0.01, seed=1), PATHS)
    bad = calibrate(nominal, measured(other, 120, noise=0.01, seed=1), PATHS)
    assert bad.status == "converged"
    assert bad.cost < 0.01 * bad.initial_cost
    assert bad.sigma > 3 * good.sigma
    assert all(np.isfinite(e.std) and e.std > 2 * g.std for e, g in zip(bad.estimates, good.estimates, strict=True))
    assert any("correlated along frequency" in w for w in bad.warnings)
    assert bad.autocorrelation > 0.5 > 0.2 > abs(good.autocorrelation)
    assert not good.warnings


# ------------------------------------------------------------------ natural frequencies, identifiability, bounds
def _modes_of(platform, shapes=True, order=None):
    md = platform.model().modes()
    om = np.asarray(md.eigenpulsations)
    U = np.asarray(platform.model().U)
    phi = U @ np.asarray(md.shapes)                 # platform motion [θ; δ] per mode
    k = np.argsort(om) if order is None else order
    sig = ("theta_X", "theta_Y", "theta_Z", "delta_X", "delta_Y", "delta_Z")
    return MeasuredModes(om[k], tuple(f"m{i}" for i in k), sig if shapes else (), phi[:, k].T if shapes else
                         np.zeros((k.size, 0)))


def test_natural_frequencies_with_shapes_recover_mass_and_modulus(nominal):
    """Measured natural frequencies given in a shuffled order with shapes: MAC pairing finds the modes, and
    mass, modulus and J_Z are recovered (no FRF, so the damping is not asked for)."""
    truth = true_platform(centre=(0.0, 0.0, 0.0))
    modes = _modes_of(truth, order=np.array([3, 0, 5, 1, 4, 2]))
    r = calibrate(nominal, None, PATHS[:3], modes=modes)
    for e in r.estimates:
        assert e.value == pytest.approx(TRUE[e.name], rel=1e-8), e.name


def test_mass_and_modulus_from_frequencies_alone_are_named_non_identifiable(nominal):
    """Natural frequencies fix only the ratio of stiffness to inertia: scaling the mass, the three moments
    and the modulus alike changes no frequency. The information matrix is singular, the warning names all
    five, and no finite standard error is claimed."""
    modes = _modes_of(vibmodel.hexapod_platform(mass=24.0, E=2.52e11))
    paths = ["body.mass", "body.inertia[0]", "body.inertia[1]", "body.inertia[2]", "chains[*].bars[*].material.E"]
    r = calibrate(nominal, None, paths, modes=modes)
    assert set(r.non_identifiable) == set(paths)
    assert any("not identifiable" in w for w in r.warnings)
    assert all(e.to_dict()["std"] is None for e in r.estimates)


def test_a_bound_holds_and_is_reported(nominal):
    r = calibrate(nominal, measured(true_platform(), 60), PATHS, bounds={"body.mass": (15.0, 21.0)})
    mass = r.estimates[0]
    assert mass.value == pytest.approx(21.0, rel=1e-9)
    assert any("body.mass: ends at a bound" in w for w in r.warnings)


# ------------------------------------------------------------------ the updated platform file
def test_updated_file_loads_back_and_gives_the_fitted_frf(nominal):
    d = measured(true_platform(), 60, noise=0.01, seed=2)
    r = calibrate(nominal, d, PATHS)
    text = updated_text(nominal, r, "frf.csv")
    assert text.startswith("# updated by vibmodel calibrate")
    assert "#   body.mass = " in text and "damping.zeta" in text
    back = vibmodel.loads(text)
    zeta = r.estimates[3].value
    H, outs, ins = frf(back.model(), d.omega, outputs=("displacement",), damping=zeta)
    Hb = np.column_stack([H[:, outs.index(o), ins.index(i)] for o, i in PAIRS])
    assert np.max(np.abs(Hb - r.H_final)) <= 1e-9 * np.max(np.abs(Hb))
    assert back.body.mass == pytest.approx(r.estimates[0].value, rel=1e-15)


def test_vector_parameters_are_written_back_and_a_tube_is_found_non_identifiable(nominal):
    """body.centre (a vector path) and the cylinders' tube section (two diameters, linked over the legs)
    fitted from exact data on all 36 wrench → displacement channels (the six direct ones alone cannot tell
    the centre (x, y) from (−x, −y)). The legs carry axial force only, so of the tube only its area
    π(D² − d²)/4 is seen: the two diameters are named non-identifiable while the area and the centre are
    recovered; the file written loads back with the fitted values."""
    truth = vibmodel.hexapod_platform(centre=(0.004, -0.003, 0.01), cylinder_diameters=(0.042, 0.031))
    w = np.geomspace(*BAND, 120)
    H, outs, ins = frf(truth.model(), w, outputs=("displacement",), damping=0.01)
    pairs = tuple((o, i) for o in outs for i in ins)
    d = MeasuredFRF(w, pairs, np.column_stack([H[:, outs.index(o), ins.index(i)] for o, i in pairs]))
    tube = "chains[*].bars[1].section.tube"
    r = calibrate(nominal, d, ["body.centre", tube], start={"body.centre": [0.001, -0.001, 0.001]})
    assert np.allclose(r.values["body.centre"], [0.004, -0.003, 0.01], rtol=1e-7, atol=1e-12)
    D, dd = r.values[tube]
    assert D**2 - dd**2 == pytest.approx(0.042**2 - 0.031**2, rel=1e-7)
    assert set(r.non_identifiable) == {f"{tube}[0]", f"{tube}[1]"}
    back = vibmodel.loads(updated_text(nominal, r))
    assert np.allclose(back.body.centre, [0.004, -0.003, 0.01], rtol=1e-7)
    assert all(np.allclose(c.bars[1].section.shape[1:], (D, dd), rtol=1e-12) for c in back.chains)


def test_a_platform_the_build_does_not_reproduce_is_refused():
    """Joint dashpots make the damping non-classical, outside the differentiable build's contract (ζ, α, β):
    the platform is refused, naming the dashpot, instead of fitting a wrong model."""
    from dataclasses import replace
    hx = replace(vibmodel.hexapod_platform(actuator_stiffness=1e7, actuator_damping=300.0, density=7850.0),
                 strut_order=2)
    d = measured(hx, 40)
    with pytest.raises(vibmodel.InputError, match=r"^chains\[0\]\.joints\[1\]\.damping: the parametric model has "
                                                  "modal damping only"):
        calibrate(hx, d, ["body.mass"])


def test_fewer_residuals_than_parameters_is_named_not_identifiable(nominal):
    modes = MeasuredModes(np.array([1631.3]), ("1",))
    r = calibrate(nominal, None, ["body.mass", "chains[*].bars[*].material.E"], modes=modes)
    assert set(r.non_identifiable) == {"body.mass", "chains[*].bars[*].material.E"}
    assert all(e.to_dict()["std"] is None for e in r.estimates) and r.dof == -1
