"""Robust H2 static feedback on platform-point sensors (case iv): the issue's must-show, checked
with python-control / slycot, an any-controller bound, FMU co-simulation and the CLI."""
import json
from pathlib import Path

import control
import numpy as np
import pytest

from controllers import closed_loop, h2_design, lqr_gain, plant
from controllers.closedloop import split
from controllers.h2 import platform_measurements
from controllers.verify import (
    best_achievable_reduction,
    cosimulate,
    load_signal,
    pair_peak_reductions,
    peak_reductions,
    sampled_loop,
    sigma_max,
)
from vibmodel import paper_platform
from vibmodel.errors import InputError
from vibmodel.presets.paper import eq29_loads, paper_output_points, paper_point_loads

CASE_IV = dict(l=0.2, d=(0.03, 0.01, 0.02))
# the paper's data (eq. 27 point loads at A1..A3, eq. 29 loads, output points) come from the presets
PTS = paper_output_points(0.2)
F123 = paper_point_loads(0.2)
LOADS = eq29_loads(0.2)
SENS = ("platform_point", "platform_point_rate")
MASSES = (5.0, 10.0, 20.0)


def mk(m=10.0, sensors=SENS, points=PTS):
    return plant(paper_platform(**CASE_IV, m=m).model(), sensors=sensors, performance=("points",),
                 points=points, damping=0.005, disturbances=F123)


@pytest.fixture(scope="module")
def plants():
    return {m: mk(m) for m in MASSES}


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """``vibmodel damp paper:iv -o DIR --json`` once; its controller is the design under test."""
    from vibmodel.cli import main
    out = tmp_path_factory.mktemp("damp")
    rc = main(["damp", "paper:iv", "-o", str(out), "--json"])
    assert rc == 0
    return out


@pytest.fixture(scope="module")
def K(cli_run):
    z = np.load(cli_run / "controller.npz")
    assert z["A"].shape == (0, 0)                     # a static gain: u = D y
    return control.ss(z["A"], z["B"], z["C"], z["D"], inputs=list(z["inputs"]), outputs=list(z["outputs"]))


def test_sensors_give_the_state_exactly(plants):
    """Three non-collinear points: C_y = [[T,0],[0,T]] with T (9×6) of full rank, so y determines x."""
    p = plants[10.0]
    Cy = split(p, platform_measurements(p))["Cy"]
    assert Cy.shape == (18, 12) and np.linalg.matrix_rank(Cy) == 12
    with pytest.raises(InputError, match="determine only"):
        platform_measurements(mk(points=PTS[:1]))
    with pytest.raises(InputError, match="platform-point sensors"):
        h2_design(mk(sensors=("joint_rate",)))


@pytest.mark.timeout(60)
def test_unconstrained_optimum_is_lqr_and_beats_lqr_family(plants):
    """With no active constraint the CasADi optimum of the Lyapunov-constrained H2 cost equals
    slycot's CARE solution (``control.lqr``); its cost, by ``control.norm`` (slycot ab13bd), is not
    above any member of the α-shifted LQR family."""
    p = plants[10.0]
    rho = 1e-8
    d = h2_design(p, min_damping=0.0, control_weight=rho, max_iter=50)
    P = split(p, platform_measurements(p))
    K0 = lqr_gain(P, rho)
    Kx = np.array(d.gains["K_state"])
    assert np.allclose(Kx, K0, rtol=1e-5, atol=1e-6 * np.abs(K0).max())

    def J(Kx):
        Acl = P["A"] - P["Bu"] @ Kx
        aug = control.ss(Acl, P["Bd"], np.vstack([P["Cz"], np.sqrt(rho) * Kx]), 0)
        return control.norm(aug, 2) ** 2
    Jd = J(Kx)
    for alpha in (5.0, 15.0, 30.0):
        assert Jd <= J(lqr_gain(P, rho, alpha)) * (1 + 1e-9)
    # the static gain on the sensors reproduces the state feedback: -D C_y = K_x
    assert np.allclose(-np.asarray(d.controller.D) @ P["Cy"], Kx, rtol=1e-9, atol=1e-9 * np.abs(Kx).max())


