"""The parametric model build (vibmodel.system.parametric, issue 10) against vibmodel's numeric model.

The CasADi function, evaluated at random parameter values, must give the mass, stiffness, load and
output matrices of ``Platform.model()`` + ``statespace`` for the platform rebuilt with those values
(through the sweep's ``apply_value`` and plain dataclass replacement, not through the symbolic code):
paper platform and hexapod, all elastic and with a rigid chain.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from ci_tools import need_module

import vibmodel
from vibmodel.analysis.sweep.paths import apply_value, resolve
from vibmodel.errors import InputError
from vibmodel.mechanics.bars import Section
from vibmodel.system import PointLoad, PointOutput, statespace
from vibmodel.system.parametric import parametric_model, state_space_matrices

PAPER = ["body.mass", "body.inertia", "body.centre", "chains[1].bars[*].section.circle",
         "chains[2].bars[0].section.circle", "materials.steel.E", "chains[2].material.G", "damping.zeta"]
HEXAPOD = ["body.mass", "body.inertia", "body.centre", "chains[1].bars[0].section.circle",
           "chains[2].bars[1].section.tube", "chains[3].bars[1].stiffness_length", "materials.steel.E",
           "chains[4].bars[0].material.G", "damping.zeta"]
POINTS = (PointOutput("P", (0.05, -0.02, 0.01)),)


def random_inertia(rng: np.random.Generator, scale: float) -> np.ndarray:
    """A random symmetric positive definite inertia tensor obeying the triangle inequality (kg·m²)."""
    a, b = scale * rng.uniform(0.5, 2.0, 2)
    c = rng.uniform(abs(a - b) + 0.05 * scale, a + b - 0.05 * scale)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    J = Q @ np.diag([a, b, c]) @ Q.T
    return 0.5 * (J + J.T)


def random_values(rng: np.random.Generator, platform: vibmodel.Platform, paths: list[str]) -> dict:
    """Random admissible values around the platform's own, per path."""
    body = platform.body
    J0 = float(np.trace(np.asarray(body.inertia, dtype=float))) / 3
    out: dict = {}
    for p in paths:
        if p == "body.mass":
            out[p] = float(body.mass) * rng.uniform(0.5, 2.0)
        elif p == "body.inertia":
            out[p] = random_inertia(rng, J0)
        elif p == "body.centre":
            out[p] = rng.uniform(-0.05, 0.05, 3)
        elif p.endswith("circle"):
            out[p] = rng.uniform(0.006, 0.03)
        elif p.endswith("tube"):
            D = rng.uniform(0.03, 0.05)
            out[p] = np.array([D, D * rng.uniform(0.3, 0.9)])
        elif p.endswith("stiffness_length"):
            out[p] = rng.uniform(0.2, 0.6)
        elif p.endswith(".E"):
            out[p] = rng.uniform(0.7e11, 3e11)
        elif p.endswith(".G"):
            out[p] = rng.uniform(2e10, 1.2e11)
        elif p == "damping.zeta":
            out[p] = rng.uniform(0.0, 0.1)
    return out


def _bars(platform: vibmodel.Platform, path: str) -> tuple:
    """(chain, bar) pairs of a ``chains[i]....`` path, through the sweep's resolver where it knows the path."""
    head = path.split(".")[0]
    i = int(head[len("chains["):-1])
    if ".bars[" in path:
        j = path.split(".bars[")[1].split("]")[0]
        js = range(len(platform.chains[i].bars)) if j == "*" else [int(j)]
        return tuple((i, jj) for jj in js)
    return tuple((i, jj) for jj in range(len(platform.chains[i].bars)))


