"""Exactness of the exported FMUs against independent truth (scipy expm, closed forms, CVode, libcosim)."""
from __future__ import annotations

import shutil
import zipfile

import fmpy
import numpy as np
import pytest
from _fmu_helpers import piecewise_constant_inputs, structured_input, zoh_reference
from _tools import missing
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from scipy.linalg import expm


def shortest_period(sys) -> float:
    return 2 * np.pi / np.max(np.abs(np.linalg.eigvals(np.asarray(sys.A))))


def rel_err(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def simulate_cs(path, sys, u, h, **kw):
    names = list(sys.output_labels)
    t = np.arange(len(u)) * h
    res = fmpy.simulate_fmu(path, stop_time=t[-1], output_interval=h,
                            input=structured_input(t, u, sys.input_labels), output=names, **kw)
    assert np.allclose(res["time"], t, rtol=0, atol=1e-9 * max(1.0, t[-1]))
    return np.column_stack([res[n] for n in names])


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("factor", [0.05, 0.37, 1.6])
def test_cs_zoh_exact(fmus, six_dof, x_start, version, factor):
    h = factor * shortest_period(six_dof)   # factor 1.6: a step longer than the shortest period
    u = piecewise_constant_inputs(300, six_dof.ninputs)
    y = simulate_cs(fmus[version], six_dof, u, h)
    assert rel_err(y, zoh_reference(six_dof, x_start, u, h)) < 1e-12


def test_start_values_are_parameters(fmus, six_dof):
    h = 0.2 * shortest_period(six_dof)
    u = piecewise_constant_inputs(50, six_dof.ninputs)
    x0 = np.arange(12) * 1e-4
    start = {f"x0_{s}": float(v) for s, v in zip(six_dof.state_labels, x0, strict=False)}
    y = simulate_cs(fmus[2], six_dof, u, h, start_values=start)
    assert rel_err(y, zoh_reference(six_dof, x0, u, h)) < 1e-12


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_cvode(fmus, six_dof, x_start, version):
    u0 = np.array([5.0, -3.0, 2.0, 0.5, -0.2, 0.1])
    T = 20 * shortest_period(six_dof)
    h = T / 200
    t = np.arange(201) * h
    u = np.tile(u0, (201, 1))
    names = list(six_dof.output_labels)
    res = fmpy.simulate_fmu(fmus[version], fmi_type="ModelExchange", stop_time=T, output_interval=h,
                            relative_tolerance=1e-10, input=structured_input(t, u, six_dof.input_labels),
                            output=names)
    y = np.column_stack([res[n] for n in names])
    # exact: constant input, x(t) = e^{At} x0 + int e^{As} ds B u0 (augmented expm)
    A, B, C, D = (np.asarray(M) for M in (six_dof.A, six_dof.B, six_dof.C, six_dof.D))
    M = np.zeros((18, 18)); M[:12, :12] = A; M[:12, 12:] = B
    ref = []
    for ti in res["time"]:
        E = expm(M * ti)
        ref.append(C @ (E[:12, :12] @ x_start + E[:12, 12:] @ u0) + D @ u0)
    assert rel_err(y, np.array(ref)) < 1e-5   # CVode, relative_tolerance 1e-10 (fmpy scales atol)


def test_libcosim_matches(fmus, six_dof, x_start):
    try:
        import libcosimpy  # noqa: F401
    except ImportError:
        missing("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    h = 0.001  # integer nanoseconds
    n = 200
    u = piecewise_constant_inputs(n, six_dof.ninputs)
    md = read_model_description(fmus[2])
    vr = {v.name: v.valueReference for v in md.modelVariables}
    execution = CosimExecution.from_step_size(step_size=int(round(h * 1e9)))
    slave = CosimLocalSlave(fmu_path=fmus[2], instance_name="plant")
    index = execution.add_local_slave(local_slave=slave)
    manipulator = CosimManipulator.create_override()
    observer = CosimObserver.create_last_value()
    execution.add_manipulator(manipulator=manipulator)
    execution.add_observer(observer=observer)
    in_refs = [vr[nm] for nm in six_dof.input_labels]
    out_refs = [vr[nm] for nm in six_dof.output_labels]
    ys = []
    for k in range(n):
        for r, val in zip(in_refs, u[k], strict=False):
            manipulator.slave_real_values(index, [r], [float(val)])
        execution.step()
        ys.append(observer.last_real_values(slave_index=index, variable_references=out_refs))
    ys = np.array(ys)
    # libcosim: inputs set before step k are used over [t_k, t_{k+1}]; outputs read after it
    ref = zoh_reference(six_dof, x_start, u, h)[1:n + 1]
    assert rel_err(ys, ref) < 1e-12


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.timeout(300)
def test_rebuild_from_sources_identical(fmus, six_dof, version, tmp_path):
    from fmpy.build import build_platform_binary

    unzip = tmp_path / "unzipped"
    zipfile.ZipFile(fmus[version]).extractall(unzip)
    shutil.rmtree(unzip / "binaries")
    (tmp_path / "build").mkdir()
    build_platform_binary(unzip, build_dir=tmp_path / "build")
    plat = "linux64" if version == 2 else "x86_64-linux"
    assert (unzip / "binaries" / plat / f"six_dof_fmi{version}.so").is_file()
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as zf:
        for f in unzip.rglob("*"):
            if f.is_file():
                zf.write(f, f.relative_to(unzip).as_posix())
    h = 0.3 * shortest_period(six_dof)
    u = piecewise_constant_inputs(100, six_dof.ninputs)
    a = simulate_cs(fmus[version], six_dof, u, h)
    b = simulate_cs(str(rebuilt), six_dof, u, h)
    assert rel_err(a, b) < 1e-13


def _slave(path, name):
    md = read_model_description(path)
    unzip = fmpy.extract(path)
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=name)
    return md, unzip, s


def test_two_instances_interleaved(fmus, six_dof):
    md = read_model_description(fmus[2])
    vr = {v.name: v.valueReference for v in md.modelVariables}
    h = 0.2 * shortest_period(six_dof)
    u = piecewise_constant_inputs(80, six_dof.ninputs)
    starts = [np.linspace(0, 1e-3, 12), -np.linspace(0, 2e-3, 12)]
    unzip = fmpy.extract(fmus[2])
    slaves = []
    for i, x0 in enumerate(starts):
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=f"inst{i}")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.setReal([vr[f"x0_{n}"] for n in six_dof.state_labels], list(x0))
        s.enterInitializationMode(); s.exitInitializationMode()
        slaves.append(s)
    outs = [[], []]
    in_refs = [vr[n] for n in six_dof.input_labels]
    out_refs = [vr[n] for n in six_dof.output_labels]
    for k in range(80):
        for i, s in enumerate(slaves):      # interleaved, the second one with negated inputs
            s.setReal(in_refs, list(u[k] * (1 if i == 0 else -1)))
            s.doStep(k * h, h)
            outs[i].append(s.getReal(out_refs))
    for s in slaves:
        s.terminate(); s.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
    for i, x0 in enumerate(starts):
        ref = zoh_reference(six_dof, x0, u * (1 if i == 0 else -1), h)[1:81]
        assert rel_err(np.array(outs[i]), ref) < 1e-12