def test_damping_robust_set(plants, K):
    """Every closed-loop mode ≥ 10 % damping for shell masses 5, 10, 20 kg (``control.damp``)."""
    for m, p in plants.items():
        wn, zeta, poles = control.damp(closed_loop(p, K), doprint=False)
        assert np.all(np.real(poles) < 0)
        assert np.min(zeta) >= 0.10 - 1e-6, m


def test_peaks_and_the_any_controller_bound(plants, K):
    """Every resonance peak of σ_max(F → A-point motion) is ≥ 18 dB lower for every mass, ≥ 20 dB
    except at ≈256 1/s, where no linear controller on the three B_i can reach 20 dB (the
    projection bound); the design never beats the bound (checked at every band frequency)."""
    for m, p in plants.items():
        ol = p.sys[list(p.performance), list(p.disturbances)]
        cl = closed_loop(p, K)[list(p.performance), list(p.disturbances)]
        om = p.model.modes().eigenpulsations
        red = peak_reductions(ol, cl, om)
        bnd = best_achievable_reduction(p, om)
        for r, b in zip(red, bnd, strict=True):
            assert r["reduction_db"] >= 18.0, (m, r)
            assert r["reduction_db"] <= b["bound_db"] + 1e-6
            if b["bound_db"] >= 21.0:
                assert r["reduction_db"] >= 20.0, (m, r)
        weak = [b for b in bnd if b["bound_db"] < 20.0]
        assert len(weak) == 1 and abs(weak[0]["omega"] - om[1]) < 1e-6 * om[1]
        # the floor is a true lower bound: the closed loop and random Q never go below it
        w = weak[0]["omega"]
        band = np.linspace(0.97 * w, 1.03 * w, 61)
        assert sigma_max(cl, band).max() >= weak[0]["floor"] * (1 - 1e-9)
    p = plants[10.0]
    s = p.sys
    w = p.model.modes().eigenpulsations[1]
    G = np.asarray(s[list(p.performance), list(p.disturbances) + list(p.controls)](1j * w))
    Gd, Gu = G[:, :3], G[:, 3:]
    floor = np.linalg.svd(Gd - Gu @ np.linalg.lstsq(Gu, Gd, rcond=None)[0], compute_uv=False)[0]
    rng = np.random.default_rng(0)
    for _ in range(200):
        Q = np.linalg.lstsq(Gu, Gd, rcond=None)[0] + rng.normal(scale=1e-1, size=(3, 3)) * np.abs(Gd).max() / np.abs(Gu).max()
        assert np.linalg.svd(Gd + Gu @ Q, compute_uv=False)[0] >= floor * (1 - 1e-12)


def test_pair_peaks(plants, K):
    p = plants[10.0]
    ol = p.sys[list(p.performance), list(p.disturbances)]
    cl = closed_loop(p, K)[list(p.performance), list(p.disturbances)]
    om = p.model.modes().eigenpulsations
    # the pairs in which a resonance shows strongly (≥ 30 % of its largest pair): all ≥ 20 dB lower
    strong = pair_peak_reductions(ol, cl, om, floor=0.3)
    assert {round(r["omega"], 6) for r in strong} == {round(w, 6) for w in om}
    assert min(r["reduction_db"] for r in strong) >= 20.0
    # minor pairs can rise (docs/controllers.md): the floor really filters by open-loop size
    allp = pair_peak_reductions(ol, cl, om, floor=1e-2)
    assert len(allp) > len(strong)
    for r in allp:
        top = max(q["open_peak"] for q in allp if q["omega"] == r["omega"])
        assert r["open_peak"] >= 1e-2 * top