def numeric_platform(platform: vibmodel.Platform, values: dict) -> tuple[vibmodel.Platform, float]:
    """The platform with ``values`` set, built by the sweep's ``apply_value`` and dataclass replacement."""
    zeta = 0.0
    for path, v in values.items():
        if path == "damping.zeta":
            zeta = float(v)
        elif path == "body.inertia":
            platform = replace(platform, body=replace(platform.body, inertia=tuple(map(tuple, np.asarray(v)))))
        elif path == "body.centre":
            platform = replace(platform, body=replace(platform.body, centre=tuple(map(float, v))))
        elif path.endswith("tube"):
            (ci, bi), = _bars(platform, path)
            chain = platform.chains[ci]
            bar = chain.bars[bi]
            sec = replace(Section.tube(float(v[0]), float(v[1])), y=bar.section.y)
            bars = tuple(replace(b, section=sec) if k == bi else b for k, b in enumerate(chain.bars))
            platform = replace(platform, chains=tuple(replace(c, bars=bars) if k == ci else c
                                                      for k, c in enumerate(platform.chains)))
        else:
            platform = apply_value(platform, resolve(platform, path), float(v))
    return platform, zeta


def flat(values: dict, paths: list[str]) -> np.ndarray:
    """The function's input ``p``: every value flattened row-major in path order."""
    return np.concatenate([np.atleast_1d(np.asarray(values[p], dtype=float)).ravel() for p in paths])


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """Norm-relative difference."""
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


CONFIGS = [
    ("paper", lambda: vibmodel.paper_platform(0.2), PAPER),
    ("paper-rigid", lambda: vibmodel.paper_platform(0.2, rigid_chain=1), PAPER),
    ("hexapod", lambda: vibmodel.hexapod_platform(), HEXAPOD),
    ("hexapod-rigid", lambda: vibmodel.hexapod_platform(rigid_leg=1), HEXAPOD),
]


@pytest.mark.parametrize("name,make,paths", CONFIGS, ids=[c[0] for c in CONFIGS])
def test_function_equals_numeric_model_at_random_values(name: str, make, paths: list[str]) -> None:
    platform = make()
    outputs = ["displacement", "rate", "acceleration", "joints", "chain_wrenches"]
    if platform.rigid_chains():
        outputs.append("coordinates")
    inputs = (PointLoad("F1", (0.05, 0.0, 0.0), (0.0, 0.0, 1.0)), PointLoad("F2", (0.0, 0.04, 0.0), (1.0, 0.0, 1.0)))
    build = parametric_model(platform, paths, inputs=inputs, outputs=outputs, damping=0.01, points=POINTS)
    rng = np.random.default_rng([ord(ch) for ch in name])
    worst = 0.0
    for _ in range(5):
        values = random_values(rng, platform, paths)
        got = build.evaluate(flat(values, paths))
        assert np.all(got["checks"] > 0)
        plat, zeta = numeric_platform(platform, values)
        model = plat.model()
        sys_ = statespace(model, inputs=inputs, outputs=outputs, damping=zeta, points=POINTS)
        assert list(build.output_names) == list(sys_.output_labels)
        K = got["F"] @ got["F"].T
        A, B, C, D, omega = state_space_matrices(got)
        errs = [rel(got["M"], model.mass), rel(K, model.stiffness), rel(got["G"], model.mass @ sys_.B[model.dof:]),
                rel(A, sys_.A), rel(B, sys_.B), rel(C, sys_.C), rel(D, sys_.D),
                float(np.max(np.abs(omega - model.modes().eigenpulsations) / model.modes().eigenpulsations))]
        worst = max(worst, *errs)
        assert float(got["zeta"][0, 0]) == zeta
    assert worst < 1e-12, (name, worst)


def mp_chain_stiffness(mp, chain) -> object:
    """40-digit ``ηK_chain = C⁻¹ − C⁻¹ U (Uᵀ C⁻¹ U)⁻¹ Uᵀ C⁻¹`` (eq. 12 with the joints' equilibrium
    eliminated) from the chain's float inputs: bar transforms, properties (eqs. 6–9), joint screws."""
    C = mp.zeros(6, 6)
    for bar in chain.bars:
        T = mp.matrix(bar.transform().tolist())
        E, G, A, Ix, Iy, Iz, L = (mp.mpf(float(v)) for v in bar.stiffness_properties())
        c = mp.zeros(6, 6)
        c[0, 0], c[1, 1], c[2, 2], c[3, 3] = L / (G * Ix), L / (E * Iy), L / (E * Iz), L / (E * A)
        c[4, 4], c[5, 5] = L**3 / (3 * E * Iz), L**3 / (3 * E * Iy)
        c[1, 5] = c[5, 1] = L**2 / (2 * E * Iy)
        c[2, 4] = c[4, 2] = -L**2 / (2 * E * Iz)
        C += T * c * T.T
    U = mp.matrix(chain.joint_screws().tolist())
    Ci = C**-1
    return Ci - Ci * U * (U.T * Ci * U) ** -1 * U.T * Ci


