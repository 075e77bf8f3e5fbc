"""Sweeps, batched kernels, mode tracking, Monte Carlo and distributed execution (issue 6).

Truths used: single-configuration ``modes()`` of platforms built directly by the presets (not by the
sweep's path code), closed-form scaling laws (p ∝ l^(-3/2), m^(-1/2), E^(1/2)), a decoupled mode with
a closed-form eigenpulsation (for tracking), an exact resonance probability (Monte Carlo), the
independent frame finite-element model, and the paper's printed eigenpulsations.
"""
from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import vibmodel
from vibmodel import InputError, hexapod_platform, paper_platform
from vibmodel.analysis.montecarlo import BLOCK, LogNormal, Normal, Uniform, monte_carlo
from vibmodel.analysis.sweep import parse_range, sweep
from vibmodel.cli import main
from vibmodel.presets.paper import PAPER_OMEGA, PUBLISHED, paper_figure

RTOL = 1e-10
L0, D0 = 0.2, (0.03, 0.01, 0.02)


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) / np.asarray(b) - 1)))


def p_of(platform):
    return platform.model().modes().eigenpulsations


# ----------------------------------------------------------------------- agreement with modes()
@pytest.mark.parametrize("reading", ["consistent", "published"])
@pytest.mark.parametrize("rigid", [None, 1, 2])
def test_diameter_sweep_equals_modes(reading, rigid):
    v = np.geomspace(0.001, 0.05, 9)
    sw = sweep(paper_platform(L0, D0, rigid_chain=rigid, reading=reading),
               "chains[1].bars[*].section.circle", v)
    assert sw.method == "batched" and sw.eigenpulsations.shape == (9, 6 if rigid is None else 4)
    for i in (0, 4, 8):
        ref = p_of(paper_platform(L0, (D0[0], v[i], D0[2]), rigid_chain=rigid, reading=reading))
        assert rel(sw.eigenpulsations[i], ref) < RTOL
    assert np.all(np.diff(sw.eigenpulsations, axis=1) <= 0)          # descending like modes()


def test_auto_solver_keeps_accuracy_where_eigh_alone_does_not():
    """Stiffness ratios up to ~1e7 between chains (p_max/p_min ~ 4e3): plain ``eigh`` of K̂ loses
    digits in the lowest modes (error ~ ε (p_max/p_min)²); the default solver redoes those rows from
    the stiffness factor's singular values and stays within 1e-10 of ``modes()`` at every point."""
    import vibmodel.analysis.batched as bt
    from vibmodel.analysis.sweep import apply_values_state, resolve
    base = paper_platform(L0, D0)
    path = "chains[0].bars[*].section.circle"
    v = np.geomspace(3e-4, 0.3, 25)
    sw = sweep(base, path, v)
    refs = np.array([p_of(paper_platform(L0, (d, D0[1], D0[2]))) for d in v])
    assert rel(sw.eigenpulsations, refs) < RTOL
    kernel = bt.compile_kernel(base)
    st = apply_values_state(bt.base_state(base), kernel, resolve(base, path), v)
    p_eigh = bt.eigenpulsations(kernel, st, solver="eigh")
    assert rel(p_eigh, refs) > RTOL                          # the fallback is needed here
    flagged = bt.ill_conditioned(p_eigh, kernel.mechanism_dof)
    assert 0 < flagged.sum() < v.size                        # decided per row: most rows stay on eigh
    assert rel(p_eigh[~flagged], refs[~flagged]) < bt.EIGH_TOL