def test_cli_outputs(cli_run, plants, K):
    """The JSON's headline figures are the worst case over the robust set and the nominal value,
    each equal to ``control.damp`` of the closed loops rebuilt here; IPOPT reports success."""
    s = json.loads((cli_run / "damp.json").read_text())
    zs = {m: float(np.min(control.damp(closed_loop(p, K), doprint=False)[1])) for m, p in plants.items()}
    assert s["worst_case_min_damping_ratio"] == pytest.approx(min(zs.values()), rel=1e-9)
    assert s["nominal_min_damping_ratio"] == pytest.approx(zs[10.0], rel=1e-9)
    assert s["worst_case_mass"] == min(zs, key=zs.get)
    assert "min_damping_ratio" not in s                      # no ambiguous headline
    assert s["ipopt_success"] is True and s["status"] == "Solve_Succeeded" and 0 < s["iterations"] < 100
    assert len(s["peak_reduction_db"]) == 6 and {r["mass"] for r in s["robust"]} == set(MASSES)
    z = np.load(cli_run / "closed_loop.npz")
    cl = closed_loop(plants[10.0], K)
    assert np.allclose(z["A"], np.asarray(cl.A)) and list(z["inputs"]) == ["F1", "F2", "F3"]
    html = (cli_run / "damp_report.html").read_text()
    assert "<svg class='bode'" in html and "<table>" in html and "src='http" not in html
    assert (cli_run / "controller.fmu").stat().st_size > 0


def test_pinned_default_design_is_not_worse(cli_run, plants, K):
    """Against the default design of commit 468e1cf (gain pinned in tests/reference): the worst
    damping ratio over 5/10/20 kg is not lower, every plant keeps ζ ≥ 10 %, and the design's own
    objective — Σ_p H2² of [z; √ρ u] over the set, each relative to the α-LQR start — is lower
    (H2 norms by ``control.norm``, i.e. slycot, not by the design code)."""
    ref = json.loads((Path(__file__).parent / "reference" / "damping_468e1cf.json").read_text())
    K_old = control.ss(np.zeros((0, 0)), np.zeros((0, 18)), np.zeros((3, 0)), np.array(ref["D"]),
                       inputs=ref["inputs"], outputs=ref["outputs"])
    rho = 1e-8

    def cost(Kc, p):
        P = split(p, platform_measurements(p))
        Kx = -np.asarray(Kc.D) @ P["Cy"]
        aug = control.ss(P["A"] - P["Bu"] @ Kx, P["Bd"], np.vstack([P["Cz"], np.sqrt(rho) * Kx]), 0)
        return control.norm(aug, 2) ** 2

    zeta = {m: float(np.min(control.damp(closed_loop(p, K), doprint=False)[1])) for m, p in plants.items()}
    assert min(zeta.values()) >= min(ref["min_damping_ratio_by_mass"].values()) and min(zeta.values()) >= 0.10
    for m, p in plants.items():     # the pinned gain still gives its recorded damping (the plants did not move)
        z_old = float(np.min(control.damp(closed_loop(p, K_old), doprint=False)[1]))
        assert z_old == pytest.approx(ref["min_damping_ratio_by_mass"][str(m)], rel=1e-9)
    assert sum(cost(K, p) for p in plants.values()) < sum(cost(K_old, p) for p in plants.values())


@pytest.mark.timeout(60)
def test_fmu_cosimulation_matches_python_control(cli_run, plants, K, tmp_path):
    """Plant FMU + controller FMU (static gain, no states) in an fmpy master loop equal the
    ZOH-discretised python-control closed loop (``control.c2d``) to 1e-9; the sampled loop tends
    to the continuous closed loop at first order in h."""
    import fmu
    p = plants[10.0]
    psys = p.sys[list(K.input_labels) + list(p.performance), list(p.disturbances) + list(p.controls)]
    fmu.export(psys, tmp_path / "plant.fmu", fmi_version=2, model_name="plant")
    loads = LOADS
    r = cosimulate(tmp_path / "plant.fmu", cli_run / "controller.fmu", psys, K, loads, h=1e-4, t_end=0.1)
    assert r.max_rel_error < 1e-9
    assert np.max(np.abs(r.reference_outputs)) > 0
    # h → 0: against the continuous closed loop (python-control, fine grid)
    cl = closed_loop(p, K)
    dt = 1e-6
    t = np.arange(0, 0.1 + dt / 2, dt)
    y = control.forced_response(cl, t, load_signal(loads, p.disturbances, t)).outputs
    iz = [list(cl.output_labels).index(z) for z in p.performance]
    errs = []
    for h in (2e-4, 1e-4, 5e-5):
        tk, rows = sampled_loop(psys, K, loads, h, 0.1)
        z = rows[:, K.ninputs:K.ninputs + len(p.performance)]
        errs.append(np.max(np.abs(z - y[iz][:, np.round(tk / dt).astype(int)].T)) / np.max(np.abs(y[iz])))
    assert errs[2] < 5e-3
    assert 1.8 < errs[0] / errs[1] < 2.2 and 1.8 < errs[1] / errs[2] < 2.2


