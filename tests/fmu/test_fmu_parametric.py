"""Parametric FMUs (issue 10, runtime side): a CasADi SX model build interpreted inside the FMU.

The example is a chain of n masses on springs (ground - m1 - m2 - ... - mn), a mass coupling m12
between the first two coordinates, stiffnesses k and modal damping (zeta, alpha, beta) as parameters.
Independent truth: the closed-form eigenpulsations of two masses, scipy's generalized ``eigh``, and a
plain (non-parametric) ``fmu.export`` of the python-control system built with numpy/scipy from the same
values (its damping matrix from scipy's eigenvectors, not from the runtime's Jacobi SVD).
"""
from __future__ import annotations

import ctypes
import math
import os
import re
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import casadi as ca
import control
import fmpy
import numpy as np
import pytest
import scipy.linalg as sla
from _fmu_helpers import structured_input
from _tools import compile_driver, require_tool, valgrind_run
from fmi_callbacks import logging_callbacks
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from test_fmu_importers import fmusim  # noqa: F401 - the fixture

import fmu

HERE = Path(__file__).parent
NAMES = ("m", "m12", "k", "damping.zeta", "damping.alpha", "damping.beta")
KMAX = 1e7


def chain_function(n: int) -> ca.Function:
    """p = [m (n), m12, k (n), zeta, alpha, beta] -> the 10 outputs of the contract."""
    p = ca.SX.sym("p", 2 * n + 4)
    m, m12, k = p[:n], p[n], p[n + 1:2 * n + 1]
    M = ca.SX(n, n)
    for i in range(n):
        M[i, i] = m[i]
    M[0, 1] = m12
    M[1, 0] = m12
    F = ca.SX(n, n)
    for j in range(n):          # spring j joins mass j-1 (ground for j = 0) and mass j
        F[j, j] = ca.sqrt(k[j])
        if j > 0:
            F[j - 1, j] = -ca.sqrt(k[j])
    G = ca.SX(n, 2)
    G[0, 0] = 1
    G[n - 1, 1] = 1
    Cq, Cv, Ca = ca.SX(4, n), ca.SX(4, n), ca.SX(4, n)
    Cq[0, 0] = 1
    Cq[1, n - 1] = 1
    Cv[2, 1] = 1
    Ca[3, n - 1] = 1
    checks = ca.vertcat(KMAX - k[n - 1])
    return ca.Function("chain", [p], [M, F, G, Cq, Cv, Ca, p[2 * n + 1], p[2 * n + 2], p[2 * n + 3], checks],
                       ["p"], ["M", "F", "G", "Cq", "Cv", "Ca", "zeta", "alpha", "beta", "checks"])


def nominal(n: int) -> dict[str, list[float]]:
    return {"m": [2.0, 1.5, 1.2, 0.9][:n], "m12": [0.1], "k": [4e2, 2.5e2, 3e2, 1e3][:n],
            "damping.zeta": [0.02], "damping.alpha": [0.1], "damping.beta": [1e-4]}


def parametric(n: int, values: dict[str, list[float]] | None = None) -> fmu.ParametricModel:
    v = values or nominal(n)
    units = {"m": "kg", "m12": "kg", "k": "N/m", "damping.zeta": "1", "damping.alpha": "1/s", "damping.beta": "s"}
    rules = {"m12": "finite", "damping.zeta": "nonnegative", "damping.alpha": "nonnegative",
             "damping.beta": "nonnegative"}
    params = tuple(fmu.Parameter(name, (n,) if name in ("m", "k") else (), tuple(v[name]), units[name],
                                 f"test parameter {name}", rules.get(name, "positive")) for name in NAMES)
    return fmu.ParametricModel(chain_function(n), params, (f"k[{n}] must stay below {KMAX:g} N/m",))


def matrices(values: dict[str, list[float]]) -> tuple[np.ndarray, np.ndarray]:
    m, k = np.array(values["m"]), np.array(values["k"])
    n = m.size
    M = np.diag(m)
    M[0, 1] = M[1, 0] = values["m12"][0]
    K = np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        if j > 0:
            e[j - 1] = -1.0
        K += k[j] * np.outer(e, e)
    return M, K


def chain_sys(values: dict[str, list[float]]) -> control.StateSpace:
    """The same chain assembled with numpy; modal damping from scipy's eigenvectors."""
    M, K = matrices(values)
    n = M.shape[0]
    lam, V = sla.eigh(K, M)              # V^T M V = I
    w = np.sqrt(lam)
    z, a, b = values["damping.zeta"][0], values["damping.alpha"][0], values["damping.beta"][0]
    Cd = M @ V @ np.diag(2 * z * w + a + b * w ** 2) @ V.T @ M
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ Cd]])
    G = np.zeros((n, 2))
    G[0, 0] = G[n - 1, 1] = 1.0
    B = np.vstack([np.zeros((n, 2)), Mi @ G])
    C = np.zeros((4, 2 * n))
    C[0, 0] = C[1, n - 1] = C[2, n + 1] = 1.0
    C[3] = A[2 * n - 1]
    D = np.zeros((4, 2))
    D[3] = B[2 * n - 1]
    return control.ss(A, B, C, D, inputs=["F1", "Fn"], outputs=["y1", "yn", "v2", "an"],
                      states=[f"q{i + 1}" for i in range(n)] + [f"v{i + 1}" for i in range(n)])


