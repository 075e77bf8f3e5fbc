"""The parametric contract's optional feedthrough ``D0`` (D = D0 + Ca M⁻¹ G) and models without modes (n = 0).

Truths: a plain (non-parametric) ``fmu.export`` of the python-control system assembled with numpy from the
same values (``tests/fmu/test_fmu_parametric.py``'s chain, its D plus D0), numpy's ``D @ u`` for a static
gain, valgrind on the FMI 3 driver for the n = 0 runtime paths.
"""
from __future__ import annotations

import struct
import zipfile
import zlib
from pathlib import Path

import casadi as ca
import control
import fmpy
import numpy as np
import pytest
from _tools import compile_driver, valgrind_run
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from test_fmu_parametric import Slave, chain_function, chain_sys, fmi_values, nominal, parametric, peak_error

import fmu

# ---- D0 on a model with modes -----------------------------------------------------------------------

def chain_with_d0(n: int) -> ca.Function:
    """The test chain plus D0 (4 x 2): D0[0, 1] = 0.3 m12 (a parameter-dependent entry), D0[2, 0] = 0.05."""
    f = chain_function(n)
    p = ca.SX.sym("p", f.size1_in(0))
    outs = f(p=p)
    D0 = ca.SX(4, 2)
    D0[0, 1] = 0.3 * p[n]
    D0[2, 0] = 0.05
    names = list(f.name_out())
    return ca.Function("chain_d0", [p], [outs[k] for k in names] + [D0], ["p"], names + ["D0"])


def d0_of(values: dict[str, list[float]]) -> np.ndarray:
    D0 = np.zeros((4, 2))
    D0[0, 1] = 0.3 * values["m12"][0]
    D0[2, 0] = 0.05
    return D0


def sys_with_d0(values: dict[str, list[float]]) -> control.StateSpace:
    s = chain_sys(values)
    return control.ss(s.A, s.B, s.C, np.asarray(s.D) + d0_of(values), inputs=s.input_labels,
                      outputs=s.output_labels, states=s.state_labels)


def with_d0(n: int) -> fmu.ParametricModel:
    pm = parametric(n)
    return fmu.ParametricModel(chain_with_d0(n), pm.parameters, pm.check_labels)


@pytest.mark.parametrize("version", [2, 3])
def test_d0_adds_to_the_feedthrough_like_the_plain_fmu(version, tmp_path):
    """Random parameter sets through start values: the parametric FMU with D0 equals a plain FMU of
    the numpy system with D + D0 to 1e-11 of each channel's peak; y1 depends on Fn through D0 only."""
    n = 3
    path = fmu.export(sys_with_d0(nominal(n)), tmp_path / "p.fmu", fmi_version=version, parametric=with_d0(n))
    assert validate_fmu(str(path)) == []
    rng = np.random.default_rng(11)
    u = rng.normal(size=(40, 2))
    h = 1e-3
    worst = 0.0
    for trial in range(5):
        values = {k: list(v) for k, v in nominal(n).items()}
        values["m"] = list(rng.uniform(0.8, 2.5, n))
        values["m12"] = [float(rng.uniform(-0.2, 0.2))]
        plain = fmu.export(sys_with_d0(values), tmp_path / f"plain{trial}.fmu", fmi_version=version)
        runs = []
        for file, start in ((path, fmi_values(values, version)), (plain, {})):
            sl = Slave(str(file), version)
            sl.init(values=start)
            ys = []
            for k, uk in enumerate(u):
                sl.set("F1", uk[0])
                sl.set("Fn", uk[1])
                sl.step(k * h, h)
                ys.append(sl.get(["y1", "yn", "v2", "an"]))
            sl.free()
            runs.append(np.array(ys))
        worst = max(worst, peak_error(runs[0], runs[1]))
    print(f"D0 chain FMI {version}: {worst:.3g} of the peak")
    assert worst < 1e-11, worst
    if version == 2:
        md = read_model_description(str(path))
        deps = {o.variable.name: {d.name for d in o.dependencies} for o in md.outputs}
        assert "Fn" in deps["y1"] and "F1" not in deps["y1"]    # D0[0, 1] only: Cq reads q1, no Ca
        assert "F1" in deps["v2"]                               # D0[2, 0]


