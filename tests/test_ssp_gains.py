"""The static controller FMU's gains as tunable parameters, bound to the SSP parameter set (issue 10, item 4).

Truths: the plain (non-parametric) controller FMU of the same gains, numpy's ``D @ y``, python-control's
sampled closed loop (``tests/test_ssp.py``'s reference, with the one-step delay of the co-simulation), and
libcosim (``libcosimpy``) running the archives: with the design's parameter set, and with a parameter set
whose gains are halved (only the .ssv changes: the FMUs in the archive are the design's, byte for byte).
"""
from __future__ import annotations

import dataclasses
import io
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from types import SimpleNamespace

import control
import fmpy
import numpy as np
import pytest
from fmi_callbacks import logging_callbacks
from fmpy.fmi2 import FMU2Slave
from test_ssp import H, _schema, max_rel, members, python_control_reference, run_fmpy_jacobi, run_libcosim

import fmu
from vibmodel.commands.damp import DampOptions, controller_fmu, design_parameters, design_plants, plant_fmu
from vibmodel.exporting import SSPParameter, write_ssp
from vibmodel.presets.paper import paper_platform

MEAS = ["s_A1_vZ", "s_A2_vZ", "s_A3_vZ"]
SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"


@pytest.fixture(scope="module")
def plant():
    plants, _ = design_plants(paper_platform(0.2, (0.03, 0.01, 0.02)), DampOptions())
    return plants[1]


@pytest.fixture(scope="module")
def static_K(plant):
    """A static velocity feedback with cross terms (every gain different, so a swapped index shows)."""
    D = -25.0 * np.eye(3) + np.array([[0.0, 1.5, -0.7], [2.1, 0.0, 0.4], [-1.2, 0.9, 0.0]])
    return control.ss([], [], [], D, inputs=MEAS, outputs=list(plant.controls))


@pytest.fixture(scope="module")
def fmus(plant, static_K, tmp_path_factory):
    """plant.fmu and controller.fmu as `vibmodel damp` writes them, and the plain controller FMU."""
    out = tmp_path_factory.mktemp("gains")
    plant_fmu(plant, static_K, out / "plant.fmu")
    controller_fmu(static_K, plant, out / "controller.fmu", SimpleNamespace(structure="static", objective=""))
    units = {s: plant.units[s] for s in MEAS + list(plant.controls)}
    fmu.export(static_K, out / "plain.fmu", fmi_version=2, model_name="controller", units=units)
    return out


def gain_names(K) -> list[list[str]]:
    return [[f"D_c[{u},{y}]" for y in K.input_labels] for u in K.output_labels]


class Slave:
    """An FMI 2 CS instance of the controller FMU with its log messages collected."""

    def __init__(self, path: Path) -> None:
        self.md = fmpy.read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[str] = []
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=fmpy.extract(str(path)),
                           modelIdentifier=self.md.coSimulation.modelIdentifier)
        self._keep = logging_callbacks(self.messages)          # the callbacks must outlive the instance
        self.s.instantiate(callbacks=self._keep)

    def init(self, values: dict[str, float]) -> None:
        self.s.setupExperiment(startTime=0.0)
        for name, v in values.items():
            self.s.setReal([self.vr[name]], [v])
        self.s.enterInitializationMode()
        self.s.exitInitializationMode()

    def outputs(self, y: np.ndarray, names: list[str], outs: list[str], t: float) -> np.ndarray:
        self.s.setReal([self.vr[n] for n in names], list(y))
        self.s.doStep(t, H)
        return np.array(self.s.getReal([self.vr[n] for n in outs]))

    def free(self, terminate: bool = True) -> None:
        if terminate:          # not after an Error (FMI 2.0.4, 2.1.3: then only get, reset and free)
            self.s.terminate()
        self.s.freeInstance()