def mp_eigenpulsations(platform: vibmodel.Platform) -> np.ndarray:
    """Eigenpulsations (1/s, descending) in 40-digit arithmetic: ``U_rᵀ ηK U_r φ = p² U_rᵀ ηM U_r φ`` with
    the chain stiffnesses of :func:`mp_chain_stiffness`, ``ηM`` and ``U_r`` (the nominal rigid-chain basis)
    as floats."""
    mp = need_module("mpmath")
    mp.mp.dps = 40
    K = mp.zeros(6, 6)
    for chain in platform.elastic_chains():
        K += mp_chain_stiffness(mp, chain)
    U = mp.matrix(np.asarray(platform.model().U).tolist())
    M = U.T * mp.matrix(platform.body.mass_matrix().tolist()) * U
    Li = mp.cholesky(M) ** -1
    ev = mp.eigsy(Li * (U.T * K * U) * Li.T)[0]
    return np.sort(np.sqrt(np.array([float(e) for e in ev])))[::-1]


def test_hexapod_leg_stiffness_against_mpmath() -> None:
    """A leg's released stiffness from the symbolic build against 40-digit arithmetic on the same inputs."""
    mp = need_module("mpmath")
    mp.mp.dps = 40
    platform = vibmodel.hexapod_platform()
    build = parametric_model(platform, ["body.mass"], outputs=["chain_wrenches"])
    rows = build.evaluate()["Cq"]                     # η K_chain (U = I): six rows per leg
    ETA = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])
    for k, chain in enumerate(platform.chains):
        ref = np.array(mp_chain_stiffness(mp, chain).tolist(), dtype=float)
        got = ETA @ rows[6 * k:6 * k + 6]
        assert rel(got, ref) < 1e-14, (k, rel(got, ref))


@pytest.mark.parametrize("rigid", [None, 1])
def test_hexapod_eigenpulsations_against_mpmath(rigid: int | None) -> None:
    """At random values the function's eigenpulsations (numpy reference of the runtime's build) agree with
    40-digit arithmetic to 1e-14 relative."""
    platform = vibmodel.hexapod_platform(rigid_leg=rigid)
    build = parametric_model(platform, HEXAPOD, damping=0.01)
    rng = np.random.default_rng(17)
    for _ in range(4):
        values = random_values(rng, platform, HEXAPOD)
        *_, omega = state_space_matrices(build.evaluate(flat(values, HEXAPOD)))
        ref = mp_eigenpulsations(numeric_platform(platform, values)[0])
        assert np.max(np.abs(omega - ref) / ref) < 1e-14


def test_scalar_paths_and_rayleigh_damping_equal_the_numeric_model() -> None:
    """The sweep's scalar paths (through its own apply_value) and Rayleigh damping tuned as α, β."""
    platform = vibmodel.paper_platform(0.2)
    paths = ["body.inertia[2]", "body.centre[2]", "chains[0].bars[1].section.A", "chains[0].bars[1].section.Iy",
             "chains[1].bars[0].section.Ix", "chains[2].bars[0].stiffness_length", "damping.alpha", "damping.beta"]
    damping = {"alpha": 0.5, "beta": 1e-4}
    build = parametric_model(platform, paths, outputs=["displacement", "acceleration", "joints"], damping=damping)
    assert build.start()[-2:].tolist() == [0.5, 1e-4]
    rng = np.random.default_rng(5)
    for _ in range(3):
        x = np.array([0.025 * rng.uniform(0.9, 1.0), rng.uniform(-0.05, 0.05), 7.85e-5 * rng.uniform(0.5, 2),
                      4.9e-10 * rng.uniform(0.5, 2), 9.8e-10 * rng.uniform(0.5, 2), rng.uniform(0.3, 0.5),
                      rng.uniform(0, 2), rng.uniform(0, 1e-3)])
        plat = platform
        for path, v in zip(paths[:6], x[:6], strict=True):
            plat = apply_value(plat, resolve(plat, path), float(v))
        model = plat.model()
        sys_ = statespace(model, outputs=["displacement", "acceleration", "joints"],
                          damping={"alpha": float(x[6]), "beta": float(x[7])})
        A, B, C, D, _ = state_space_matrices(build.evaluate(x))
        for got, ref in ((A, sys_.A), (B, sys_.B), (C, sys_.C), (D, sys_.D)):
            assert rel(got, ref) < 1e-12