@pytest.mark.parametrize("reading", ["consistent", "published"])
def test_linked_moduli_mass_length_equal_modes(reading):
    # E of three chains linked (family E2 = E1/2, E3 = E1/5), G scaled alike (ν from the data)
    E0, G0 = 2.1e11, 8e10
    base = paper_platform(L0, D0, reading=reading, E=(E0, E0 / 2, E0 / 5), G=(G0, G0 / 2, G0 / 5))
    E1 = np.geomspace(1e8, 3e11, 5)
    sw = sweep(base, {"materials.steel1.E": 1, "materials.steel2.E": 0.5, "materials.steel3.E": 0.2}, E1,
               keep_poisson=True)
    for i in (0, 2, 4):
        e = E1[i] * np.array([1, 0.5, 0.2])
        ref = p_of(paper_platform(L0, D0, reading=reading, E=tuple(e), G=tuple(e * G0 / E0)))
        assert rel(sw.eigenpulsations[i], ref) < RTOL
    # mass with the inertia scaled alike (J = m l²/32, m l²/16) and the length l (geometry.scale)
    m = np.array([1.0, 7.5, 100.0])
    swm = sweep(paper_platform(L0, D0, rigid_chain=1, reading=reading), "body.mass", m, scale_inertia=True)
    sws = sweep(paper_platform(1.0, D0, reading=reading), "geometry.scale", [0.01, 0.2, 1.0])
    for i in range(3):
        assert rel(swm.eigenpulsations[i], p_of(paper_platform(L0, D0, rigid_chain=1, reading=reading, m=m[i]))) < RTOL
        assert rel(sws.eigenpulsations[i], p_of(paper_platform(sws.values[i], D0, reading=reading))) < RTOL


def test_general_platform_numeric_paths_equal_modes():
    """A general (hexapod) platform: same kernel, no paper structure assumed."""
    base = hexapod_platform(strut_diameter=0.02, centre=(0.01, -0.02, 0.05))
    d = np.array([0.005, 0.02, 0.04])
    sw = sweep(base, "chains[*].bars[0].section.circle", d)
    swE = sweep(base, "materials.steel.E", [1e9, 7e10, 3e11], keep_poisson=True)
    for i in range(3):
        ref = p_of(hexapod_platform(strut_diameter=d[i], cylinder_diameters=(0.04, 0.03), centre=(0.01, -0.02, 0.05)))
        assert rel(sw.eigenpulsations[i], ref) < RTOL
        E = swE.values[i]
        ref = p_of(hexapod_platform(strut_diameter=0.02, E=E, G=E * 8e10 / 2.1e11, centre=(0.01, -0.02, 0.05)))
        assert rel(swE.eigenpulsations[i], ref) < RTOL
    # every other numeric path against the one-by-one reference path (modes() per configuration)
    for path, vals in [("body.centre[2]", [-0.1, 0.0, 0.2]), ("body.inertia[*]", [0.1, 0.5, 2.0]),
                       ("body.inertia[0]", [0.1, 0.5, 2.0]), ("chains[2].bars[1].section.Iz", [1e-9, 1e-8, 1e-7]),
                       ("chains[0].bars[0].stiffness_length", [0.1, 0.3, 0.9]), ("materials.steel.G", [1e9, 1e10, 1e11]),
                       ("body.mass", [1.0, 10.0, 100.0]), ("geometry.scale", [0.5, 1.0, 3.0])]:
        a, b = sweep(base, path, vals), sweep(base, path, vals, method="loop")
        assert a.method == "batched" and b.method == "loop"
        assert rel(a.eigenpulsations, b.eigenpulsations) < RTOL, path


def test_structural_path_and_frame_fe():
    from reference import frame_fe as fe
    sw = sweep(paper_platform(L0, D0), "chains[1].rigid", [0, 1])
    assert sw.method == "loop" and sw.eigenpulsations.shape == (2, 6)
    assert np.isnan(sw.eigenpulsations[1, 4:]).all()
    assert rel(sw.eigenpulsations[1, :4], p_of(paper_platform(L0, D0, rigid_chain=2))) < RTOL
    # independent frame FE (consistent reading) at sampled sweep points
    v = np.array([0.004, 0.05])
    sw = sweep(paper_platform(L0, D0), "chains[0].bars[*].section.circle", v)
    for i, d1 in enumerate(v):
        assert rel(sw.eigenpulsations[i], fe.eigenpulsations(fe.paper_doc(L0, (d1, D0[1], D0[2])))) < 1e-6