def test_d0_wrong_shape_is_refused(tmp_path):
    f = chain_function(2)
    p = ca.SX.sym("p", f.size1_in(0))
    outs = f(p=p)
    names = list(f.name_out())
    bad = ca.Function("bad", [p], [outs[k] for k in names] + [ca.SX(2, 4)], ["p"], names + ["D0"])
    pm = parametric(2)
    with pytest.raises(ValueError, match="output 'D0' must be 4 x 2"):
        fmu.export(chain_sys(nominal(2)), tmp_path / "x.fmu", parametric=fmu.ParametricModel(bad, pm.parameters, pm.check_labels))


# ---- n = 0: a static gain ---------------------------------------------------------------------------

def gain_model(D: np.ndarray, rule: str = "finite") -> fmu.ParametricModel:
    ny, nu = D.shape
    p = ca.SX.sym("p", ny * nu)
    z = ca.SX.zeros(1, 1)
    D0 = ca.reshape(p, nu, ny).T
    outs = [ca.SX(0, 0), ca.SX(0, 0), ca.SX(0, nu), ca.SX(ny, 0), ca.SX(ny, 0), ca.SX(ny, 0), z, z, z,
            ca.vertcat(1.0 / (1.0 + p[0] * p[0])), D0]
    f = ca.Function("gain", [p], outs, ["p"], ["M", "F", "G", "Cq", "Cv", "Ca", "zeta", "alpha", "beta", "checks",
                                             "D0"])
    params = tuple(fmu.Parameter(f"g[{i + 1},{j + 1}]", (), (float(D[i, j]),), "N/m", None, rule)
                   for i in range(ny) for j in range(nu))
    return fmu.ParametricModel(f, params, ("g[1,1] is too large",))


D_NOM = np.array([[1.0, -2.0], [0.5, 3.0], [-4.0, 0.25]])


@pytest.mark.parametrize("version", [2, 3])
def test_static_gain_without_modes(version, tmp_path):
    """n = 0: no omega, y = D0 u with the parameters' values (start values, then set between steps);
    a value making D0 non-finite (check 1/(1+g11²) -> 0 as g11 -> inf is finite; inf itself is refused)."""
    K = control.ss([], [], [], D_NOM, inputs=["a", "b"], outputs=["x", "y", "z"])
    path = fmu.export(K, tmp_path / "g.fmu", fmi_version=version, units={"a": "m", "b": "m", "x": "N", "y": "N",
                                                                         "z": "N"}, parametric=gain_model(D_NOM))
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert not [v for v in md.modelVariables if v.name.startswith("omega")]
    D_new = D_NOM * np.array([[2.0, 1.0], [1.0, -1.0], [0.5, 1.0]])
    names = [f"g[{i + 1},{j + 1}]" for i in range(3) for j in range(2)]
    sl = Slave(str(path), version)
    sl.init(values={n: float(v) for n, v in zip(names, D_new.ravel(), strict=True)})
    u = np.array([0.7, -1.3])
    sl.set("a", u[0])
    sl.set("b", u[1])
    sl.step(0.0, 1e-3)
    assert np.array_equal(sl.get(["x", "y", "z"]), D_new @ u)
    sl.set("g[3,2]", 10.0)
    D_new[2, 1] = 10.0
    sl.step(1e-3, 1e-3)
    assert np.array_equal(sl.get(["x", "y", "z"]), D_new @ u)
    with pytest.raises(Exception):  # noqa: B017 - fmpy's FMICallException: the Error status of SetReal
        sl.set("g[1,2]", float("nan"))
    assert any("g[1,2]" in m for m in sl.messages), sl.messages
    assert sl.get(["g[1,2]"])[0] == D_new[0, 1]
    sl.free()


def test_static_gain_start_values_must_match_sys(tmp_path):
    K = control.ss([], [], [], D_NOM * 1.5, inputs=["a", "b"], outputs=["x", "y", "z"])
    with pytest.raises(ValueError, match="gives D differing"):
        fmu.export(K, tmp_path / "g.fmu", parametric=gain_model(D_NOM))


