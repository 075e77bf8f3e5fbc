"""Inertial (geophone) feedback, the h2/transmissibility objectives, the strut route of ``vibmodel damp``
end to end, and the FMU co-simulation of every strut controller (issue 21).

Independent truths: the strut-level hexapod model of ``test_controllers_iff_struts`` (two-force legs,
``J`` rows, series stiffness), where geophone feedback on massless legs is the skyhook damper
``M Δ̈ + Jᵀ diag(β g) J Δ̇ + Jᵀ diag(k_s) J Δ = 0`` (``β = k_b/(k_a + k_b)``: the share of ``u`` the
massless junction passes on); ``vibmodel.analysis.transfer.transmissibility`` for the open loop;
python-control's ``interconnect`` (signals joined by name) and ``control.h2`` / scipy's Lyapunov solver for
the closed loops; the ZOH discretisation of python-control for the co-simulation.
"""
from __future__ import annotations

import json
import math
from types import SimpleNamespace

import control
import numpy as np
import pytest
import scipy.linalg as sla
from test_controllers_iff_struts import dvf_poles, iff_poles, random_hexapod, same_poles, strut_level

from controllers import design, design_struts, strut_plant
from controllers.root_locus import open_loop_pulsations, poles
from controllers.strut_objectives import band_grid, h2_velocity, length_scale, loop_io, scaled_peak, transmissibility
from controllers.strut_report import strut_closed_loop
from vibmodel.analysis.transfer import transmissibility as model_transmissibility
from vibmodel.cli import main
from vibmodel.presets.hexapod import hexapod_platform

FLEX = [236.0, 33.0, 33.0, 1.2e8, 1e7, 1e7]


def skyhook_poles(plat, ka, g):
    M, J, kb = strut_level(plat, ka)
    ks, beta = kb * ka / (kb + ka), kb / (kb + ka)
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((6, 6)), np.eye(6)],
                  [-Mi @ J.T @ np.diag(ks) @ J, -Mi @ J.T @ np.diag(beta * g) @ J]])
    return np.linalg.eigvals(A)


@pytest.mark.parametrize("seed", [11, 12])
def test_inertial_poles_equal_the_strut_level_skyhook(seed):
    rng = np.random.default_rng(seed)
    ka = float(10 ** rng.uniform(6, 8))
    plat = random_hexapod(rng, actuator_stiffness=ka)
    P = strut_plant(plat.model(), damping=0)
    w = open_loop_pulsations(P)
    for g in (1e-3 * ka / w[-1], ka / w[0], 30 * ka / w[0]):
        assert same_poles(poles(P, "inertial", g), skyhook_poles(plat, ka, g), w[-1]) <= 1e-9


def strut_with_mass(density):
    """One mass on a guide spring and one actuated strut whose platform-side bar has mass (Preumont's
    non-collocated case: the actuator drives the bar's mass, the geophone sits on the platform)."""
    from test_controllers_iff import KA, KP, M_, L

    from vibmodel.mechanics.bars import Bar, Material, Section
    from vibmodel.mechanics.body import Body
    from vibmodel.mechanics.chains import Chain
    from vibmodel.mechanics.joints import Joint
    from vibmodel.mechanics.platform import Platform
    steel = Material(2.1e11, 8e10, name="steel", density=density)
    guide = Chain("guide", (Bar((0, 0, 0), (0, 0, -L), None, None, rigid=True),),
                  (Joint("prismatic", (0, 0, 0), ((0, 0, 1),), name="G", stiffness=(KP,)),), rigid=True)
    strut = Chain("strut", (Bar((0.1, 0, 0), (0.1, 0, -L / 2), steel, Section.circle(0.03)),
                            Bar((0.1, 0, -L / 2), (0.1, 0, -L), steel, Section.circle(0.03))),
                  (Joint("prismatic", (0.1, 0, -L / 2), ((0, 0, -1),), name="A", stiffness=(KA,)),))
    return Platform(Body.from_principal(M_, (0.1, 0.1, 0.1)), (guide, strut), name="strut with mass", reading="custom")