def test_scaling_laws_closed_form():
    """p ∝ m^(-1/2) with J ∝ m; p ∝ E^(1/2) with G ∝ E. (No such law for l: axial compliance scales
    like l⁻¹ relative to bending's l, see batched.py; that sweep is checked against modes().)"""
    p10 = p_of(paper_platform(L0, D0, rigid_chain=1))
    m = np.geomspace(1, 100, 7)
    assert rel(sweep(paper_platform(L0, D0, rigid_chain=1), "body.mass", m, scale_inertia=True).eigenpulsations,
               p10[None, :] * np.sqrt(10.0 / m)[:, None]) < 1e-12
    pE = p_of(paper_platform(L0, D0))
    E = np.geomspace(1e8, 3e11, 7)
    assert rel(sweep(paper_platform(L0, D0), "materials.steel.E", E, keep_poisson=True).eigenpulsations,
               pE[None, :] * np.sqrt(E / 2.1e11)[:, None]) < 1e-12


def test_published_reading_reproduces_paper_on_figure7_curve():
    study = paper_figure(7, "published", points=2)           # d1 = 0.001 and 0.05: check case (i) apart
    sw = sweep(paper_platform(0.2, (0.01, 0.01, 0.01), reading="published"),
               {"chains[0].bars[*].section.circle": 1, "chains[1].bars[*].section.circle": 1,
                "chains[2].bars[*].section.circle": 1}, [0.01])
    assert rel(sw.eigenpulsations[0], PUBLISHED["i"]["a"]) < 5e-3
    assert set(study.sweeps) == {(f, s) for f in study.families for s in "ab"}


# ---------------------------------------------------------------------------------- tracking
def test_mac_tracking_follows_a_crossing_mode():
    """θZ is a decoupled block of the symmetric platform: p = sqrt(K_θZθZ / J_Z) exactly. Sweeping
    J_Z makes it cross the other modes; the tracked curve must follow the closed form throughout."""
    base = paper_platform(L0, (0.01, 0.01, 0.01))
    kzz = base.model().stiffness[2, 2]
    J = np.geomspace(1e-4, 1.0, 80)
    sw = sweep(base, "body.inertia[2]", J, tracking="mac")
    exact = np.sqrt(kzz / J)
    err = np.abs(sw.tracked / exact[:, None] - 1).min(axis=0)
    j = int(np.argmin(np.abs(sw.tracked[0] / exact[0] - 1)))
    assert np.max(np.abs(sw.tracked[:, j] / exact - 1)) < 1e-9      # one column is the θZ mode all along
    assert np.min(err) < 1e-9
    ranks = np.argmin(np.abs(sw.eigenpulsations / exact[:, None] - 1), axis=1)
    assert len(set(ranks.tolist())) >= 4                             # it really crossed other modes
    assert sw.mac[:, j].min() > 0.999                                # (degenerate pairs may rotate: not them)
    # "sorted" keeps the paper's convention: order is the identity
    assert np.array_equal(sweep(base, "body.inertia[2]", J).tracked, sw.eigenpulsations)