def test_start_values_are_the_files() -> None:
    platform = vibmodel.hexapod_platform()
    build = parametric_model(platform, HEXAPOD, damping=0.02)
    info = {p.name: p for p in build.parameters}
    assert info["body.mass"].start == (20.0,) and info["body.mass"].unit == "kg"
    assert info["body.inertia"].shape == (3, 3) and info["body.inertia"].rule == "finite"
    assert info["chains[2].bars[1].section.tube"].start == (0.04, 0.03)
    assert info["damping.zeta"].start == (0.02,) and info["damping.zeta"].rule == "nonnegative"
    assert info["materials.steel.E"].start == (2.1e11,) and info["materials.steel.E"].unit == "Pa"


def test_inertia_checks_fail_for_non_spd_and_asymmetric() -> None:
    platform = vibmodel.paper_platform(0.2)
    build = parametric_model(platform, ["body.inertia", "body.mass"])
    J = np.asarray(platform.body.inertia, dtype=float)
    labels = build.check_labels

    def failing(Jx: np.ndarray) -> set:
        chk = build.evaluate(np.concatenate([Jx.ravel(), [10.0]]))["checks"].ravel()
        return {labels[i] for i in np.flatnonzero(~(chk > 0))}
    assert failing(J) == set()
    assert "body.inertia is not positive definite" in failing(np.diag([-1.0, 1.0, 1.0]) * J[0, 0])
    asym = J.copy()
    asym[0, 1] = 1e-4
    assert any("not symmetric" in s for s in failing(asym))
    assert any("triangle" in s for s in failing(np.diag([1.0, 1.0, 5.0]) * J[0, 0]))


@pytest.mark.parametrize("path,needle", [
    ("chains[0].rigid", "structural"), ("geometry.scale", "structural"), ("chains[0].joints[0].at", "structural"),
    ("chains[0].bars[0].from", "structural"), ("body.colour", "unknown parameter path"),
    ("chains[9].bars[0].section.circle", "out of range"), ("materials.wood.E", "no elastic bar uses"),
])
def test_refused_paths_name_the_path(path: str, needle: str) -> None:
    with pytest.raises(InputError) as e:
        parametric_model(vibmodel.paper_platform(0.2), [path])
    assert e.value.path == path and needle in str(e.value)


def test_overlapping_and_inconsistent_links_are_refused() -> None:
    paper = vibmodel.paper_platform(0.2)
    with pytest.raises(InputError, match="also sets"):
        parametric_model(paper, ["materials.steel.E", "chains[0].material.E"])
    with pytest.raises(InputError, match="also sets"):
        parametric_model(paper, ["chains[0].bars[0].section.circle", "chains[0].bars[0].section.A"])
    with pytest.raises(InputError, match="different values"):
        parametric_model(vibmodel.paper_platform(0.2, d=(0.01, 0.02, 0.01)), ["chains[*].bars[*].section.circle"])
    with pytest.raises(InputError, match="tube section, not a circle"):
        parametric_model(vibmodel.hexapod_platform(), ["chains[0].bars[1].section.circle"])
    with pytest.raises(InputError, match="rigid"):
        parametric_model(vibmodel.paper_platform(0.2, rigid_chain=1), ["chains[0].bars[0].section.circle"])
    with pytest.raises(InputError, match="Rayleigh"):
        parametric_model(paper, ["damping.zeta"], damping={"alpha": 0.1, "beta": 0.0})
