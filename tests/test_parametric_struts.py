"""The parametric build of platforms with real struts (bar density, joint springs) against the numeric model.

Independent truth: vibmodel's numeric strut assembly of the platform rebuilt with the same values (through
the sweep's ``apply_value``), which condenses the massless coordinates by a pseudo-inverse of their
stiffness block, where the parametric build projects each chain's strain columns (a different
algorithm); eigenpulsations compared through ``Model.modes()``; and a plain FMU of the rebuilt
platform, stepped beside the parametric FMU with the values set in fmpy.
"""
from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

import vibmodel
from vibmodel.analysis.sweep.paths import apply_value, resolve
from vibmodel.errors import InputError
from vibmodel.exporting import build_platform_fmu
from vibmodel.mechanics.joints import Joint
from vibmodel.system.parametric import parametric_model

sys.path.append(str(Path(__file__).parent / "fmu"))

FLEXURE = (1.2e8, 1.2e8, 1.2e8, 33.0, 33.0, 236.0)


def sprung_paper(density: float = 0.0, rigid_chain: int | None = None) -> vibmodel.Platform:
    """The paper's platform with springs on every joint (spherical 40 N·m/rad, prismatic 3e5 N/m)."""
    p = vibmodel.paper_platform(0.2) if rigid_chain is None else vibmodel.paper_platform(0.2, rigid_chain=rigid_chain)
    chains = []
    for ch in p.chains:
        joints = tuple(replace(j, stiffness=(40.0,) if j.type == "spherical" else (3e5,)) for j in ch.joints)
        chains.append(replace(ch, joints=joints))
    p = replace(p, chains=tuple(chains))
    if density:
        p = apply_value(p, resolve(p, "materials.steel.density"), density)
        p = replace(p, strut_order=2)
    return p


CASES = {
    "hexapod-flexure": (lambda: vibmodel.hexapod_platform(flexure=FLEXURE, actuator_stiffness=2e6),
                        {"chains[*].joints[1].stiffness": (5e5, 8e6), "body.mass": (8.0, 40.0),
                         "chains[*].joints[0].stiffness[3]": (10.0, 90.0), "materials.steel.E": (1e11, 3e11)}),
    "hexapod-steel": (lambda: replace(vibmodel.hexapod_platform(density=7850.0, flexure=FLEXURE,
                                                                actuator_stiffness=2e6), strut_order=2),
                      {"materials.steel.density": (2000.0, 9000.0), "chains[*].joints[1].stiffness": (5e5, 8e6),
                       "chains[2].bars[0].section.circle": (0.012, 0.03), "body.mass": (8.0, 40.0)}),
    "paper-sprung": (lambda: sprung_paper(), {"chains[0].joints[0].stiffness": (5.0, 500.0),
                                              "chains[*].joints[1].stiffness": (1e4, 1e7),
                                              "chains[1].bars[*].section.circle": (0.005, 0.02)}),
    "paper-rigid-sprung": (lambda: sprung_paper(rigid_chain=1), {"chains[1].joints[0].stiffness[2]": (5.0, 500.0),
                                                                 "body.mass": (3.0, 30.0)}),
    "paper-mass": (lambda: sprung_paper(density=2700.0), {"materials.steel.density": (1000.0, 9000.0),
                                                          "chains[*].joints[1].stiffness": (1e4, 1e7),
                                                          "materials.steel.G": (3e10, 1e11)}),
}


def rebuilt(platform: vibmodel.Platform, values: dict) -> vibmodel.Platform:
    for path, v in values.items():
        platform = apply_value(platform, resolve(platform, path), v)
    return platform


