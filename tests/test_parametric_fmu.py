"""Parametric FMUs (issue 10): one FMU whose physical parameters are set in fmpy equals an FMU exported
from the platform rebuilt with those values; tunable changes between steps; bad values refused.

The reference for every comparison is vibmodel's numeric model of the modified platform (through the
sweep's ``apply_value`` and dataclass replacement, tests/test_parametric_model.py), exported as a plain
FMU of fixed matrices, and ``Model.modes()`` for ``omega``.
"""
from __future__ import annotations

import math
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmi_callbacks import logging_callbacks
from fmpy.fmi2 import FMU2Slave
from test_parametric_model import HEXAPOD, PAPER, mp_eigenpulsations, numeric_platform, random_values

import vibmodel
from vibmodel.commands.core import load_platform
from vibmodel.exporting import build_platform_fmu
from vibmodel.presets.paper import platform_point_loads
from vibmodel.system import PointLoad

OUTPUTS = ("displacement", "rate", "acceleration")
H = 2e-3
STEPS = 40


def fmi_names(name: str, value: object) -> dict[str, float]:
    """FMI 2 scalar variables of one parameter value: ``name``, ``name[i]`` or ``name[i,j]`` (1-based)."""
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        return {name: float(a)}
    if a.ndim == 1:
        return {f"{name}[{i + 1}]": float(v) for i, v in enumerate(a)}
    return {f"{name}[{i + 1},{j + 1}]": float(a[i, j]) for i in range(a.shape[0]) for j in range(a.shape[1])}


class Slave:
    """One FMI 2 co-simulation instance (instantiated once), its log messages and value references."""

    def __init__(self, path: Path):
        self.md = fmpy.read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self.omega = sorted((v.name for v in self.md.modelVariables if v.name.startswith("omega[")),
                            key=lambda s: int(s[6:-1]))
        self.messages: list[str] = []
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=fmpy.extract(str(path)),
                           modelIdentifier=self.md.coSimulation.modelIdentifier)
        self._keep = logging_callbacks(self.messages)
        self.s.instantiate(callbacks=self._keep)
        self.fresh = True

    def set(self, values: dict[str, float]) -> None:
        """``fmi2SetReal`` of named variables (raises fmpy's FMICallException on Error)."""
        if values:
            self.s.setReal([self.vr[k] for k in values], [float(v) for v in values.values()])

    def get(self, names: list[str]) -> np.ndarray:
        """``fmi2GetReal`` of named variables."""
        return np.array(self.s.getReal([self.vr[k] for k in names])) if names else np.zeros(0)

    def start(self, values: dict[str, float]) -> np.ndarray:
        """Reset (but the first time), set ``values`` (as fmpy's start_values), initialise; returns omega."""
        if not self.fresh:
            self.s.reset()
        self.fresh = False
        self.set(values)
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        self.s.exitInitializationMode()
        return self.get(self.omega)

    def steps(self, u: np.ndarray, t0: float = 0.0, h: float = H) -> np.ndarray:
        """Outputs after each of ``len(u)`` steps of ``h`` (s) with the inputs held (rows of ``u``)."""
        ys = []
        for k, uk in enumerate(u):
            self.set(dict(zip(self.inputs, uk, strict=True)))
            self.s.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)
            ys.append(self.get(self.outputs))
        return np.array(ys)

    def close(self, terminate: bool = True) -> None:
        """Terminate (unless the instance is in the error state) and free it."""
        if terminate:
            self.s.terminate()
        self.s.freeInstance()