def test_inertial_feedback_loses_guaranteed_stability_where_iff_keeps_it():
    P = strut_plant(strut_with_mass(7850.0).model(strut_order=0), actuators=["A"], damping=0.002)
    w = open_loop_pulsations(P)
    gains = np.geomspace(1e-3, 1e3, 61) * P.k[0] / w[0]
    unstable = [g for g in gains if np.max(poles(P, "inertial", g).real) > 1e-9 * w[-1]]
    assert unstable, "the geophone loop should go unstable at high gain once the strut has mass"
    for g in np.geomspace(1e-3 * w[0], 1e3 * w[-1], 61):      # IFF on the same plant: stable for every gain
        lam = poles(P, "iff", g)
        assert np.all(lam[np.abs(lam) > 1e-6 * w[0]].real < 0)
    d = design_struts(P, "inertial", mass_scales=(1,))
    assert d.unstable_gains is not None and d.gain < d.unstable_gains[0]
    assert np.max(poles(P, "inertial", d.gain).real) < 0
    assert d.to_dict()["guaranteed_stable"] is False
    assert design_struts(P, "iff", mass_scales=(1,)).to_dict()["guaranteed_stable"] is True


def base_plant(**kw):
    return strut_plant(hexapod_platform(actuator_stiffness=1e7, **kw).model(), inputs=["wrench", "base"])


def test_transmissibility_open_loop_and_closed_loop_by_interconnect():
    model = hexapod_platform(actuator_stiffness=1e7, flexure=FLEX).model()
    P = strut_plant(model, inputs=["wrench", "base"])
    omega = np.geomspace(50.0, 5e3, 40)
    T0 = transmissibility(loop_io(P, None), omega)
    ref = model_transmissibility(model, omega, 0.005)
    assert np.max(np.abs(T0 - ref)) <= 1e-10 * np.max(np.abs(ref))
    from controllers.strut_objectives import compliance
    from vibmodel.analysis.transfer import frf
    H, outs, ins = frf(model, omega, inputs="wrench", outputs=("displacement",), damping=0.005)
    C0 = compliance(loop_io(P, None), omega)
    assert list(ins) == ["F_X", "F_Y", "F_Z", "M_X", "M_Y", "M_Z"] and len(outs) == 6
    assert np.max(np.abs(C0 - H)) <= 1e-10 * np.max(np.abs(H))
    base = [s for s in P.disturbances if s.startswith("base_")]
    for structure, gain in (("iff", 3000.0), ("dvf", 2e4)):
        d = design_struts(P, structure, mass_scales=(1,))
        cl = strut_closed_loop(P, strut_controller_of(P, structure, gain, d), base)
        G = cl[list(P.performance), base].frequency_response(omega).complex       # (6, 6, n_ω)
        Tref = np.eye(6)[None] - (omega**2)[:, None, None] * np.moveaxis(G, -1, 0)
        T = transmissibility(loop_io(P, structure, gain), omega)
        assert float(np.max(np.abs(T - Tref))) <= 1e-7 * float(np.max(np.abs(Tref)))   # modal vs direct solve


def strut_controller_of(P, structure, gain, d):
    from controllers.iff import strut_controller
    return strut_controller(P, structure, gain, d.corner)


def test_h2_velocity_equals_lyapunov_and_control_h2():
    P = base_plant(flexure=FLEX)
    L = length_scale(P)
    io = loop_io(P, "dvf", 2e4)
    S = np.array([L, L, L, 1, 1, 1])
    B = io.Bw @ np.diag([1, 1, 1, L, L, L])
    C = S[:, None] * io.Cv
    W = sla.solve_continuous_lyapunov(io.A, -B @ B.T)
    ref = math.sqrt(np.trace(C @ W @ C.T))
    assert h2_velocity(io, L, 1e-6) == pytest.approx(ref, rel=1e-7)
    assert h2_velocity(io, L, 1e-6) == pytest.approx(control.h2(control.ss(io.A, B, C, 0)) if hasattr(control, "h2")
                                                     else ref, rel=1e-6)


