"""SSP archives of plant + controller (issue 10, item 4).

Truths: the SSP 1.0.1 XML schemas (``xmlschema``), libcosim (``libcosimpy``) running the archive, an
fmpy master loop over the same two FMUs with libcosim's exchange, and python-control's sampled closed
loop (``control.c2d`` ZOH of plant and controller, the one-step delay of the co-simulation written as
an explicit delay block). The controller of the static case is the one ``vibmodel damp`` designs
(read back from its ``controller.npz``); a dynamic case uses a hand-made stable controller.

Co-simulation semantics compared (libcosim's fixed-step algorithm): every step, all FMUs step at
once with the inputs set after the previous step, then outputs are copied to the inputs. The
controller FMU's output after its step from ``t_k`` is ``w_k = C_c ξ_{k+1} + D_c y_k``; the plant
receives it for its step from ``t_{k+1}``: ``u_{k+1} = w_k`` (``u_0 = 0``, the loop starts at rest).
"""
from __future__ import annotations

import io
import subprocess
import sys
import zipfile
from pathlib import Path

import control
import numpy as np
import pytest
from ci_tools import missing, need_module, shared_dir

from vibmodel.commands.damp import DampOptions, design_plants, write_closed_loop_ssp
from vibmodel.commands.ssp_cmd import load_controller
from vibmodel.presets.paper import paper_platform

ROOT = Path(__file__).resolve().parents[1]


def schemas_dir() -> Path:
    """The SSP 1.0.1 schemas (not in the repository), in the shared test material."""
    return shared_dir("standards/ssp-1.0.1") / "standards" / "ssp-1.0.1"


H = 1e-4
N_STEPS = 200
DISTURBANCE = {"F1": 1.0, "F2": -2.0, "F3": 0.5}      # N, constant from t = 0


def _schema(name: str):
    need_module("xmlschema")
    import xmlschema
    path = schemas_dir() / name
    if not path.is_file():
        missing(f"SSP 1.0.1 schema {path}")
    return xmlschema.XMLSchema(str(path))