@pytest.mark.timeout(300)
def test_valgrind_clean_on_a_static_gain(tmp_path):
    """The FMI 3 driver (states, corrupted states, misuse after an Error, ME) on an n = 0 parametric FMU."""
    exe = compile_driver("xharness.c", tmp_path / "xharness")
    K = control.ss([], [], [], D_NOM, inputs=["a", "b"], outputs=["x", "y", "z"])
    path = fmu.export(K, tmp_path / "g3.fmu", fmi_version=3, parametric=gain_model(D_NOM))
    md = read_model_description(str(path))
    unzip = Path(fmpy.extract(str(path)))
    binary = unzip / "binaries" / "x86_64-linux" / f"{md.coSimulation.modelIdentifier}.so"
    proc = valgrind_run(exe, binary, md.instantiationToken, str(unzip / "resources") + "/", "2", "3", "10")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    assert proc.stderr.strip().endswith("ok")


# ---- file format versions ---------------------------------------------------------------------------

def as_format(data: bytes, version: int) -> bytes:
    """``lti_param.bin`` rewritten as ``version``: for 1, the OUTPUT instructions into the D0 slots (the last
    ny*nu, all zero here) dropped and ``ninstr`` fixed; the CRC recomputed (zlib's, as the runtime's)."""
    head = list(struct.unpack("<9Q", data[16:88]))
    n, nu, ny, r, nc, np_, nvar, sz_w, ninstr = head
    nout2 = n * n + n * r + n * nu + 3 * ny * n + 3 + nc + ny * nu
    start = 104 + 8 * (2 * np_ + 2 * nvar)
    code = [data[start + 32 * i:start + 32 * (i + 1)] for i in range(ninstr)]
    rest = data[start + 32 * ninstr:-8]
    if version == 1:
        keep = [c for c in code if not (struct.unpack("<4Q", c)[0] == 3 and struct.unpack("<4Q", c)[1]
                                        >= nout2 - ny * nu)]
        assert len(keep) == ninstr - ny * nu
        head[8] = len(keep)
        code = keep
    body = b"LTIPARAM" + struct.pack("<Q", version) + struct.pack("<9Q", *head) + data[88:start] + b"".join(code) + rest
    return body + struct.pack("<Q", zlib.crc32(body))


def test_format_1_files_are_still_read_and_unknown_versions_refused(tmp_path, capfd):
    """A format-1 file (no D0 slots, what earlier exports wrote) builds the same model as the format-2
    original (outputs bit for bit); format 3 fails the instantiation with 'unsupported parameter file version'."""
    n = 3
    path = fmu.export(chain_sys(nominal(n)), tmp_path / "c.fmu", fmi_version=2, parametric=parametric(n))
    with zipfile.ZipFile(path) as z:
        data = z.read("resources/lti_param.bin")
    assert struct.unpack("<Q", data[8:16])[0] == 2
    unzip = Path(fmpy.extract(str(path)))
    target = unzip / "resources" / "lti_param.bin"
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}

    def run() -> np.ndarray:
        from fmpy.fmi2 import FMU2Slave
        s = FMU2Slave(guid=md.guid, unzipDirectory=str(unzip), modelIdentifier=md.coSimulation.modelIdentifier)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.setReal([vr["F1"], vr["Fn"]], [1.0, -0.5])
        ys = []
        for k in range(20):
            s.doStep(k * 1e-3, 1e-3)
            ys.append(s.getReal([vr[o] for o in ("y1", "yn", "v2", "an", "omega[1]")]))
        s.terminate()
        s.freeInstance()
        s.freeLibrary()
        return np.array(ys)

    ref = run()
    target.write_bytes(as_format(data, 1))
    assert np.array_equal(run(), ref)
    target.write_bytes(as_format(data, 3))
    capfd.readouterr()
    with pytest.raises(Exception, match="instantiate"):
        run()
    out = capfd.readouterr()
    assert "unsupported parameter file version" in out.out + out.err   # fmpy's default logger prints it