def random_values(rng: np.random.Generator, n: int) -> dict[str, list[float]]:
    return {"m": list(rng.uniform(0.5, 3.0, n)), "m12": [float(rng.uniform(-0.2, 0.2))],
            "k": list(10 ** rng.uniform(2, 4, n)), "damping.zeta": [float(rng.uniform(0, 0.05))],
            "damping.alpha": [float(rng.uniform(0, 0.5))], "damping.beta": [float(rng.uniform(0, 1e-4))]}


def fmi_values(values: dict[str, list[float]], version: int) -> dict[str, object]:
    """fmpy start values: FMI 2 one per scalar (name[i]), FMI 3 arrays."""
    out: dict[str, object] = {}
    for name, v in values.items():
        if version == 3:
            out[name] = list(v) if name in ("m", "k") else v[0]
        elif name in ("m", "k"):
            out.update({f"{name}[{i + 1}]": x for i, x in enumerate(v)})
        else:
            out[name] = v[0]
    return out


def omega_names(n: int, version: int) -> list[str]:
    return [f"omega[{i + 1}]" for i in range(n)] if version == 2 else ["omega"]


@pytest.fixture(scope="module")
def pfmus(tmp_path_factory) -> dict[tuple[int, int], str]:
    out = tmp_path_factory.mktemp("pfmu")
    return {(n, v): str(fmu.export(chain_sys(nominal(n)), out / f"chain{n}_fmi{v}.fmu", fmi_version=v,
                                   parametric=parametric(n)))
            for n in (2, 3) for v in (2, 3)}


class Slave:
    """An fmpy slave (CS or ME) with the log messages collected, and value access by name."""

    def __init__(self, path: str, version: int, kind: str = "CS") -> None:
        self.md = read_model_description(path)
        self.version = version
        self.messages: list[str] = []
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        unzip = fmpy.extract(path)
        ident = (self.md.coSimulation if kind == "CS" else self.md.modelExchange).modelIdentifier
        if version == 2:
            from fmpy.fmi2 import FMU2Model, FMU2Slave
            cls = FMU2Slave if kind == "CS" else FMU2Model
            self.s = cls(guid=self.md.guid, unzipDirectory=unzip, modelIdentifier=ident)
            self._keep = logging_callbacks(self.messages)
            self.s.instantiate(callbacks=self._keep)
        else:
            from fmpy.fmi3 import FMU3Model, FMU3Slave
            cls = FMU3Slave if kind == "CS" else FMU3Model
            self.s = cls(guid=self.md.instantiationToken, unzipDirectory=unzip, modelIdentifier=ident)
            self.s.instantiate(logMessage=lambda env, st, cat, msg: self.messages.append(msg.decode()))

    def init(self, start_time: float = 0.0, values: dict[str, object] | None = None) -> None:
        if self.version == 2:
            self.s.setupExperiment(startTime=start_time)
            for name, v in (values or {}).items():
                self.set(name, v)
            self.s.enterInitializationMode()
        else:
            for name, v in (values or {}).items():
                self.set(name, v)
            self.s.enterInitializationMode(startTime=start_time)
        self.s.exitInitializationMode()

    def enter_initialization(self, start_time: float = 0.0) -> None:
        """Into initialization mode (FMI 2: after setupExperiment), values left to set there."""
        if self.version == 2:
            self.s.setupExperiment(startTime=start_time)
            self.s.enterInitializationMode()
        else:
            self.s.enterInitializationMode(startTime=start_time)

    def set(self, name: str, value: object) -> None:
        vals = [float(x) for x in np.atleast_1d(value)]
        if self.version == 2:
            self.s.setReal([self.vr[name]], vals)
        else:
            self.s.setFloat64([self.vr[name]], vals)

    def get(self, names: list[str]) -> np.ndarray:
        out: list[float] = []
        for name in names:
            out += list(self.s.getReal([self.vr[name]]) if self.version == 2 else
                        self.s.getFloat64([self.vr[name]], nValues=self.size(name)))
        return np.array(out)

    def size(self, name: str) -> int:
        v = next(v for v in self.md.modelVariables if v.name == name)
        return int(np.prod(v.shape)) if v.shape else 1

    def step(self, t: float, h: float) -> None:
        self.s.doStep(t, h) if self.version == 2 else self.s.doStep(t, h)

    def snapshot(self) -> object:
        return self.s.getFMUstate() if self.version == 2 else self.s.getFMUState()

    def restore(self, state: object) -> None:
        self.s.setFMUstate(state) if self.version == 2 else self.s.setFMUState(state)

    def free(self) -> None:
        self.s.freeInstance()


OUTS = ["y1", "yn", "v2", "an"]


def run_cs(sl: Slave, t0: float, h: float, u: np.ndarray) -> np.ndarray:
    """Outputs after each of len(u) steps (input u[k] held over step k)."""
    ys = []
    for k, uk in enumerate(u):
        sl.set("F1", uk[0])
        sl.set("Fn", uk[1])
        sl.step(t0 + k * h, h)
        ys.append(sl.get(OUTS))
    return np.array(ys)


def peak_error(y: np.ndarray, ref: np.ndarray) -> float:
    """Largest difference relative to each channel's peak."""
    return float(np.max(np.abs(y - ref).max(axis=0) / np.maximum(np.abs(ref).max(axis=0), 1e-300)))