# ------------------------------------------------------------------------------- Monte Carlo
def test_monte_carlo_exact_resonance_probability_and_reproducibility():
    """m ~ U(1, 100) with J ∝ m: p_j = p_j(10) sqrt(10/m); P(|p_j − ω| ≤ x ω) is an interval of m."""
    base = paper_platform(L0, D0)
    n, x = 3 * BLOCK + 123, 0.05
    mc = monte_carlo(base, {"body.mass": Uniform(1.0, 100.0)}, n, forcing=PAPER_OMEGA, seed=7, scale_inertia=True, band=x)
    p10 = p_of(base)
    for j in range(6):
        for f, w in enumerate(mc.forcing):
            lo, hi = 10 * (p10[j] / (w * (1 + x))) ** 2, 10 * (p10[j] / (w * (1 - x))) ** 2
            exact = max(0.0, min(hi, 100) - max(lo, 1)) / 99
            assert abs(mc.resonance[j, f] - exact) <= 4 * np.sqrt(exact * (1 - exact) / n) + 1e-12
    # chunking and threads do not change a single sample; the seed does
    mc2 = monte_carlo(base, {"body.mass": Uniform(1.0, 100.0)}, n, forcing=PAPER_OMEGA, seed=7, scale_inertia=True, band=x,
                      chunk_size=BLOCK, executor=ThreadPoolExecutor(2))
    assert np.array_equal(mc.samples, mc2.samples)
    mc3 = monte_carlo(base, {"body.mass": Uniform(1.0, 100.0)}, n, forcing=PAPER_OMEGA, seed=8, scale_inertia=True)
    assert not np.array_equal(mc.samples, mc3.samples)
    d = mc.to_dict()
    assert d["n"] == n and len(d["mean"]) == 6 and set(d["percentiles"]) == {"5.0", "50.0", "95.0"}
    json.dumps(d)


def test_monte_carlo_samples_are_the_modes_of_their_configurations():
    base = paper_platform(L0, D0, rigid_chain=1, reading="published")
    dists = {"chains[1].bars[*].section.circle": LogNormal(0.01, 0.05), "materials.steel.E": Normal(2.1e11, 5e9),
             "geometry.scale": Uniform(0.9, 1.1)}
    mc = monte_carlo(base, dists, 50, forcing=PAPER_OMEGA, seed=1, keep_poisson=True)
    rng = np.random.default_rng(np.random.SeedSequence(1, spawn_key=(0,)))
    d, E, s = LogNormal(0.01, 0.05).sample(rng, 50), Normal(2.1e11, 5e9).sample(rng, 50), Uniform(0.9, 1.1).sample(rng, 50)
    for i in (0, 17, 49):
        ref = p_of(paper_platform(L0 * s[i], (D0[0], d[i], D0[2]), rigid_chain=1, reading="published",
                                  E=E[i], G=E[i] * 8e10 / 2.1e11))
        assert rel(mc.samples[i], ref) < RTOL


# ------------------------------------------------------------------------------ distributed
@pytest.mark.timeout(240)
def test_dask_distributed_equals_local():
    import distributed
    base = paper_platform(L0, D0)
    v = np.geomspace(0.001, 0.05, 3000)
    local = sweep(base, "chains[2].bars[*].section.circle", v, chunk_size=500)
    mc_local = monte_carlo(base, {"body.mass": Uniform(5, 15)}, 2 * BLOCK + 10, forcing=PAPER_OMEGA, seed=3, chunk_size=BLOCK)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        ex = client.get_executor()
        remote = sweep(base, "chains[2].bars[*].section.circle", v, chunk_size=500, executor=ex)
        mc_remote = monte_carlo(base, {"body.mass": Uniform(5, 15)}, 2 * BLOCK + 10, forcing=PAPER_OMEGA, seed=3, chunk_size=BLOCK,
                                executor=ex)
    assert np.array_equal(local.eigenpulsations, remote.eigenpulsations)
    assert np.array_equal(mc_local.samples, mc_remote.samples)


def test_chunking_does_not_change_sweep_and_progress_reports():
    base = paper_platform(L0, D0)
    v = np.linspace(0.002, 0.05, 1001)
    calls = []
    a = sweep(base, "chains[0].bars[*].section.circle", v, chunk_size=97, progress=lambda d, t: calls.append((d, t)))
    b = sweep(base, "chains[0].bars[*].section.circle", v, executor=ThreadPoolExecutor(2), chunk_size=10000)
    assert np.max(np.abs(a.eigenpulsations - b.eigenpulsations) / b.eigenpulsations) < 1e-12
    assert calls[-1] == (11, 11) and len(calls) == 11