# ------------------------------------------------------------------------------------ the FMU
def test_gains_are_tunable_parameters_named_as_in_the_ssv(fmus, static_K, plant):
    md = fmpy.read_model_description(str(fmus / "controller.fmu"))
    params = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
    ssv = {p.name for p in design_parameters(static_K, plant, DampOptions(), 10.0)}
    names = [n for row in gain_names(static_K) for n in row]
    assert set(params) == set(names) and set(names) <= ssv
    D = np.asarray(static_K.D)
    for i, row in enumerate(gain_names(static_K)):
        for j, n in enumerate(row):
            v = params[n]
            assert v.variability == "tunable" and float(v.start) == D[i, j]
            unit = v.unit or v.declaredType.unit
            assert unit == "N.s/m"          # force per velocity
    assert not [v for v in md.modelVariables if v.name.startswith("omega")]   # no modes, no omega


def test_parametric_controller_equals_the_plain_one(fmus, static_K):
    """(a) Both FMUs under the same random measurements, step by step: equal to 1e-14 of the peak."""
    rng = np.random.default_rng(3)
    ys = rng.normal(size=(50, 3)) * 1e-3
    got = {}
    for name in ("controller", "plain"):
        s = Slave(fmus / f"{name}.fmu")
        s.init({})
        got[name] = np.array([s.outputs(y, MEAS, list(static_K.output_labels), k * H) for k, y in enumerate(ys)])
        s.free()
    ref = ys @ np.asarray(static_K.D).T
    assert max_rel(got["plain"], ref) < 1e-14
    assert max_rel(got["controller"], got["plain"]) < 1e-14


def test_start_values_of_the_gains_change_the_output_as_D_says(fmus, static_K):
    """(d) fmpy start values on the gain parameters: the output is the new D times the input."""
    rng = np.random.default_rng(5)
    D_new = rng.normal(size=(3, 3)) * 40.0
    names = gain_names(static_K)
    values = {names[i][j]: float(D_new[i, j]) for i in range(3) for j in range(3)}
    y = np.array([1e-3, -2e-3, 0.5e-3])
    s = Slave(fmus / "controller.fmu")
    s.init(values)
    w = s.outputs(y, MEAS, list(static_K.output_labels), 0.0)
    assert np.allclose(w, D_new @ y, rtol=1e-15, atol=1e-15 * np.abs(D_new @ y).max())
    # tunable: changed between steps, used from the next step on
    s.s.setReal([s.vr[names[1][2]]], [0.0])
    D_new[1, 2] = 0.0
    w2 = s.outputs(y, MEAS, list(static_K.output_labels), H)
    s.free()
    assert np.allclose(w2, D_new @ y, rtol=1e-15, atol=1e-15 * np.abs(D_new @ y).max())
    assert abs(w2[1] - w[1]) > 1e-3
    # and the same through fmpy.simulate_fmu's start_values
    u = np.zeros(3, dtype=[("time", float)] + [(n, float) for n in MEAS])
    u["time"] = [0.0, 5 * H, 10 * H]
    for k, n in enumerate(MEAS):
        u[n] = y[k]
    r = fmpy.simulate_fmu(str(fmus / "controller.fmu"), input=u, stop_time=10 * H, step_size=H,
                          output_interval=H, output=list(static_K.output_labels), start_values=values)
    D_new[1, 2] = values[names[1][2]]
    last = np.array([r[n][-1] for n in static_K.output_labels])
    assert np.allclose(last, D_new @ y, rtol=1e-14, atol=0.0)


def test_nan_gain_is_an_error_naming_the_parameter(fmus, static_K):
    """(e) NaN through SetReal -> Error, the log names the parameter; the previous gain stays."""
    name = gain_names(static_K)[2][0]
    s = Slave(fmus / "controller.fmu")
    s.init({})
    with pytest.raises(Exception, match="fmi2SetReal"):
        s.s.setReal([s.vr[name]], [float("nan")])
    assert any(name in m and "nan" in m.lower() for m in s.messages), s.messages
    assert s.s.getReal([s.vr[name]])[0] == np.asarray(static_K.D)[2, 0]
    s.free(terminate=False)


# ------------------------------------------------------------------------------------ the SSP
def archive(path: Path, fmus: Path, parameters: list[SSPParameter]) -> Path:
    write_ssp(path, {"plant": fmus / "plant.fmu", "controller": fmus / "controller.fmu"}, parameters,
              name="closed_loop", step=H, stop_time=0.02)
    return path