def vibmodel(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "vibmodel.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=600)


@pytest.fixture(scope="module")
def nominal_plant():
    plants, _ = design_plants(paper_platform(0.2, (0.03, 0.01, 0.02)), DampOptions())
    return plants[1]


@pytest.fixture(scope="module")
def damp_run(tmp_path_factory):
    """``vibmodel damp paper:iv --ssp`` (the default design) and ``vibmodel ssp --controller`` from it."""
    out = tmp_path_factory.mktemp("ssp")
    r = vibmodel("damp", "paper:iv", "-o", str(out / "damp"), "--ssp", str(out / "damp" / "closed_loop.ssp"),
                 cwd=out)
    assert r.returncode == 0, r.stderr
    r2 = vibmodel("ssp", "paper:iv", "--controller", str(out / "damp" / "controller.npz"), "-o",
                  str(out / "loaded.ssp"), cwd=out)
    assert r2.returncode == 0, r2.stderr
    return out


def members(ssp: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(ssp) as z:
        return {n: z.read(n) for n in z.namelist()}


# ------------------------------------------------------------------------------------ structure
@pytest.mark.parametrize("archive", ["damp/closed_loop.ssp", "loaded.ssp"])
def test_archive_validates_against_ssp_schemas(damp_run, archive):
    m = members(damp_run / archive)
    # the static controller's FMU has its gains as parameters: its component binds resources/controller.ssv
    assert set(m) == {"SystemStructure.ssd", "resources/plant.fmu", "resources/controller.fmu",
                      "resources/design.ssv", "resources/controller.ssv"}
    _schema("SystemStructureDescription.xsd").validate(io.BytesIO(m["SystemStructure.ssd"]))
    _schema("SystemStructureParameterValues.xsd").validate(io.BytesIO(m["resources/design.ssv"]))
    _schema("SystemStructureParameterValues.xsd").validate(io.BytesIO(m["resources/controller.ssv"]))


def test_connections_and_parameters_are_the_design(damp_run, nominal_plant):
    import xml.etree.ElementTree as ET
    K = load_controller(damp_run / "damp" / "controller.npz")
    m = members(damp_run / "damp" / "closed_loop.ssp")
    ssd = ET.fromstring(m["SystemStructure.ssd"])
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    conns = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in ssd.iter(f"{{{ns['ssd']}}}Connection")}
    expected = {("plant", y, "controller", y) for y in K.input_labels} | \
        {("controller", u, "plant", u) for u in K.output_labels}
    assert conns == expected
    fed = {c[3] for c in conns if c[2] == "plant"}
    assert fed.isdisjoint(nominal_plant.disturbances)        # disturbances stay free plant inputs
    ssv = ET.fromstring(m["resources/design.ssv"])
    values = {p.get("name"): float(p.find("ssv:Real", ns).get("value")) for p in ssv.iter(f"{{{ns['ssv']}}}Parameter")}
    D = np.asarray(K.D)
    for i, u in enumerate(K.output_labels):
        for j, y in enumerate(K.input_labels):
            assert values[f"D_c[{u},{y}]"] == D[i, j]          # exact: repr round trip
    assert values["structural_damping"] == 0.005 and values["nominal_mass"] == 10.0


# ------------------------------------------------------------------------------------ three runs
def run_libcosim(ssp: Path, plant_outputs: list[str], controls: list[str]) -> np.ndarray:
    """Rows ``[plant outputs at t_k, controller outputs after its step to t_k]``, k = 1 … N_STEPS."""
    need_module("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(ssp))    # step from the SSD's fixed-step annotation
    pi, ci = ex.slave_index_from_instance_name("plant"), ex.slave_index_from_instance_name("controller")
    pv = {v.name.decode(): v.reference for v in ex.slave_variables(pi)}
    cv = {v.name.decode(): v.reference for v in ex.slave_variables(ci)}
    for name, value in DISTURBANCE.items():
        ex.real_initial_value(pi, pv[name], value)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    rows = []
    for _ in range(N_STEPS):
        assert ex.step()
        rows.append(list(obs.last_real_values(pi, [pv[n] for n in plant_outputs]))
                    + list(obs.last_real_values(ci, [cv[n] for n in controls])))
    assert abs(ex.status().current_time * 1e-9 - N_STEPS * H) < 1e-12
    return np.array(rows)


def run_fmpy_jacobi(ssp: Path, tmp: Path, plant_outputs: list[str], measurements: list[str],
                    controls: list[str]) -> np.ndarray:
    """The same exchange as libcosim, written out over two ``fmpy.fmi2.FMU2Slave``."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    with zipfile.ZipFile(ssp) as z:
        z.extractall(tmp)
    slaves = {}
    for name in ("plant", "controller"):
        path = tmp / "resources" / f"{name}.fmu"
        md = read_model_description(str(path))
        s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        slaves[name] = (s, {v.name: v.valueReference for v in md.modelVariables})
    (ps, pv), (cs, cv) = slaves["plant"], slaves["controller"]
    ps.setReal([pv[n] for n in DISTURBANCE], list(DISTURBANCE.values()))
    rows = []
    try:
        for k in range(N_STEPS):
            ps.doStep(k * H, H)
            cs.doStep(k * H, H)
            y = ps.getReal([pv[n] for n in plant_outputs])
            w = cs.getReal([cv[n] for n in controls])
            rows.append(list(y) + list(w))
            cs.setReal([cv[n] for n in measurements], [y[plant_outputs.index(n)] for n in measurements])
            ps.setReal([pv[n] for n in controls], list(w))
    finally:
        for s, _ in slaves.values():
            s.terminate()
            s.freeInstance()
    return np.array(rows)


def python_control_reference(plant, K: control.StateSpace, plant_outputs: list[str]) -> np.ndarray:
    """python-control's sampled closed loop with the co-simulation's one-step delay.

    ``Pd = c2d(plant, h, 'zoh')``; the controller ``Kd = c2d(K, h, 'zoh')`` (ξ_{k+1} = Φ ξ_k + Γ y_k)
    reports after its step ``w_k = C Φ ξ_k + (C Γ + D) y_k``; the plant gets ``u_k = w_{k−1}``
    through a unit delay ``z⁻¹`` (the loop starts at rest, so ``u_0 = 0``).
    """
    meas, us, ds = list(K.input_labels), list(K.output_labels), list(plant.disturbances)
    psys = plant.sys[plant_outputs, ds + us]
    Pd = control.c2d(psys, H, "zoh")
    Pd = control.ss(Pd.A, Pd.B, Pd.C, Pd.D, H, inputs=ds + us, outputs=plant_outputs, name="P")
    if K.nstates:
        Kd = control.c2d(K, H, "zoh")
        Phi, Gam, C, D = (np.asarray(x, dtype=float) for x in (Kd.A, Kd.B, Kd.C, Kd.D))
        W = control.ss(Phi, Gam, C @ Phi, C @ Gam + D, H, inputs=meas, outputs=[f"w_{u}" for u in us], name="W")
    else:
        W = control.ss([], [], [], np.asarray(K.D), H, inputs=meas, outputs=[f"w_{u}" for u in us], name="W")
    nu = len(us)
    delay = control.ss(np.zeros((nu, nu)), np.eye(nu), np.eye(nu), np.zeros((nu, nu)), H,
                       inputs=[f"w_{u}" for u in us], outputs=us, name="delay")
    loop = control.interconnect([Pd, W, delay], inplist=ds, outlist=plant_outputs + [f"w_{u}" for u in us],
                                inputs=ds, outputs=plant_outputs + [f"w_{u}" for u in us])
    T = np.arange(N_STEPS + 1) * H
    U = np.tile(np.array([DISTURBANCE[d] for d in ds])[:, None], (1, T.size))
    Y = np.asarray(control.forced_response(loop, T, U).outputs)
    ny = len(plant_outputs)
    return np.hstack([Y[:ny, 1:].T, Y[ny:, :-1].T])      # y at t_1..t_N, w_0..w_{N-1}


def max_rel(a: np.ndarray, b: np.ndarray) -> float:
    scale = np.max(np.abs(b), axis=0)
    assert np.all(scale > 0)
    return float(np.max(np.abs(a - b) / scale))


def check_three_ways(ssp: Path, plant, K, tmp: Path) -> tuple[float, float, float]:
    outs = list(K.input_labels) + list(plant.performance)
    cosim = run_libcosim(ssp, outs, list(K.output_labels))
    fmpy_rows = run_fmpy_jacobi(ssp, tmp, outs, list(K.input_labels), list(K.output_labels))
    ref = python_control_reference(plant, K, outs)
    e = (max_rel(cosim, ref), max_rel(fmpy_rows, ref), max_rel(cosim, fmpy_rows))
    assert max(e) < 1e-10, e
    return e


def test_libcosim_runs_the_designed_loop_like_fmpy_and_python_control(damp_run, nominal_plant, tmp_path):
    K = load_controller(damp_run / "damp" / "controller.npz")
    assert K.nstates == 0
    check_three_ways(damp_run / "damp" / "closed_loop.ssp", nominal_plant, K, tmp_path)


def test_one_step_delay_is_what_libcosim_does(damp_run, nominal_plant):
    """Without the delay (the controller output used within the same step) the reference differs by far
    more than the tolerance: the comparison above does see the exchange order."""
    K = load_controller(damp_run / "damp" / "controller.npz")
    outs = list(K.input_labels) + list(nominal_plant.performance)
    cosim = run_libcosim(damp_run / "damp" / "closed_loop.ssp", outs, list(K.output_labels))
    psys = nominal_plant.sys[outs, list(nominal_plant.disturbances) + list(K.output_labels)]
    Pd = control.c2d(psys, H, "zoh")
    A, B, C = (np.asarray(x) for x in (Pd.A, Pd.B, Pd.C))
    nd = len(nominal_plant.disturbances)
    D = np.asarray(K.D)
    Acl = A + B[:, nd:] @ D @ C[:len(K.input_labels)]
    x, d = np.zeros(A.shape[0]), np.array(list(DISTURBANCE.values()))
    rows = []
    for _ in range(N_STEPS):
        x = Acl @ x + B[:, :nd] @ d
        rows.append(C @ x)
    assert max_rel(cosim[:, :len(outs)], np.array(rows)) > 1e-4


def test_dynamic_controller_in_libcosim_fmpy_and_python_control(nominal_plant, tmp_path):
    """A stable order-2 controller (states, feedthrough) through the library call."""
    rng = np.random.default_rng(7)
    meas = ["s_A1_vZ", "s_A2_vZ", "s_A3_vZ"]
    Ac = np.array([[-400.0, 50.0], [-50.0, -300.0]])
    Bc = rng.normal(size=(2, 3))
    Cc = rng.normal(size=(3, 2)) * 5.0
    Dc = -20.0 * np.eye(3)
    K = control.ss(Ac, Bc, Cc, Dc, inputs=meas, outputs=list(nominal_plant.controls), states=["xc_0", "xc_1"])
    ssp = tmp_path / "dyn.ssp"
    a = write_closed_loop_ssp(ssp, nominal_plant, K, DampOptions(), 10.0, "hand-made dynamic", step=H)
    assert {c for c, _ in a.unconnected_inputs} == {"plant"}
    assert {n for _, n in a.unconnected_inputs} == set(nominal_plant.disturbances)
    _schema("SystemStructureDescription.xsd").validate(io.BytesIO(members(ssp)["SystemStructure.ssd"]))
    _schema("SystemStructureParameterValues.xsd").validate(io.BytesIO(members(ssp)["resources/design.ssv"]))
    (tmp_path / "x").mkdir()
    check_three_ways(ssp, nominal_plant, K, tmp_path / "x")


# ------------------------------------------------------------------------------------ errors
@pytest.mark.parametrize("argv, message", [
    (["ssp", "paper:iv", "-o", "out.zip"], "--output: must end in .ssp"),
    (["ssp", "paper:iv", "--controller", "missing.npz", "-o", "x.ssp"], "--controller: cannot read"),
    (["ssp", "paper:iv", "--min-damping", "2", "-o", "x.ssp"], "--min-damping"),
    (["damp", "paper:iv", "-o", "d", "--ssp", "d/x.fmu"], "--ssp: must end in .ssp"),
])
def test_mistakes_are_one_line_exit_2(argv, message, tmp_path):
    r = vibmodel(*argv, cwd=tmp_path)
    assert r.returncode == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not list(tmp_path.glob("*.ssp")) and not (tmp_path / "d").exists()


def test_controller_not_matching_the_plant_is_refused(damp_run, tmp_path):
    r = vibmodel("ssp", "paper:iv", "--sensors", "rates", "--structure", "dynamic", "--controller",
                 str(damp_run / "damp" / "controller.npz"), "-o", "x.ssp", cwd=tmp_path)
    assert r.returncode == 2 and "--controller: inputs" in r.stderr, r.stderr


def test_fmi3_component_and_ambiguous_sources_are_refused(tmp_path):
    """libcosim runs FMI 2 only, and a connection by name needs one source per input."""
    import fmu
    from vibmodel.errors import InputError
    from vibmodel.exporting import write_ssp
    g = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["u"], outputs=["y"])
    fmu.export(g, tmp_path / "g3.fmu", fmi_version=3)
    with pytest.raises(InputError, match="FMI 2"):
        write_ssp(tmp_path / "a.ssp", {"g": tmp_path / "g3.fmu"})
    for name in ("a", "b"):
        fmu.export(g, tmp_path / f"{name}.fmu", fmi_version=2)
    fmu.export(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["y"], outputs=["v"]), tmp_path / "c.fmu")
    with pytest.raises(InputError, match="several sources"):
        write_ssp(tmp_path / "b.ssp", {"a": tmp_path / "a.fmu", "b": tmp_path / "b.fmu", "c": tmp_path / "c.fmu"})
    assert not list(tmp_path.glob("*.ssp"))