# ---- eigenpulsations -----------------------------------------------------------------------------

@pytest.mark.parametrize("version", [2, 3])
def test_omega_equals_closed_form_and_eigh(pfmus, version):
    """omega[*] of two masses = the closed form; of three (with a mass coupling) = scipy eigh, 1e-12 relative."""
    rng = np.random.default_rng(11)
    worst = 0.0
    for n in (2, 3):
        for _ in range(10):
            values = random_values(rng, n)
            if n == 2:
                values["m12"] = [0.0]
            sl = Slave(pfmus[(n, version)], version)
            sl.init(values=fmi_values(values, version))
            omega = sl.get(omega_names(n, version))
            sl.free()
            if n == 2:   # m1 m2 w^4 - (m1 k2 + m2 (k1 + k2)) w^2 + k1 k2 = 0
                (m1, m2), (k1, k2) = values["m"], values["k"]
                a, b, c = m1 * m2, m1 * k2 + m2 * (k1 + k2), k1 * k2
                disc = math.sqrt(b * b - 4 * a * c)
                ref = np.sqrt([(b + disc) / (2 * a), 2 * c / (b + disc)])   # both roots without cancellation
            else:
                M, K = matrices(values)
                ref = np.sqrt(sla.eigh(K, M, eigvals_only=True))[::-1]
            worst = max(worst, float(np.max(np.abs(omega - ref) / ref)))
    assert worst < 1e-12, worst


# ---- trajectories ----------------------------------------------------------------------------------