def scaled(parameters: list[SSPParameter], factor: float) -> list[SSPParameter]:
    return [dataclasses.replace(p, value=p.value * factor) if p.name.startswith("D_c[") else p for p in parameters]


def test_controller_component_binds_its_gains_and_validates(fmus, static_K, plant, tmp_path):
    params = design_parameters(static_K, plant, DampOptions(), 10.0)
    m = members(archive(tmp_path / "a.ssp", fmus, params))
    assert set(m) == {"SystemStructure.ssd", "resources/plant.fmu", "resources/controller.fmu",
                      "resources/design.ssv", "resources/controller.ssv"}
    _schema("SystemStructureDescription.xsd").validate(io.BytesIO(m["SystemStructure.ssd"]))
    for ssv in ("resources/design.ssv", "resources/controller.ssv"):
        _schema("SystemStructureParameterValues.xsd").validate(io.BytesIO(m[ssv]))
    ssd = ET.fromstring(m["SystemStructure.ssd"])
    comps = {c.get("name"): c for c in ssd.iter(f"{SSD}Component")}
    src = [b.get("source") for b in comps["controller"].iter(f"{SSD}ParameterBinding")]
    assert src == ["resources/controller.ssv"]
    assert not list(comps["plant"].iter(f"{SSD}ParameterBinding"))   # the plant FMU has no such parameter
    ns = {"ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    bound = ET.fromstring(m["resources/controller.ssv"])
    values = {p.get("name"): float(p.find("ssv:Real", ns).get("value")) for p in bound.iter(f"{{{ns['ssv']}}}Parameter")}
    D = np.asarray(static_K.D)
    assert values == {n: D[i, j] for i, row in enumerate(gain_names(static_K)) for j, n in enumerate(row)}


def test_libcosim_applies_the_parameter_set(fmus, static_K, plant, tmp_path):
    """(b) the design's .ssv: libcosim = python-control (and fmpy) to 1e-10; (c) the gains halved in the .ssv
    only: libcosim = python-control with D / 2 to 1e-10, and differs from the design's run."""
    outs = MEAS + list(plant.performance)
    us = list(static_K.output_labels)
    params = design_parameters(static_K, plant, DampOptions(), 10.0)
    design = archive(tmp_path / "design.ssp", fmus, params)
    half = archive(tmp_path / "half.ssp", fmus, scaled(params, 0.5))
    assert members(half)["resources/controller.fmu"] == members(design)["resources/controller.fmu"]
    run_design = run_libcosim(design, outs, us)
    e_design = max_rel(run_design, python_control_reference(plant, static_K, outs))
    e_fmpy = max_rel(run_fmpy_jacobi(design, tmp_path / "x", outs, MEAS, us), run_design)
    K_half = control.ss([], [], [], 0.5 * np.asarray(static_K.D), inputs=MEAS, outputs=us)
    run_half = run_libcosim(half, outs, us)
    e_half = max_rel(run_half, python_control_reference(plant, K_half, outs))
    change = max_rel(run_half, run_design)
    print(f"design {e_design:.3g}, fmpy {e_fmpy:.3g}, halved {e_half:.3g}, halved vs design {change:.3g}")
    assert e_design < 1e-10 and e_fmpy < 1e-10 and e_half < 1e-10
    assert change > 1e-3


def test_dynamic_controller_fmu_has_no_parameters(plant, tmp_path):
    """A stateful controller keeps the fixed export: no tunable gains, so its archive binds nothing."""
    K = control.ss([[-300.0]], [[1.0, 0.0, 0.0]], [[2.0], [0.0], [1.0]], -20.0 * np.eye(3), inputs=MEAS,
                   outputs=list(plant.controls))
    controller_fmu(K, plant, tmp_path / "c.fmu", SimpleNamespace(structure="dynamic", objective=""))
    md = fmpy.read_model_description(str(tmp_path / "c.fmu"))
    assert not [v for v in md.modelVariables if v.variability == "tunable"]
    with zipfile.ZipFile(tmp_path / "c.fmu") as z:
        assert "resources/lti_param.bin" not in z.namelist()