@pytest.mark.parametrize("objective", ["h2", "transmissibility"])
def test_one_gain_objectives_beat_a_dense_scan(objective):
    P = base_plant(flexure=FLEX)
    d = design_struts(P, "dvf", mass_scales=(0.5, 1, 2), objective=objective)
    plants = [P.scaled(s) for s in (0.5, 1.0, 2.0)]
    om = band_grid(d.band) if d.band else None       # the design's grid: the same peak sampling
    L = length_scale(P)

    def worst(c):
        if objective == "h2":
            return max(h2_velocity(loop_io(p, "dvf", c), L, 1e-6) / h2_velocity(loop_io(p, None), L, 1e-6)
                       for p in plants)
        return max(scaled_peak(transmissibility(loop_io(p, "dvf", c), om), L)[0] for p in plants)
    scan = min(worst(c) for c in np.geomspace(d.gain / 30, d.gain * 30, 61))
    assert d.objective_value <= scan * (1 + 1e-6)
    assert d.objective_value == pytest.approx(worst(d.gain), rel=1e-12)
    assert d.objective == objective


def test_design_entry_point_takes_every_strut_structure_and_objective():
    P = base_plant()
    for st in ("iff", "iff-hpf", "dvf", "inertial"):
        d = design(P, st, "min-damping", mass_scales=(1,))
        assert d.structure == st and d.worst_case_min_damping_ratio > 0
    assert design(P, "iff", "h2", mass_scales=(1,)).objective == "h2"
    from vibmodel.errors import InputError
    with pytest.raises(InputError, match="strut_design"):
        design(P, "static", "min-damping")


# ------------------------------------------------------------------------------ the CLI, end to end
def test_hexapod_config_then_damp_every_strut_structure(tmp_path, capsys):
    f = tmp_path / "hexapod.toml"
    assert main(["hexapod-config", "--actuator-stiffness", "1e7", "-o", str(f)]) == 0
    plat = hexapod_platform(actuator_stiffness=1e7)
    for st in ("iff", "iff-hpf", "dvf", "inertial"):
        out = tmp_path / st
        capsys.readouterr()
        ssp = ["--ssp", str(tmp_path / f"{st}.ssp")] if st == "iff" else []
        assert main(["damp", str(f), "--structure", st, "--json", "-o", str(out), *ssp]) == 0
        s = json.loads(capsys.readouterr().out)
        on_disk = json.loads((out / "damp.json").read_text())
        assert on_disk["gain"] == s["gain"]
        for key in ("gain", "nominal_min_damping_ratio", "worst_case_min_damping_ratio", "modes", "margins",
                    "transmissibility", "compliance", "static_stiffness", "stability"):
            assert key in s, (st, key)
        assert set(s["modes"][0]) >= {"omega", "zero", "zeta_max", "zeta"}
        assert (st == "iff-hpf") == (s["corner"] is not None)
        for name in ("controller.fmu", "controller.npz", "closed_loop.npz", "root_locus.png", "damp_report.html"):
            assert (out / name).stat().st_size > 0
        html = (out / "damp_report.html").read_text()
        assert "Root locus" in html and "transmissibility" in html and "disk margin" in html
        # the written gain closes the file's hexapod to the reported nominal damping (strut-level model, 0.5 %
        # structural damping aside: compared on the undamped plant)
        ref = {"iff": iff_poles, "dvf": dvf_poles, "inertial": skyhook_poles}.get(st)
        if ref is not None:
            P0 = strut_plant(plat.model(), damping=0)
            assert same_poles(poles(P0, st, s["gain"]), ref(plat, 1e7, s["gain"]), 1e3) <= 1e-9
    assert "static stiffness" in json.loads((tmp_path / "iff" / "damp.json").read_text())["static_stiffness"]
    import zipfile
    names = zipfile.ZipFile(tmp_path / "iff.ssp").namelist()
    assert "SystemStructure.ssd" in names and sum(n.endswith(".fmu") for n in names) == 2