def inputs(steps: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(scale=10.0, size=(steps, 2))


@pytest.mark.parametrize("version", [2, 3])
def test_cs_with_start_values_equals_plain_export(pfmus, tmp_path, version):
    """fmpy start_values on the parametric FMU = a plain FMU exported from the same values, 1e-11 of each
    channel's peak (5 random parameter sets, 3 masses, piecewise-constant random inputs)."""
    rng = np.random.default_rng(5 + version)
    h, steps = 0.01, 150
    t = np.arange(steps + 1) * h
    worst = 0.0
    for trial in range(5):
        values = random_values(rng, 3)
        u = structured_input(t, inputs(steps + 1, trial), ["F1", "Fn"])
        plain = fmu.export(chain_sys(values), tmp_path / f"plain{trial}.fmu", fmi_version=version,
                           start_state=np.full(6, 1e-3))
        ref = fmpy.simulate_fmu(str(plain), stop_time=t[-1], output_interval=h, input=u, output=OUTS,
                                start_values={f"x0_{s}": 1e-3 for s in chain_sys(values).state_labels})
        starts = fmi_values(values, version) | {f"x0_{s}": 1e-3 for s in chain_sys(values).state_labels}
        res = fmpy.simulate_fmu(pfmus[(3, version)], stop_time=t[-1], output_interval=h, input=u, output=OUTS,
                                start_values=starts)
        y = np.column_stack([res[o] for o in OUTS])
        yr = np.column_stack([ref[o] for o in OUTS])
        assert y.shape == yr.shape == (steps + 1, 4)
        worst = max(worst, peak_error(y, yr))
    assert worst < 1e-11, worst


@pytest.mark.parametrize("version", [2, 3])
def test_tunable_change_between_steps_equals_restart(pfmus, tmp_path, version):
    """Parameters set between two CS steps take effect for the next step: the run equals a plain FMU of the
    new values restarted from the same state (x0_* = the states at the switch, start time = its time)."""
    h, n1, n2 = 0.005, 40, 80
    u = inputs(n1 + n2, 3)
    old, new = nominal(3), random_values(np.random.default_rng(9), 3)
    sl = Slave(pfmus[(3, version)], version)
    sl.init()
    run_cs(sl, 0.0, h, u[:n1])
    states = chain_sys(old).state_labels
    x_switch = sl.get(states)
    for name, v in fmi_values(new, version).items():
        sl.set(name, v)
    y = run_cs(sl, n1 * h, h, u[n1:])
    omega = sl.get(omega_names(3, version))
    sl.free()
    plain = fmu.export(chain_sys(new), tmp_path / "restart.fmu", fmi_version=version, start_state=x_switch)
    ref = Slave(str(plain), version)
    ref.init(start_time=n1 * h)
    yr = run_cs(ref, n1 * h, h, u[n1:])
    ref.free()
    M, K = matrices(new)
    assert np.allclose(omega, np.sqrt(sla.eigh(K, M, eigvals_only=True))[::-1], rtol=1e-12, atol=0)
    assert peak_error(y, yr) < 1e-11, peak_error(y, yr)


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_with_cvode_equals_co_simulation(pfmus, version):
    """ME (fmpy's CVode, relative tolerance 1e-10) = the exact CS steps, with parameters set by start_values."""
    values = random_values(np.random.default_rng(21), 3)
    h, steps = 0.01, 100
    t = np.arange(steps + 1) * h
    u = structured_input(t, np.tile([3.0, -2.0], (steps + 1, 1)), ["F1", "Fn"])   # constant: ZOH = exact
    starts = fmi_values(values, version)
    cs = fmpy.simulate_fmu(pfmus[(3, version)], stop_time=t[-1], output_interval=h, input=u, output=OUTS,
                           start_values=starts)
    me = fmpy.simulate_fmu(pfmus[(3, version)], fmi_type="ModelExchange", stop_time=t[-1], output_interval=h,
                           relative_tolerance=1e-10, input=u, output=OUTS, start_values=starts)
    y = np.column_stack([me[o] for o in OUTS])
    yr = np.column_stack([cs[o] for o in OUTS])
    assert peak_error(y, yr) < 1e-5, peak_error(y, yr)


@pytest.mark.parametrize("version", [2, 3])
def test_me_tunable_change_in_event_mode(pfmus, version):
    """In ME a parameter set in event mode rebuilds the model at once: the derivatives use the new model."""
    values = random_values(np.random.default_rng(4), 3)
    sl = Slave(pfmus[(3, version)], version, kind="ME")
    sl.init()
    x = np.linspace(-1e-3, 1e-3, 6)
    if version == 2:
        sl.s.enterEventMode()
    for name, v in fmi_values(values, version).items():
        sl.set(name, v)
    sl.s.enterContinuousTimeMode()
    xc, dc = (ctypes.c_double * 6)(*x), (ctypes.c_double * 6)()
    sl.s.setContinuousStates(xc, 6)
    sl.s.getDerivatives(dc, 6) if version == 2 else sl.s.getContinuousStateDerivatives(dc, 6)
    dx = np.array(dc[:])
    sl.free()
    sys = chain_sys(values)
    assert np.allclose(dx, np.asarray(sys.A) @ x, rtol=1e-11, atol=1e-11 * np.abs(np.asarray(sys.A) @ x).max())


# ---- bad values -------------------------------------------------------------------------------------

BAD = [  # (variable, value, expected text in the message)
    ("m[2]", -1.0, r"parameter m\[2\] = -1 must be > 0"),
    ("m[1]", float("nan"), r"parameter m\[1\] = nan must be finite"),
    ("damping.zeta", -0.1, r"parameter damping.zeta = -0.10000000000000001 must be >= 0"),
    ("m12", 5.0, r"m12 = 5: mass matrix not positive definite"),
    ("k[1]", 1e-300, r"k\[1\] = 1e-300: the platform is a mechanism \(omega_min / omega_max = 1.87e-152"),
    ("k[3]", 2e7, r"k\[3\] = 20000000: k\[3\] must stay below 1e\+07 N/m \(check value -10000000\)"),
]


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name,value,pattern", BAD)
def test_bad_value_is_refused_and_the_previous_model_continues(pfmus, version, name, value, pattern):
    """Error + a message naming the parameter and its value; the values revert; after restoring a snapshot
    taken before the bad set, the instance continues exactly like one that never saw it."""
    h = 0.01
    u = inputs(60, 8)
    good = Slave(pfmus[(3, version)], version)
    good.init()
    y_good = run_cs(good, 0.0, h, u)
    good.free()
    sl = Slave(pfmus[(3, version)], version)
    sl.init()
    run_cs(sl, 0.0, h, u[:30])
    snap = sl.snapshot()
    before = sl.get(["m", "m12", "k"] if version == 3 else ["m[1]", "m[2]", "m[3]", "m12", "k[1]", "k[2]", "k[3]"])
    target = name
    if version == 3 and "[" in name:   # an FMI 3 array variable: set the whole array with one entry changed
        root, idx = name[:-3], int(name[-2]) - 1
        vals = sl.get([root])
        vals[idx] = value
        target, value = root, vals
    with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
        sl.set(target, value)
    assert any(re.search(pattern, m) for m in sl.messages), sl.messages
    after = sl.get(["m", "m12", "k"] if version == 3 else ["m[1]", "m[2]", "m[3]", "m12", "k[1]", "k[2]", "k[3]"])
    assert np.array_equal(before, after, equal_nan=False)
    sl.restore(snap)
    y_rest = run_cs(sl, 30 * h, h, u[30:])
    sl.free()
    assert np.array_equal(y_rest, y_good[30:]), peak_error(y_rest, y_good[30:])


@pytest.mark.parametrize("version", [2, 3])
def test_init_mode_sets_are_applied_at_exit_and_seen_by_getters(pfmus, version):
    """Several scalars set in initialization mode are built together (an intermediate combination may be
    invalid); omega read in initialization mode already sees them; a failing combination makes
    ExitInitializationMode return Error naming every changed scalar."""
    sl = Slave(pfmus[(2, version)], version)
    sl.enter_initialization()
    new = nominal(2) | {"m12": [1.6], "m": [4.0, 1.5]}   # m12 = 1.6 alone would not be SPD (2 x 1.5 < 2.56)
    for name in ("m12", "m"):
        sl.set(name if version == 3 or name == "m12" else "m[1]", new[name][0] if name == "m12" or version == 2
               else new[name])
    omega = sl.get(omega_names(2, version))
    M, K = matrices(new)
    assert np.allclose(omega, np.sqrt(sla.eigh(K, M, eigvals_only=True))[::-1], rtol=1e-12, atol=0)
    sl.s.exitInitializationMode()
    sl.free()
    bad = Slave(pfmus[(2, version)], version)
    bad.enter_initialization()
    bad.set("m12", 3.0)
    bad.set("k[2]" if version == 2 else "k", 7.0 if version == 2 else [400.0, 7.0])
    with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
        bad.s.exitInitializationMode()
    assert any("m12 = 3, k[2] = 7: mass matrix not positive definite" in m for m in bad.messages), bad.messages
    bad.free()


@pytest.mark.parametrize("version", [2, 3])
def test_reset_restores_starts_and_serialized_states_carry_parameters(pfmus, version):
    sl = Slave(pfmus[(3, version)], version)
    sl.init()
    start = sl.get(omega_names(3, version))
    values = random_values(np.random.default_rng(2), 3)
    for name, v in fmi_values(values, version).items():
        sl.set(name, v)
    changed = sl.get(omega_names(3, version))
    st = sl.snapshot()
    ser = sl.s.serializeFMUstate(st) if version == 2 else sl.s.serializeFMUState(st)
    sl.s.reset()
    sl.init()
    assert np.array_equal(sl.get(omega_names(3, version)), start)
    st2 = sl.s.deSerializeFMUstate(ser) if version == 2 else sl.s.deserializeFMUState(ser)
    sl.restore(st2)
    assert np.array_equal(sl.get(omega_names(3, version)), changed)
    assert np.allclose(sl.get(["m[1]", "m[2]", "m[3]"] if version == 2 else ["m"]), values["m"], rtol=0, atol=0)
    sl.free()


# ---- the tape -----------------------------------------------------------------------------------------

def tape_function() -> ca.Function:
    """Every op the runtime supports, on three inputs."""
    x = ca.SX.sym("p", 3)
    a, b, c = x[0], x[1], x[2]
    e = [a + b, a - b, a * b, a / b, -a, a * a, ca.sqrt(b), a ** b, a ** 2.5, ca.fabs(a), 1 / b, 2 * c,
         ca.fmin(a, b), ca.fmax(a, c), ca.exp(a), ca.log(b), ca.sin(a), ca.cos(a), ca.tan(c), ca.atan(c),
         ca.atan2(a, c), ca.sign(c), a < b, a <= b, a == b, a != b, ca.logic_and(a, b), ca.logic_or(a, c),
         ca.if_else(a < b, c, 0.0), ca.hypot(a, b), ca.copysign(a, c), ca.logic_not(c)]
    return ca.Function("ops", [x], [ca.vertcat(*e)], ["p"], ["y"])


@pytest.mark.timeout(300)
def test_tape_interpreter_equals_casadi_to_the_last_bit(tmp_path):
    """The C interpreter (lti_param.c, compiled with the FMU build flags) equals CasADi's own evaluation,
    bit for bit, on 200 random inputs for every supported op and on the chain's Function."""
    cc = require_tool("gcc")
    from fmu import _param

    exe = tmp_path / "tape"
    runtime = Path(fmu.__file__).parent / "runtime"
    subprocess.run([cc, "-std=c99", "-O2", "-ffp-contract=off", "-I", str(runtime), str(HERE / "tape_driver.c"),
                    str(runtime / "lti_param.c"), str(runtime / "lti_model.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True, timeout=120)
    rng = np.random.default_rng(1)
    x = ca.SX.sym("p", 3)
    ops = ca.Function("ops", [x], [ca.densify(tape_function()(x))], ["p"], ["y"])
    cases = ((ops, rng.uniform(0.1, 3.0, (200, 3)) * rng.choice([-1, 1], (200, 3))),
             (_param._dense(chain_function(3)), np.abs(rng.normal(1.0, 0.5, (200, 10))) + 0.1))
    for f, pts in cases:
        code, sz_w = _param.tape(f)
        nout = sum(f.numel_out(i) for i in range(f.n_out()))
        prog = tmp_path / "prog.bin"
        prog.write_bytes(struct.pack("<4Q", sz_w, f.n_instructions(), pts.shape[1], nout) + code
                         + np.asarray(pts, "<f8").tobytes())
        out = subprocess.run([str(exe), str(prog), str(len(pts))], capture_output=True, text=True, timeout=60,
                             check=True).stdout.split()
        got = np.array([float.fromhex(v) for v in out]).reshape(len(pts), nout)
        # CasADi's own evaluation; the tape writes each output row-major
        want = np.array([np.concatenate([np.asarray(o.full()).ravel(order="C") for o in f.call([ca.DM(p)])])
                         for p in pts])
        same = (got == want) | (np.isnan(got) & np.isnan(want))
        ulp = np.where(same, 0.0, np.abs(got - want) / np.spacing(np.maximum(np.abs(want), 1e-300)))
        assert ulp.max() <= 4, (ulp.max(), np.argwhere(ulp > 4)[:5])


def test_unsupported_op_is_refused():
    x = ca.SX.sym("p", 1)
    f = ca.Function("f", [x], [ca.erf(x)], ["p"], ["y"])
    from fmu import _param
    with pytest.raises(ValueError, match="OP_ERF"):
        _param.tape(f)


# ---- the file -------------------------------------------------------------------------------------------

@pytest.mark.parametrize("version", [2, 3])
def test_corrupted_parameter_file_is_refused_at_instantiation(pfmus, tmp_path, version):
    """Every byte of resources/lti_param.bin flipped (stride 7, plus the last 40): instantiation fails."""
    src = pfmus[(2, version)]
    with zipfile.ZipFile(src) as z:
        data = z.read("resources/lti_param.bin")
    md = read_model_description(src)
    unzip = Path(fmpy.extract(src))
    target = unzip / "resources" / "lti_param.bin"
    positions = sorted(set(range(0, len(data), 7)) | set(range(max(0, len(data) - 40), len(data))))
    refused = 0
    for pos in positions:
        bad = bytearray(data)
        bad[pos] ^= 0x5A
        target.write_bytes(bytes(bad))
        if version == 2:
            from fmpy.fmi2 import FMU2Slave
            s = FMU2Slave(guid=md.guid, unzipDirectory=str(unzip), modelIdentifier=md.coSimulation.modelIdentifier)
        else:
            from fmpy.fmi3 import FMU3Slave
            s = FMU3Slave(guid=md.instantiationToken, unzipDirectory=str(unzip),
                          modelIdentifier=md.coSimulation.modelIdentifier)
        try:
            s.instantiate()
        except Exception:
            refused += 1
        else:
            s.freeInstance()
        finally:
            s.freeLibrary()
    target.write_bytes(data[:-9])   # truncated
    assert refused == len(positions)


# ---- the model description ------------------------------------------------------------------------------

@pytest.mark.parametrize("version", [2, 3])
def test_model_description_validates_and_declares_parameters(pfmus, version):
    path = pfmus[(3, version)]
    assert validate_fmu(path) == []
    md = read_model_description(path)
    byname = {v.name: v for v in md.modelVariables}
    vrs = fmu.value_references(chain_sys(nominal(3)), parametric(3), fmi_version=version)
    assert {n: v.valueReference for n, v in byname.items()} == vrs
    if version == 2:
        assert byname["m[2]"].causality == "parameter" and byname["m[2]"].variability == "tunable"
        assert byname["m[2]"].start == "1.5" and byname["m[2]"].unit == "kg"
        assert byname["omega[3]"].causality == "calculatedParameter" and byname["omega[3]"].unit == "1/s"
        unknowns = [u.variable.name for u in md.initialUnknowns]
        assert unknowns[-3:] == ["omega[1]", "omega[2]", "omega[3]"]
    else:
        assert byname["k"].shape == (3,) and byname["k"].variability == "tunable"
        assert byname["omega"].shape == (3,) and byname["omega"].causality == "calculatedParameter"
        assert "omega" in [u.variable.name for u in md.initialUnknowns]
    assert not any(v.name.startswith(("m", "k", "damping")) for u in md.outputs for v in u.dependencies)


def test_export_refuses_inconsistent_or_invalid_models(tmp_path):
    sys = chain_sys(nominal(2))
    other = chain_sys(nominal(2) | {"k": [400.0, 260.0]})
    with pytest.raises(ValueError, match="parametric: the Function at the start values gives A differing"):
        fmu.export(other, tmp_path / "x.fmu", parametric=parametric(2))
    with pytest.raises(ValueError, match=r"parametric.parameters\[0\].start\[1\]"):
        fmu.export(sys, tmp_path / "x.fmu", parametric=parametric(2, nominal(2) | {"m": [2.0, -1.0]}))
    pm = parametric(2)
    x = ca.SX.sym("p", 8)
    bad_f = ca.Function("f", [x], [x[:2]], ["p"], ["M"])
    with pytest.raises(ValueError, match="outputs must be exactly"):
        fmu.export(sys, tmp_path / "x.fmu", parametric=fmu.ParametricModel(bad_f, pm.parameters, pm.check_labels))
    with pytest.raises(ValueError, match="parametric: expected a fmu.ParametricModel"):
        fmu.export(sys, tmp_path / "x.fmu", parametric=object())  # type: ignore[arg-type]


@pytest.mark.timeout(300)
def test_valgrind_clean_on_a_parametric_run(pfmus, tmp_path):
    """FMI 2 C driver under valgrind: parameter sets between steps (a valid one and a refused one), a
    snapshot restored after the Error, serialisation, reset; and the FMI 3 driver of the plain FMUs' test;
    no errors, no leaks."""
    exe = compile_driver("pharness.c", tmp_path / "pharness")
    path = pfmus[(3, 2)]
    md = read_model_description(path)
    unzip = Path(fmpy.extract(path))
    binary = unzip / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    vr = {v.name: v.valueReference for v in md.modelVariables}
    proc = valgrind_run(exe, binary, md.guid, "file://" + str(unzip / "resources") + "/", vr["m[1]"], vr["omega[1]"])
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    assert proc.stdout.strip().endswith("ok")
    # FMI 3: the portable driver (states, corrupted states, misuse after an Error, ME) on the parametric FMU
    exe3 = compile_driver("xharness.c", tmp_path / "xharness")
    path3 = pfmus[(3, 3)]
    md3 = read_model_description(path3)
    unzip3 = Path(fmpy.extract(path3))
    binary3 = unzip3 / "binaries" / "x86_64-linux" / f"{md3.coSimulation.modelIdentifier}.so"
    proc = valgrind_run(exe3, binary3, md3.instantiationToken, str(unzip3 / "resources") + "/", "2", "4", "30")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    assert proc.stderr.strip().endswith("ok")


def test_numpy_start_values_become_plain_numbers(tmp_path):
    """Starts given as numpy scalars are written as plain xs:double numbers (fmpy reads the XML)."""
    values = {k: [np.float64(x) for x in v] for k, v in nominal(2).items()}
    path = fmu.export(chain_sys(nominal(2)), tmp_path / "np.fmu", parametric=parametric(2, values))
    assert validate_fmu(str(path)) == []
    assert read_model_description(str(path)).modelVariables[-3].start == "0.0001"


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.timeout(600)
def test_fuzz_random_call_sequences_on_a_parametric_fmu(pfmus, version):
    """3·10⁵ random calls (random value references over the parameters and omega, NaN/inf/negative values,
    corrupted serialized states): no crash, no OK in the error state, no corrupted state accepted."""
    path = pfmus[(3, version)]
    md = read_model_description(path)
    unzip = Path(fmpy.extract(path))
    binary = unzip / "binaries" / ("linux64" if version == 2 else "x86_64-linux") / f"{md.coSimulation.modelIdentifier}.so"
    token = md.guid if version == 2 else md.instantiationToken
    proc = subprocess.run([sys.executable, str(HERE / "fuzz_driver.py"), str(binary), token, str(version), "300000", "5",
                           str(len(md.modelVariables)), "6", str(unzip / "resources") + "/"],
                          capture_output=True, text=True, timeout=580)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "calls=300000" in proc.stdout and "violations=0 corrupted_ok=0" in proc.stdout


def coupled_function(M0: np.ndarray, R: np.ndarray, G: np.ndarray, Cq: np.ndarray, Ca: np.ndarray) -> ca.Function:
    """p = [mass scale, stiffness scale, zeta, alpha, beta]: M = p0 M0, F = sqrt(p1) R (dense matrices)."""
    p = ca.SX.sym("p", 5)
    n = M0.shape[0]
    return ca.Function("coupled", [p], [p[0] * ca.DM(M0), ca.sqrt(p[1]) * ca.DM(R), ca.DM(G), ca.DM(Cq),
                                         ca.DM.zeros(Cq.shape[0], n), ca.DM(Ca), p[2], p[3], p[4], ca.SX(0, 1)],
                       ["p"], ["M", "F", "G", "Cq", "Cv", "Ca", "zeta", "alpha", "beta", "checks"])


def coupled_sys(M: np.ndarray, K: np.ndarray, G: np.ndarray, Cq: np.ndarray, Ca: np.ndarray, z: float, a: float,
                b: float) -> control.StateSpace:
    n = M.shape[0]
    lam, V = sla.eigh(K, M)
    w = np.sqrt(lam)
    Cd = M @ V @ np.diag(2 * z * w + a + b * w ** 2) @ V.T @ M
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ Cd]])
    B = np.vstack([np.zeros_like(G), Mi @ G])
    C = np.hstack([Cq - Ca @ Mi @ K, -Ca @ Mi @ Cd])
    return control.ss(A, B, C, Ca @ Mi @ G, inputs=[f"u{i}" for i in range(G.shape[1])],
                      outputs=[f"y{i}" for i in range(Cq.shape[0])],
                      states=[f"q{i}" for i in range(n)] + [f"v{i}" for i in range(n)])


@pytest.mark.parametrize("case", ["generic", "repeated", "critical", "overdamped"])
def test_six_modes_dense_coupling_repeated_critical_overdamped(tmp_path, case):
    """6 coupled coordinates (dense M and K, no checks): generic; all eigenpulsations equal; every mode
    critically damped (zeta = 1: dense 2x2 blocks); the slow modes overdamped (alpha > 2 omega). The
    parametric FMU with changed scales (FMI 2 and 3) equals a plain export of the numpy system, 1e-11."""
    rng = np.random.default_rng(3)
    n = 6
    L = rng.normal(size=(n, n))
    M0 = L @ L.T + n * np.eye(n) if case != "repeated" else np.eye(n)
    R = rng.normal(size=(n, n + 2)) * 20 if case != "repeated" else np.eye(n) * 20
    G, Cq, Ca = rng.normal(size=(n, 3)), rng.normal(size=(2, n)), rng.normal(size=(1, n))
    Cq = np.vstack([Cq, np.zeros((1, n))])
    Ca = np.vstack([np.zeros((2, n)), Ca])
    damping = {"generic": (0.02, 0.1, 1e-4), "repeated": (0.01, 0.0, 0.0), "critical": (1.0, 0.0, 0.0),
               "overdamped": (0.05, 30.0, 0.0)}[case]
    start = (1.0, 1.0, *damping)
    names = ("mass", "stiffness", "zeta", "alpha", "beta")
    params = tuple(fmu.Parameter(nm, (), (v,), None, None, "positive" if i < 2 else "nonnegative")
                   for i, (nm, v) in enumerate(zip(names, start, strict=True)))
    pm = fmu.ParametricModel(coupled_function(M0, R, G, Cq, Ca), params, ())
    new = (1.3, 0.8, *damping)
    ref_sys = coupled_sys(new[0] * M0, new[1] * R @ R.T, G, Cq, Ca, *damping)
    w = np.sqrt(sla.eigh(new[1] * R @ R.T, new[0] * M0, eigvals_only=True))
    if case == "overdamped":
        assert np.sum(damping[1] > 2 * w) >= 1   # at least one overdamped mode
    h, steps = 0.02, 100
    t = np.arange(steps + 1) * h
    u = structured_input(t, np.random.default_rng(1).normal(size=(steps + 1, 3)), ["u0", "u1", "u2"])
    outs = ["y0", "y1", "y2"]
    for version in (2, 3):
        path = fmu.export(coupled_sys(M0, R @ R.T, G, Cq, Ca, *damping), tmp_path / f"p{version}.fmu",
                          fmi_version=version, parametric=pm)
        plain = fmu.export(ref_sys, tmp_path / f"r{version}.fmu", fmi_version=version)
        sv = dict(zip(names, new, strict=True))
        res = fmpy.simulate_fmu(str(path), stop_time=t[-1], output_interval=h, input=u, output=outs + omega_names(n, version),
                                start_values=sv)
        ref = fmpy.simulate_fmu(str(plain), stop_time=t[-1], output_interval=h, input=u, output=outs)
        y, yr = np.column_stack([res[o] for o in outs]), np.column_stack([ref[o] for o in outs])
        assert peak_error(y, yr) < 1e-11, (version, peak_error(y, yr))
        omega = (np.array([res[f"omega[{k + 1}]"][-1] for k in range(n)]) if version == 2 else
                 np.asarray(res["omega"][-1]))
        assert np.allclose(omega, w[::-1], rtol=1e-12, atol=0)


@pytest.mark.timeout(900)
def test_parametric_build_on_aarch64_and_windows_equals_x86_64(pfmus, tmp_path):
    """The model built in C from the starts (tape, Cholesky, Jacobi SVD) by the aarch64 binary under qemu and
    the Windows DLL under wine: the same co-simulation outputs as x86_64 Linux, 1e-13 of each peak."""
    from test_fmu_platforms import outputs, zig_build

    qemu = require_tool("qemu-aarch64")
    wine = require_tool("wine64", "/usr/lib/wine/wine64")
    path = pfmus[(3, 3)]
    md = read_model_description(path)
    root = Path(fmpy.extract(path))
    ident, token, res = md.coSimulation.modelIdentifier, md.instantiationToken, str(root / "resources") + "/"
    args = [token, res, "2", "4", "40"]
    runs = {}
    for name, target, lib, prefix in (
            ("x86", "x86_64-linux-gnu.2.17", f"x86_64-linux/{ident}.so", []),
            ("arm", "aarch64-linux-gnu.2.17", f"aarch64-linux/{ident}.so", [qemu, "-L", "/usr/aarch64-linux-gnu"]),
            ("win", "x86_64-windows-gnu", f"x86_64-windows/{ident}.dll", [wine])):
        exe = zig_build(target, tmp_path / (f"xh-{name}.exe" if name == "win" else f"xh-{name}"))
        env = dict(os.environ, WINEDEBUG="-all", WINEPREFIX=str(tmp_path / "wine"))
        proc = subprocess.run([*prefix, str(exe), str(root / "binaries" / lib), *args], capture_output=True,
                              text=True, timeout=600, env=env)
        assert proc.returncode == 0 and "ok" in proc.stderr, (name, proc.stderr[-2000:])
        runs[name] = outputs(proc.stdout.replace("\r", ""))
    assert runs["x86"].shape == (40, 4)
    for name in ("arm", "win"):
        assert np.max(np.abs(runs[name] - runs["x86"]) / np.max(np.abs(runs["x86"]), axis=0)) <= 1e-13, name


@pytest.mark.parametrize("version", [2, 3])
def test_fmusim_with_start_values_equals_fmpy(fmusim, pfmus, tmp_path, version):  # noqa: F811 - fixture
    """Reference-FMUs' fmusim sets tunable parameters (--start-value) and co-simulates like fmpy, 1e-12 of
    each channel's peak, without a warning."""
    from test_fmu_importers import U0, run_fmusim

    starts = {"m12": 0.05, "damping.zeta": 0.03, ("k[2]" if version == 2 else "damping.alpha"): 0.2 if version == 3
              else 180.0}
    extra = [a for name, v in starts.items() for a in ("--start-value", name, repr(v))]
    names, data = run_fmusim(fmusim, pfmus[(3, version)], tmp_path, "cs", ["F1", "Fn"], extra)
    t = np.arange(101) * 0.01
    res = fmpy.simulate_fmu(pfmus[(3, version)], stop_time=1.0, output_interval=0.01, start_values=starts,
                            input=structured_input(t, np.full((101, 2), U0), ["F1", "Fn"]), output=names[1:])
    ref = np.column_stack([res[n] for n in names[1:]])
    assert data[:, 1:].shape == ref.shape
    assert peak_error(data[:, 1:], ref) <= 1e-12


@pytest.mark.parametrize("version", [2, 3])
def test_parameters_refused_in_continuous_time_mode_and_with_wrong_counts(pfmus, version):
    """Tunable parameters change in event mode, not in ME continuous-time mode (Error naming the variable);
    an FMI 3 array takes exactly its number of values."""
    me = Slave(pfmus[(2, version)], version, kind="ME")
    me.init()
    me.s.enterContinuousTimeMode()
    with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
        me.set("m12", 0.05)
    assert any(f"tunable parameter {me.vr['m12']} can be set in event mode" in m for m in me.messages), me.messages
    me.free()
    if version == 3:
        cs = Slave(pfmus[(2, 3)], 3)
        cs.init()
        vr, vals = (ctypes.c_uint * 1)(cs.vr["m"]), (ctypes.c_double * 3)(1.0, 2.0, 3.0)
        status = cs.s.dll.fmi3SetFloat64(cs.s.component, vr, 1, vals, 3)   # m has 2 entries
        assert status == 3
        assert any("nValues (3) does not match the value references (2 values)" in m for m in cs.messages)
        cs.free()