@pytest.mark.timeout(60)
def test_infeasible_and_bad_inputs_clear_message(plants):
    p = plants[10.0]
    with pytest.raises(InputError) as e:
        h2_design(p, max_force=1e-3, loads=LOADS, max_iter=20)
    assert e.value.path == "max_force" and "1e-03 N" not in str(e.value) and "EXIT" not in str(e.value)
    assert "0.001 N" in str(e.value)
    with pytest.raises(InputError, match="min_damping"):
        h2_design(p, min_damping=0.95)
    with pytest.raises(InputError, match="control_weight"):
        h2_design(p, control_weight=-1.0)


@pytest.mark.timeout(60)
def test_reproducible(plants):
    """The design is deterministic: two runs give the same gain bit for bit (the CLI's default
    run is covered by the same code path with the robust set)."""
    d1 = h2_design(plants[10.0], min_damping=0.10, peak_reduction_db=15.0, max_iter=40)
    d2 = h2_design(plants[10.0], min_damping=0.10, peak_reduction_db=15.0, max_iter=40)
    assert np.array_equal(np.asarray(d1.controller.D), np.asarray(d2.controller.D))
    assert d1.iterations == d2.iterations and d1.min_damping_ratio >= 0.10 - 1e-6


@pytest.mark.timeout(60)
def test_must_show_with_02_percent_reference():
    """With 0.2 % structural reference damping the bound allows 20 dB everywhere, and the robust
    design reaches it: ζ ≥ 0.10 and every resonance peak ≥ 20 dB lower for 5, 10 and 20 kg."""
    ps = {m: plant(paper_platform(**CASE_IV, m=m).model(), sensors=SENS, performance=("points",),
                   points=PTS, damping=0.002, disturbances=F123) for m in MASSES}
    d = h2_design(ps[10.0], robust=[ps[5.0], ps[20.0]], min_damping=0.10, peak_reduction_db=20.0)
    for m, p in ps.items():
        cl = closed_loop(p, d.controller)
        wn, zeta, poles = control.damp(cl, doprint=False)
        assert np.min(zeta) >= 0.10 - 1e-6 and np.all(np.real(poles) < 0)
        red = peak_reductions(p.sys[list(p.performance), list(p.disturbances)],
                              cl[list(p.performance), list(p.disturbances)], p.model.modes().eigenpulsations)
        assert min(r["reduction_db"] for r in red) >= 20.0, m


@pytest.mark.timeout(60)
def test_force_limit_respected_and_checked_by_simulation(plants):
    """A force-limited design keeps every actuator's steady-state harmonic bound below the limit,
    and a long python-control simulation under the paper's loads stays below that bound."""
    p = plants[10.0]
    free = h2_design(p, min_damping=0.10, loads=LOADS, max_iter=40)
    lim = 0.8 * max(free.peak_force)
    d = h2_design(p, min_damping=0.10, max_force=lim, loads=LOADS, max_iter=60)
    assert max(d.peak_force) <= lim * (1 + 1e-9) and d.min_damping_ratio >= 0.10 - 1e-6
    t = np.arange(0.0, 4.0, 2e-4)
    cl = closed_loop(p, d.controller)
    y = control.forced_response(cl, t, load_signal(LOADS, p.disturbances, t)).outputs
    iu = [list(cl.output_labels).index(u) for u in p.controls]
    f = np.max(np.abs(y[iu][:, t > 3.0]), axis=1)
    assert np.all(f <= np.array(d.peak_force) * (1 + 1e-3))
    assert np.max(f) > 0.5 * lim