def trajectory_error(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference of each channel relative to that channel's peak (in ``b``)."""
    peak = np.max(np.abs(b), axis=0)
    assert np.all(peak > 0)
    return float(np.max(np.abs(a - b) / peak))


def loads(platform: vibmodel.Platform) -> tuple[PointLoad, ...]:
    """Two point loads off the axes, so every mode is excited."""
    c = platform.chains[0].bars[0].start
    return (PointLoad("F1", tuple(0.5 * float(v) for v in c), (0.3, 0.2, 1.0)),
            PointLoad("F2", (0.01, 0.02, 0.0), (1.0, -0.5, 0.2), moment=(0.1, 0.0, 0.3)))


# (name, platform, paths, number of random parameter sets: 100 in all, step in s). The steps give both
# platforms the same phase ω_max·t ≈ 3.4 rad over the 40 steps (ω_max ≈ 43 1/s paper, 7900 1/s hexapod):
# a relative eigenpulsation error ε of the reference shows as ≈ ε·ω·t in the trajectories
CONFIGS = [
    ("paper", lambda: vibmodel.paper_platform(0.2), PAPER, 30, 2e-3),
    ("paper-rigid", lambda: vibmodel.paper_platform(0.2, rigid_chain=1), PAPER, 20, 2e-3),
    ("hexapod", lambda: vibmodel.hexapod_platform(), HEXAPOD, 30, 1e-5),
    ("hexapod-rigid", lambda: vibmodel.hexapod_platform(rigid_leg=1), HEXAPOD, 20, 1e-5),
]


@pytest.mark.parametrize("name,make,paths,count,h", CONFIGS, ids=[c[0] for c in CONFIGS])
def test_parametric_fmu_equals_reexported_fmu(tmp_path: Path, name: str, make, paths: list[str], count: int,
                                              h: float) -> None:
    platform = make()
    inputs = loads(platform)
    par_path, _ = build_platform_fmu(platform, tmp_path / "param.fmu", damping=0.01, inputs=inputs,
                                     outputs=OUTPUTS, parameters=paths)
    par = Slave(par_path)
    rng = np.random.default_rng([ord(ch) for ch in name] + [1])
    worst_y = worst_w = worst_mp = 0.0
    for k in range(count):
        values = random_values(rng, platform, paths)
        plat, zeta = numeric_platform(platform, values)
        ref_path, _ = build_platform_fmu(plat, tmp_path / f"ref{k}.fmu", damping=zeta, inputs=inputs, outputs=OUTPUTS)
        ref = Slave(ref_path)
        u = rng.normal(size=(STEPS, len(inputs)))
        start = {n: v for p, val in values.items() for n, v in fmi_names(p, val).items()}
        omega = par.start(start)
        y = par.steps(u, h=h)
        ref.start({})
        y_ref = ref.steps(u, h=h)
        ref.close()
        p_ref = plat.model().modes().eigenpulsations
        worst_w = max(worst_w, float(np.max(np.abs(omega - p_ref) / p_ref)))
        worst_y = max(worst_y, trajectory_error(y, y_ref))
        if name.startswith("hexapod"):
            p_mp = mp_eigenpulsations(plat)
            worst_mp = max(worst_mp, float(np.max(np.abs(omega - p_mp) / p_mp)))
        assert par.outputs == ref.outputs
    par.close()
    print(f"{name}: {count} sets, trajectories {worst_y:.1e} of peak, omega vs modes {worst_w:.1e}, vs mpmath {worst_mp:.1e}")
    assert worst_y < 1e-11, worst_y
    if name.startswith("hexapod"):
        assert worst_mp < 1e-13, worst_mp        # the FMU against 40-digit arithmetic on the same inputs
    assert worst_w < 1e-12, worst_w


def test_tunable_change_between_steps_equals_restart_with_reexported_fmu(tmp_path: Path) -> None:
    platform = vibmodel.paper_platform(0.2)
    inputs = loads(platform)
    paths = ["body.mass", "chains[0].bars[*].section.circle", "damping.zeta"]
    par_path, sys_ = build_platform_fmu(platform, tmp_path / "param.fmu", damping=0.01, inputs=inputs,
                                        outputs=OUTPUTS, parameters=paths)
    par = Slave(par_path)
    rng = np.random.default_rng(11)
    u = rng.normal(size=(2 * STEPS, len(inputs)))
    par.start({})
    par.steps(u[:STEPS])
    new = {"body.mass": 13.5, "chains[0].bars[*].section.circle": 0.013, "damping.zeta": 0.04}
    par.set(new)                                    # tunable: between two communication steps
    state_names = [s if s in par.var and par.var[s].causality == "local" else f"x.{s}" for s in sys_.state_labels]
    x = par.get(state_names)
    y = par.steps(u[STEPS:], t0=STEPS * H)
    changed, zeta = numeric_platform(platform, {k: v for k, v in new.items()})
    ref_path, _ = build_platform_fmu(changed, tmp_path / "ref.fmu", damping=zeta, inputs=inputs, outputs=OUTPUTS)
    ref = Slave(ref_path)
    ref.start({f"x0_{s}": v for s, v in zip(sys_.state_labels, x, strict=True)})
    y_ref = ref.steps(u[STEPS:])
    assert trajectory_error(y, y_ref) < 1e-11
    p_ref = changed.model().modes().eigenpulsations
    assert np.max(np.abs(par.get(par.omega) - p_ref) / p_ref) < 1e-12
    par.close()
    ref.close()


def test_cli_parameters_and_set_end_to_end(tmp_path: Path, run_cli) -> None:
    fmu_path, csv, csv_ref = tmp_path / "p.fmu", tmp_path / "p.csv", tmp_path / "ref.csv"
    rc, out, err = run_cli(["fmu", "paper:i", "-o", str(fmu_path), "--inputs", "paper-points", "--damping", "0.01",
                            "--parameters", "body.mass,chains[0].bars[*].section.circle,damping.zeta", "--json"])
    assert rc == 0, err
    assert "chains[0].bars[*].section.circle" in out and "body.mass" in out
    rc, out, err = run_cli(["simulate", str(fmu_path), "--loads", "paper:1", "--t-end", "0.2", "--step", "2e-3",
                            "-o", str(csv), "--set", "body.mass=12.5", "--set", "chains[0].bars[*].section.circle=0.012",
                            "--set", "damping.zeta=0.03"])
    assert rc == 0, err
    # the reference: the same platform file's values changed, exported plainly, simulated by the same command
    plat, _ = numeric_platform(load_platform("paper:i"),
                               {"body.mass": 12.5, "chains[0].bars[*].section.circle": 0.012})
    vibmodel.save(plat, tmp_path / "changed.toml")
    rc, _, err = run_cli(["fmu", str(tmp_path / "changed.toml"), "-o", str(tmp_path / "ref.fmu"), "--inputs",
                          "paper-points", "--damping", "0.03"])
    assert rc == 0, err
    rc, _, err = run_cli(["simulate", str(tmp_path / "ref.fmu"), "--loads", "paper:1", "--t-end", "0.2", "--step",
                          "2e-3", "-o", str(csv_ref)])
    assert rc == 0, err
    a = np.genfromtxt(csv, delimiter=",", names=True)
    b = np.genfromtxt(csv_ref, delimiter=",", names=True)
    names = [n for n in b.dtype.names if n != "time"]
    assert trajectory_error(np.column_stack([a[n] for n in names]), np.column_stack([b[n] for n in names])) < 1e-11
    rc, _, err = run_cli(["simulate", str(fmu_path), "--loads", "paper:1", "-o", str(csv), "--set", "body.masss=3"])
    assert rc != 0 and "body.masss" in err and "no parameter" in err


def test_cli_fmi3_arrays_end_to_end(tmp_path: Path, run_cli) -> None:
    """FMI 3: one array variable per parameter, set whole through ``--set NAME=v1,v2,…`` (row-major)."""
    fmu_path = tmp_path / "p3.fmu"
    rc, _, err = run_cli(["fmu", "paper:i", "-o", str(fmu_path), "--fmi", "3", "--inputs", "paper-points",
                          "--parameters", "body.mass,body.centre,body.inertia"])
    assert rc == 0, err
    J = np.array([[0.014, 0.001, -0.0005], [0.001, 0.011, 0.0002], [-0.0005, 0.0002, 0.02]])
    rc, _, err = run_cli(["simulate", str(fmu_path), "--loads", "paper:1", "--t-end", "0.2", "--step", "2e-3",
                          "-o", str(tmp_path / "a.csv"), "--set", "body.mass=8.5", "--set", "body.centre=0.01,-0.02,0.005",
                          "--set", "body.inertia=" + ",".join(repr(float(v)) for v in J.ravel())])
    assert rc == 0, err
    plat, _ = numeric_platform(load_platform("paper:i"), {"body.mass": 8.5, "body.centre": [0.01, -0.02, 0.005],
                                                         "body.inertia": J})
    vibmodel.save(plat, tmp_path / "changed.toml")
    rc, _, err = run_cli(["fmu", str(tmp_path / "changed.toml"), "-o", str(tmp_path / "ref.fmu"), "--fmi", "3",
                          "--inputs", "paper-points"])
    assert rc == 0, err
    rc, _, err = run_cli(["simulate", str(tmp_path / "ref.fmu"), "--loads", "paper:1", "--t-end", "0.2", "--step",
                          "2e-3", "-o", str(tmp_path / "b.csv")])
    assert rc == 0, err
    a = np.genfromtxt(tmp_path / "a.csv", delimiter=",", names=True)
    b = np.genfromtxt(tmp_path / "b.csv", delimiter=",", names=True)
    names = [n for n in b.dtype.names if n != "time"]
    assert trajectory_error(np.column_stack([a[n] for n in names]), np.column_stack([b[n] for n in names])) < 1e-11
    rc, _, err = run_cli(["simulate", str(fmu_path), "--loads", "paper:1", "-o", str(tmp_path / "c.csv"),
                          "--set", "body.centre=0,0"])
    assert rc != 0 and "body.centre" in err and "needs 3 numbers" in err


BAD = [  # (bullet of issue 10 item 3, FMI variable, value, what the message must contain)
    ("mass <= 0", "body.mass", -1.0, "body.mass"),
    ("non-SPD inertia", "body.inertia[1,1]", -0.01, "body.inertia"),
    ("section <= 0", "chains[0].bars[*].section.circle", 0.0, "chains[0].bars[*].section.circle"),
    ("NaN", "materials.steel.E", math.nan, "materials.steel.E"),
    ("mechanism", "materials.steel.E", 1e-300, "materials.steel.E"),
    ("mechanism (one chain)", "chains[0].bars[*].section.circle", 1e-7, "mechanism"),
]
BAD_PATHS = ["body.mass", "body.inertia", "chains[0].bars[*].section.circle", "materials.steel.E"]


@pytest.fixture(scope="module")
def bad_fmu(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, np.ndarray]:
    platform = vibmodel.paper_platform(0.2, reading="published")
    path, _ = build_platform_fmu(platform, tmp_path_factory.mktemp("bad") / "p.fmu",
                                 inputs=platform_point_loads(platform), parameters=BAD_PATHS)
    return path, platform.model().modes().eigenpulsations


@pytest.mark.parametrize("bullet,name,value,needle", BAD, ids=[b[0] for b in BAD])
def test_bad_value_is_an_error_naming_it_and_keeps_the_model(bad_fmu, bullet: str, name: str, value: float,
                                                              needle: str, tmp_path: Path, run_cli) -> None:
    path, p_nominal = bad_fmu
    s = Slave(path)
    assert np.allclose(s.start({}), p_nominal, rtol=1e-12, atol=0)
    snapshot = s.s.getFMUstate()
    before = s.get([name])
    with pytest.raises(fmpy.fmi1.FMICallException):
        s.set({name: value})
    assert any(needle in m for m in s.messages), s.messages
    assert np.array_equal(s.get([name]), before)                     # the previous value is back
    assert np.allclose(s.get(s.omega), p_nominal, rtol=1e-12, atol=0)   # and the previous model
    s.s.setFMUstate(snapshot)                                         # FMI 2: the way on after an Error
    u = np.random.default_rng(2).normal(size=(10, len(s.inputs)))
    y = s.steps(u)
    s.s.freeFMUstate(snapshot)
    s.close(terminate=False)
    fresh = Slave(path)
    fresh.start({})
    y_ref = fresh.steps(u)
    fresh.close()
    assert trajectory_error(y, y_ref) < 1e-14                         # it goes on with the nominal model
    # the same through the command line: an error naming the parameter, exit status non-zero
    rc, _, err = run_cli(["simulate", str(path), "--loads", "paper:1", "--t-end", "0.01", "--step", "1e-3",
                          "-o", str(tmp_path / "r.csv"), "--set", f"{name}={value!r}"])
    assert rc != 0 and name in err, err


def test_refused_value_leaves_fmpy_logging_working(bad_fmu, tmp_path: Path, run_cli, capsys) -> None:
    """A refused ``--set`` reports the FMU's own log message, and fmpy's process-wide logging proxy still
    works afterwards: the next FMU that logs in this process (here: one refusing a damaged parameter
    file at instantiation, through fmpy's default callbacks) logs instead of crashing the interpreter."""
    import gc
    import zipfile

    from fmpy.fmi2 import FMU2Slave
    path, _ = bad_fmu
    rc, _, err = run_cli(["simulate", str(path), "--loads", "paper:1", "--t-end", "0.01", "--step", "1e-3",
                          "-o", str(tmp_path / "r.csv"), "--set", "body.mass=-1"])
    assert rc == 2 and "body.mass" in err and "> 0" in err, err          # the FMU's message, not only fmpy's
    gc.collect()                                                          # frees whatever the call created
    md = fmpy.read_model_description(str(path))
    unzip = Path(fmpy.extract(str(path), unzipdir=str(tmp_path / "x")))
    with zipfile.ZipFile(path) as z:
        data = bytearray(z.read("resources/lti_param.bin"))
    data[100] ^= 0x5A
    (unzip / "resources" / "lti_param.bin").write_bytes(bytes(data))
    s = FMU2Slave(guid=md.guid, unzipDirectory=str(unzip), modelIdentifier=md.coSimulation.modelIdentifier)
    with pytest.raises(Exception):
        s.instantiate()
    s.freeLibrary()
    assert "lti_param.bin" in capsys.readouterr().out