def test_hexapod_config_flexures_and_a_locked_file(tmp_path, capsys):
    f = tmp_path / "flex.toml"
    assert main(["hexapod-config", "--actuator-stiffness", "3e6", "--flexure", ",".join(map(str, FLEX)),
                 "-o", str(f)]) == 0
    capsys.readouterr()
    assert main(["damp", str(f), "--structure", "dvf", "--objective", "transmissibility", "--mass-scales", "1",
                 "--json", "-o", str(tmp_path / "o")]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["objective"] == "transmissibility" and s["transmissibility"]["closed"]["peak"] < \
        s["transmissibility"]["open"]["peak"]
    assert main(["damp", str(f), "--structure", "iff", "--struts", "L1,L3,L5", "--mass-scales", "1", "--json",
                 "-o", str(tmp_path / "three")]) == 0
    assert json.loads(capsys.readouterr().out)["controls"] == ["u_L1", "u_L3", "u_L5"]
    assert main(["damp", str(f), "--structure", "iff", "--struts", "L9", "-o", str(tmp_path / "bad")]) == 2
    assert "L9" in capsys.readouterr().err
    locked = tmp_path / "locked.toml"
    assert main(["hexapod-config", "-o", str(locked)]) == 0
    assert main(["damp", str(locked), "--structure", "iff", "-o", str(tmp_path / "x")]) == 2
    assert "--actuator-stiffness" in capsys.readouterr().err
    assert main(["damp", str(f), "--structure", "iff", "--corner", "30", "-o", str(tmp_path / "y")]) == 2
    assert "--corner" in capsys.readouterr().err


# ---------------------------------------------------------------------------------- FMU co-simulation
@pytest.mark.parametrize("structure", ["iff", "iff-hpf", "dvf", "inertial", "static-forces"])
def test_cosimulation_equals_the_python_control_loop(tmp_path, structure):
    pytest.importorskip("fmpy")
    from controllers.verify import cosimulate
    from vibmodel.commands.damp_export import controller_fmu, plant_fmu
    from vibmodel.commands.damp_struts import wrench_plant
    P = wrench_plant(base_plant(flexure=FLEX))
    if structure == "static-forces":       # a CasADi design on the load cells (integrator folded in)
        from controllers import strut_design
        _, K = strut_design(P, "static", mass_scales=(1,), max_iter=10)
    else:
        K = design_struts(P, structure, mass_scales=(1,)).controller
    psys = plant_fmu(P, K, tmp_path / "plant.fmu")
    controller_fmu(K, P, tmp_path / "controller.fmu", SimpleNamespace(structure=structure, objective="x"))
    # every wrench component loaded (a signal that symmetry keeps at round-off would make a relative error meaningless)
    loads = SimpleNamespace(constant={"F_Z": 5.0}, sinusoids=(("F_X", 3.0, 400.0), ("F_Y", 2.0, 700.0),
                                                              ("M_X", 0.5, 1300.0), ("M_Y", 0.7, 500.0),
                                                              ("M_Z", 1.0, 900.0)))
    r = cosimulate(tmp_path / "plant.fmu", tmp_path / "controller.fmu", psys, K, loads, h=1e-5, t_end=0.01)
    assert r.max_rel_error <= 1e-10
    assert np.max(np.abs(r.reference_outputs)) > 0


# ------------------------------------------------------------------ CasADi structures on the strut sensors
STIFF_FLEX = [3e4, 3e4, 3e4, 1.2e8, 1e7, 1e7]      # stiff flexures: IFF's ζ_max is 1.8–4, it cannot overdamp all


def test_dynamic_on_force_sensors_reaches_at_least_iff():
    from controllers.strut_casadi import strut_design
    P = strut_plant(hexapod_platform(actuator_stiffness=1e7, flexure=STIFF_FLEX).model(), inputs=["wrench"])
    iff = design_struts(P, "iff", mass_scales=(1,))
    d, K = strut_design(P, "dynamic", mass_scales=(1,), order=1, max_iter=30)
    assert d.min_damping_ratio >= iff.worst_case_min_damping_ratio - 1e-9
    assert list(K.input_labels) == list(P.forces) and K.nstates == 6 + 1
    # the exported controller reads the load cells: python-control's interconnection gives the same damping
    cl = strut_closed_loop(P, K, ["F_Z"])
    lam = np.linalg.eigvals(np.asarray(cl.A))
    lam = lam[np.abs(lam) > 1e-6 * iff.modes[0].omega]
    assert float(np.min(-lam.real / np.abs(lam))) == pytest.approx(d.min_damping_ratio, abs=1e-7)
    # IFF itself is the decentralised special case on the integrated compression
    from controllers.result import static_controller
    from controllers.strut_casadi import augmented_plant, force_controller
    p = augmented_plant(P)
    Kiff = force_controller(static_controller(iff.gain * np.eye(6), p.measurements, p.controls), P)
    lam_iff = np.linalg.eigvals(np.asarray(strut_closed_loop(P, Kiff, ["F_Z"]).A))
    assert same_poles(lam_iff, poles(P, "iff", iff.gain), 1e3) <= 1e-9


def test_casadi_structures_refuse_force_sensors_on_struts_alone():
    from controllers.strut_casadi import strut_design
    from vibmodel.errors import InputError
    with pytest.raises(InputError, match="sensors"):
        strut_design(strut_plant(hexapod_platform(actuator_stiffness=1e7).model()), "static")


def test_damp_cli_casadi_structure_on_strut_sensors(tmp_path, capsys):
    f = tmp_path / "stiff.toml"
    assert main(["hexapod-config", "--actuator-stiffness", "1e7", "--flexure", ",".join(map(str, STIFF_FLEX)),
                 "-o", str(f)]) == 0
    capsys.readouterr()
    out = tmp_path / "dyn"
    assert main(["damp", str(f), "--structure", "dynamic", "--sensors", "forces", "--order", "1", "--mass-scales", "1",
                 "--json", "-o", str(out), "--ssp", str(tmp_path / "cl.ssp")]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["worst_case_min_damping_ratio"] >= s["one_gain_reference_worst_case"] - 1e-9
    assert s["measurements"] == [f"N_L{i}" for i in range(1, 7)] and s["controller_states"] == 7
    assert (tmp_path / "cl.ssp").stat().st_size > 0 and (out / "controller.fmu").stat().st_size > 0
    # the written closed loop (python-control interconnect) has the damping the JSON reports
    npz = np.load(out / "closed_loop.npz")
    lam = np.linalg.eigvals(npz["A"])
    lam = lam[np.abs(lam) > 1e-3]
    assert float(np.min(-lam.real / np.abs(lam))) == pytest.approx(s["nominal_min_damping_ratio"], abs=1e-7)
    assert main(["damp", str(f), "--structure", "iff", "--sensors", "forces", "-o", str(out)]) == 2
    assert "--sensors" in capsys.readouterr().err
    assert main(["damp", str(f), "--structure", "static", "--sensors", "forces", "--objective", "transmissibility",
                 "-o", str(out)]) == 2
    assert "--objective" in capsys.readouterr().err


def test_casadi_h2_on_strut_rates_is_python_controls_h2():
    from controllers import strut_design
    from controllers.strut_casadi import augmented_plant
    P = strut_plant(hexapod_platform(actuator_stiffness=1e7, flexure=STIFF_FLEX).model(), inputs=["wrench"])
    d, K = strut_design(P, "decentralised", "h2", sensors="rates", mass_scales=(1,), max_iter=20)
    p = augmented_plant(P, "rates")
    cl = control.interconnect([p.sys, K], inputs=list(p.disturbances), outputs=list(p.performance))
    assert d.h2[0] == pytest.approx(float(control.norm(cl, p=2)), rel=1e-6)
    assert list(K.input_labels) == list(P.rates)