def test_report_margins_are_true_margins(cli_run, plants, K):
    """The reported balanced disk margin is a real guarantee: scaling every actuator's loop gain by
    0.98 × the disk gain margin (a factor, = 10^(dB/20) of python-control's figure, and by its inverse)
    keeps every closed-loop pole stable (numpy eigenvalues of the loop rebuilt by
    ``control.interconnect``); the gain factor is the balanced disk's (1 + α/2)/(1 − α/2); the input-sensitivity peak equals
    σ_max((I + L)⁻¹) evaluated with python-control's own frequency response of ``−K G_yu``."""
    s = json.loads((cli_run / "damp.json").read_text())
    m = s["margins"]
    p = plants[10.0]
    a = m["disk_margin"]
    assert 0 < a < 2 and m["disk_gain_margin"] == pytest.approx((1 + a / 2) / (1 - a / 2), rel=1e-9)
    for f in (0.98 * m["disk_gain_margin"], 1 / (0.98 * m["disk_gain_margin"])):
        Kf = control.ss(np.zeros((0, 0)), np.zeros((0, K.ninputs)), np.zeros((K.noutputs, 0)), f * np.asarray(K.D),
                        inputs=list(K.input_labels), outputs=list(K.output_labels))
        loop = control.interconnect([p.sys, Kf], inplist=list(p.disturbances), outlist=list(p.performance))
        assert np.max(np.linalg.eigvals(np.asarray(loop.A)).real) < 0, f
    G = p.sys[list(K.input_labels), list(p.controls)]
    L = -np.asarray(K.D) @ np.asarray(G(1j * m["sensitivity_peak_omega"]))
    sv = np.linalg.svd(np.linalg.inv(np.eye(3) + L), compute_uv=False)[0]
    assert sv == pytest.approx(m["sensitivity_peak"], rel=1e-9)


def test_report_forces_and_page(cli_run, K):
    """Time-domain force peaks from rest stay below the steady-state harmonic bound (a bound on
    |Σ harmonics| that a transient can approach but the loads' sum cannot exceed in steady state,
    here checked with a 5 % allowance for the start-up transient); the page carries the dB axis
    with units, phase plots, the gains table and embedded JSON, and no NaN in damp.json."""
    text = (cli_run / "damp.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    s = json.loads(text)
    assert all(t <= 1.05 * h for t, h in zip(s["peak_force_time_domain"], s["peak_force_harmonic_bound"], strict=True))
    html = (cli_run / "damp_report.html").read_text()
    for needle in ("dB re 1 m/N", "(deg)", "(Hz)", "(m/s)", "N per m from displacements", "disk margin", "sensitivity",
                   "bound, any controller", "id='report-data'"):
        assert needle in html, needle
    assert html.count("<svg class='bode'") == 3 + 2          # three channels, the controller from m and m/s sensors


def test_controller_fmu_variables_have_units_and_descriptions(cli_run, K):
    import xml.etree.ElementTree as ET
    import zipfile
    md = ET.fromstring(zipfile.ZipFile(cli_run / "controller.fmu").read("modelDescription.xml"))
    seen = {}
    for v in md.iter("ScalarVariable"):
        real = v.find("Real")
        seen[v.get("name")] = (v.get("description") or "", real.get("unit") if real is not None else None)
    for y in K.input_labels:
        assert seen[y][1] == ("m" if "_d" in y else "m/s") and y in seen[y][0]
    D = np.asarray(K.D)
    for i, u in enumerate(K.output_labels):
        assert seen[u][1] == "N" and "force" in seen[u][0]
        # the description states the gain row: each measurement's gain with its unit
        for j, y in enumerate(K.input_labels):
            assert f"({D[i, j]:.6g} N/{seen[y][1]})*{y}" in seen[u][0]