# ------------------------------------------------------------------------------- bad inputs
@pytest.mark.parametrize("path,values,match", [
    ("chains[0].bars[*].section.diameter", [0.01], "unknown parameter path"),
    ("chains[5].bars[*].section.circle", [0.01], "chain index 5 out of range"),
    ("chains[0].bars[2].section.circle", [0.01], "bar index 2 out of range"),
    ("materials.titanium.E", [1e11], "no elastic bar uses material 'titanium'"),
    ("chains[0].bars[*].section.circle", [], "empty range"),
    ("chains[0].bars[*].section.circle", [0.01, -0.01], "must be > 0, got -0.01"),
    ("body.mass", [0.0], "must be > 0, got 0"),
    ("body.centre[0]", [np.nan], "finite"),
    ("chains[0].rigid", [0.5], "must be 0 or 1"),
])
def test_bad_inputs_raise_input_error(path, values, match):
    with pytest.raises(InputError, match=match):
        sweep(paper_platform(), path, values)


def test_bad_inputs_cli_and_options(tmp_path, capsys):
    with pytest.raises(InputError, match="tracking"):
        sweep(paper_platform(), "body.mass", [1.0], tracking="nearest")
    with pytest.raises(InputError, match="values"):
        parse_range("1:2:0")
    with pytest.raises(InputError, match="body.mass"):
        monte_carlo(paper_platform(), {"body.mass": Normal(1.0, 5.0)}, 1000, forcing=PAPER_OMEGA, seed=0)
    with pytest.raises(InputError, match="structural"):
        monte_carlo(paper_platform(), {"chains[0].rigid": Uniform(0, 1)}, 10, forcing=PAPER_OMEGA)
    assert main(["sweep", "paper:i", "--param", "body.mas", "--values", "1:2:3", "-o", str(tmp_path)]) == 2
    assert "--param: 'body.mas': unknown parameter path" in capsys.readouterr().err
    assert main(["sweep", "paper:i", "--param", "body.mass", "--values=-1:2:3", "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "body.mass" in err and "must be > 0, got -1" in err and "--param" in err


# ------------------------------------------------------------------------------------ CLI
def test_cli_figure_and_file_sweep(tmp_path):
    out = tmp_path / "fig"
    assert main(["sweep", "--figure", "10", "--reading", "published", "--points", "12", "-o", str(out)]) == 0
    rows = (out / "figure10_published.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 4 * 2 * 12 and rows[0].startswith("family,situation,value,p1")
    meta = json.loads((out / "figure10_published.json").read_text())
    assert meta["figure"] == 10 and meta["reading"] == "published" and len(meta["panels"]) == 8
    assert (out / "figure10_published.png").read_bytes()[:4] == b"\x89PNG"
    # one CSV row against a directly built platform: family "E2 = E1/2, E3 = E1/5", situation (b)
    row = [r for r in rows[1:] if r.startswith('"E2 = E1/2, E3 = E1/5",b,')][5].split(",")
    E1 = float(row[3])
    e = E1 * np.array([1, 0.5, 0.2])
    ref = p_of(paper_platform(0.2, (0.01,) * 3, rigid_chain=1, reading="published", E=tuple(e), G=tuple(e * 8e10 / 2.1e11)))
    assert rel([float(x) for x in row[4:8]], ref) < RTOL
    # a file sweep
    path = tmp_path / "p.toml"
    path.write_text(vibmodel.dumps(paper_platform(0.2, D0)))
    out2 = tmp_path / "sw"
    assert main(["sweep", str(path), "--param", "chains[0].bars[*].section.circle", "--values", "0.005:0.05:7",
                 "--log", "--tracking", "mac", "-o", str(out2)]) == 0
    d = json.loads((out2 / "sweep.json").read_text())
    assert d["n_values"] == 7 and d["tracking"] == "mac" and d["units"]["values"] == "m"
    assert rel(d["eigenpulsations"][6], p_of(paper_platform(0.2, (0.05, D0[1], D0[2])))) < RTOL