def test_fmu_state_roundtrip(fmus, six_dof):
    md = read_model_description(fmus[2])
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = fmpy.extract(fmus[2])
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
    s.instantiate(); s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
    in_refs = [vr[n] for n in six_dof.input_labels]
    out_refs = [vr[n] for n in six_dof.output_labels]
    h = 0.01
    s.setReal(in_refs, [1.0] * 6)
    for k in range(10):
        s.doStep(k * h, h)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    run = lambda: [s.doStep((10 + k) * h, h) or s.getReal(out_refs) for k in range(10)]
    first = run()
    s.setFMUstate(state)
    second = run()
    restored = s.deSerializeFMUstate(blob)
    s.setFMUstate(restored)
    third = run()
    assert first == second == third
    s.freeFMUstate(state); s.freeFMUstate(restored)
    s.terminate(); s.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)


def foh_errors(path, sys, x_start, T, steps_list, use_derivatives):
    """Largest state error at t = T vs the exact response to u_j(t) = sin(w_j t + j)."""
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    A, B = np.asarray(sys.A), np.asarray(sys.B)
    n, m = B.shape
    w = np.linspace(3.0, 9.0, m)
    ph = np.arange(m, dtype=float)
    # exact: x = e^{At}(x0 - xp(0)) + xp(t), xp(t) = Im(G e^{i(wt+ph)}) column-wise
    G = [np.linalg.solve(1j * w[j] * np.eye(n) - A, B[:, j]) for j in range(m)]
    xp = lambda t: sum(np.imag(G[j] * np.exp(1j * (w[j] * t + ph[j]))) for j in range(m))
    exact_T = expm(A * T) @ (x_start - xp(0.0)) + xp(T)
    unzip = fmpy.extract(path)
    in_refs = [vr[nm] for nm in sys.input_labels]
    io = set(sys.input_labels) | set(sys.output_labels)
    x_refs = [vr[f"x.{s}" if s in io else s] for s in sys.state_labels]
    errs = []
    for N in steps_list:
        h = T / N
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
        s.instantiate(); s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
        for k in range(N):
            t = k * h
            s.setReal(in_refs, list(np.sin(w * t + ph)))
            if use_derivatives:
                s.setRealInputDerivatives(in_refs, [1] * m, list(w * np.cos(w * t + ph)))
            s.doStep(t, h)
        errs.append(float(np.max(np.abs(np.array(s.getReal(x_refs)) - exact_T))))
        s.terminate(); s.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
    return np.array(errs)


def convergence_table(path, sys, x_start):
    T = 2.0
    steps = [100, 200, 400, 800]
    zoh = foh_errors(path, sys, x_start, T, steps, False)
    foh = foh_errors(path, sys, x_start, T, steps, True)
    return steps, T, zoh, foh


@pytest.mark.timeout(120)
def test_foh_convergence_orders(fmus, six_dof, x_start):
    steps, T, zoh, foh = convergence_table(fmus[2], six_dof, x_start)
    p_zoh = np.log2(zoh[:-1] / zoh[1:])
    p_foh = np.log2(foh[:-1] / foh[1:])
    assert np.all(np.abs(p_zoh - 1.0) < 0.15), p_zoh
    assert np.all(np.abs(p_foh - 2.0) < 0.15), p_foh
    assert np.all(foh < zoh)