def pulsations(M: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Ascending eigenpulsations of ``M q̈ + F Fᵀ q = 0``: the singular values of ``L⁻¹F`` (M = L Lᵀ)."""
    L = np.linalg.cholesky(0.5 * (M + M.T))
    s = np.linalg.svd(sla.solve_triangular(L, F, lower=True), compute_uv=False)
    return np.sort(np.concatenate([s, np.zeros(max(0, M.shape[0] - s.size))]))[-M.shape[0]:]


@pytest.mark.parametrize("name", list(CASES))
def test_build_equals_the_numeric_model_of_the_rebuilt_platform(name: str) -> None:
    make, ranges = CASES[name]
    platform = make()
    paths = list(ranges)
    build = parametric_model(platform, paths)
    model = platform.model()
    assert model.struts is not None
    nominal = build.evaluate()
    assert np.linalg.norm(nominal["M"] - model.mass) <= 1e-12 * np.linalg.norm(model.mass)
    K = nominal["F"] @ nominal["F"].T
    assert np.linalg.norm(K - model.stiffness) <= 1e-9 * np.linalg.norm(model.stiffness)
    rng = np.random.default_rng([ord(c) for c in name])
    worst = 0.0
    for _ in range(4):
        values = {p: float(rng.uniform(*r)) for p, r in ranges.items()}
        out = build.evaluate([values[i.name] for i in build.parameters])
        assert np.all(out["checks"] > 0)
        ref = rebuilt(platform, values).model()
        assert out["M"].shape == ref.mass.shape
        assert np.linalg.norm(out["M"] - ref.mass) <= 1e-12 * np.linalg.norm(ref.mass)
        Kp = out["F"] @ out["F"].T
        assert np.linalg.norm(Kp - ref.stiffness) <= 1e-9 * np.linalg.norm(ref.stiffness)
        w_ref = np.sort(ref.modes().eigenpulsations)
        worst = max(worst, float(np.max(np.abs(pulsations(out["M"], out["F"]) - w_ref) / w_ref)))
    assert worst < 1e-9, worst


def test_strut_modes_keep_a_cluster_of_equal_legs_apart() -> None:
    """Six equal steel legs give clusters of strut modes 1e-5 apart: ``modes()`` must give each of them,
    as the singular values of ``L⁻¹G`` and the Rayleigh–Ritz values of the cluster's own subspace do."""
    model = CASES["hexapod-steel"][0]().model()
    md = model.modes()
    w = np.sort(md.eigenpulsations)
    assert np.max(np.abs(pulsations(model.mass, model.stiffness_factor) - w) / w) < 1e-9
    order = np.argsort(md.eigenpulsations)
    gaps = np.diff(w) / w[1:]
    k = int(np.argmin(gaps[:20]))                 # the tightest pair among the low (platform-region) modes
    near = np.flatnonzero(np.abs(w - w[k]) <= 1e-3 * w[k])
    assert near.size >= 2
    V = md.shapes[:, order[near]]
    GV = model.stiffness_factor.T @ V
    ritz = np.sqrt(sla.eigh(GV.T @ GV, V.T @ model.mass @ V, eigvals_only=True))
    assert np.max(np.abs(np.sort(ritz) - w[near]) / w[near]) < 1e-10


@pytest.mark.parametrize("path,platform,pattern", [
    ("materials.steel.density", lambda: vibmodel.hexapod_platform(flexure=FLEXURE), "massless bars"),
    ("chains[0].joints[1].stiffness", lambda: vibmodel.paper_platform(0.2), "no spring"),
    ("chains[0].joints[1].damping", lambda: vibmodel.hexapod_platform(flexure=FLEXURE, actuator_damping=50.0),
     "modal"),
    ("chains[0].bars[0].stiffness_length", lambda: vibmodel.hexapod_platform(flexure=FLEXURE), "stiffness length"),
])
def test_what_the_strut_build_cannot_tune_is_refused_naming_the_path(path, platform, pattern) -> None:
    with pytest.raises(InputError, match=pattern) as err:
        parametric_model(platform(), [path])
    assert path in str(err.value)


def test_joint_dashpots_and_joint_outputs_are_refused() -> None:
    p = vibmodel.hexapod_platform(flexure=FLEXURE, actuator_stiffness=2e6, actuator_damping=50.0)
    with pytest.raises(InputError, match=r"chains\[0\]\.joints\[1\]\.damping"):
        parametric_model(p, ["body.mass"])
    q = vibmodel.hexapod_platform(flexure=FLEXURE, actuator_stiffness=2e6)
    with pytest.raises(InputError, match="outputs"):
        parametric_model(q, ["body.mass"], outputs=("displacement", "joints"))


def test_released_joint_stays_structural() -> None:
    base = vibmodel.hexapod_platform(flexure=FLEXURE, actuator_stiffness=2e6)
    leg = base.chains[0]
    joints = list(leg.joints)
    joints[0] = Joint(type="spherical", at=leg.joints[0].at, stiffness=(40.0, 0.0, 40.0))
    p = replace(base, chains=(replace(leg, joints=tuple(joints)),) + base.chains[1:])
    with pytest.raises(InputError, match="freedom 1 has no spring"):
        parametric_model(p, ["chains[0].joints[0].stiffness"])
    parametric_model(p, ["chains[0].joints[0].stiffness[2]"])      # a sprung freedom alone is tunable


@pytest.mark.parametrize("name,h,base", [("hexapod-flexure", 1e-3, False), ("paper-mass", 2e-5, False),
                                         ("hexapod-flexure", 1e-3, True), ("paper-sprung", 1e-3, True)])
def test_parametric_strut_fmu_equals_reexported_fmu(tmp_path: Path, name: str, h: float, base: bool) -> None:
    """Point loads, or wrench + base accelerations with the absolute accelerations among the outputs (the
    base inertia ``B_b`` and the feedthrough ``D0`` rebuilt in C)."""
    from test_parametric_fmu import Slave, loads, trajectory_error

    make, ranges = CASES[name]
    platform = make()
    inputs = ["wrench", "base"] if base else loads(platform)
    outputs = ("displacement", "rate", "absolute_acceleration") if base else ("displacement", "rate")
    par_path, _ = build_platform_fmu(platform, tmp_path / "param.fmu", damping=0.01, inputs=inputs,
                                     outputs=outputs, parameters=list(ranges))
    par = Slave(par_path)
    rng = np.random.default_rng(7)
    for k in range(2):
        values = {p: float(rng.uniform(*r)) for p, r in ranges.items()}
        plat = rebuilt(platform, values)
        ref_path, _ = build_platform_fmu(plat, tmp_path / f"ref{k}.fmu", damping=0.01, inputs=inputs,
                                         outputs=outputs)
        ref = Slave(ref_path)
        u = rng.normal(size=(40, len(par.inputs)))
        omega = par.start(values)
        y = par.steps(u, h=h)
        ref.start({})
        y_ref = ref.steps(u, h=h)
        ref.close()
        w_ref = np.sort(plat.model().modes().eigenpulsations)
        assert np.max(np.abs(np.sort(omega) - w_ref) / w_ref) < 1e-10
        assert trajectory_error(y, y_ref) < 1e-10
    par.close()


def test_cli_parametric_fmu_with_the_default_and_base_inputs(tmp_path: Path, run_cli) -> None:
    """``--inputs`` reaches the build as a list (``["wrench"]`` by default, or with ``base``)."""
    rc, out, err = run_cli(["fmu", "paper:iv", "--parameters", "body.mass", "-o", str(tmp_path / "a.fmu")])
    assert rc == 0, err
    assert (tmp_path / "a.fmu").is_file()
    rc, out, err = run_cli(["fmu", "paper:iv", "--parameters", "body.mass", "--inputs", "wrench,base",
                            "-o", str(tmp_path / "b.fmu")])
    assert rc == 0, err
    assert "base_delta_Z_ddot" in {v.name for v in __import__("fmpy").read_model_description(
        str(tmp_path / "b.fmu")).modelVariables}
