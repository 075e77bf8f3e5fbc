"""Model description, packaging, validation and argument checking of fmu.export."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys as pysys
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
import control
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import fmu


@pytest.mark.parametrize("version", [2, 3])
def test_validate_reports_nothing(fmus, version):
    assert validate_fmu(fmus[version]) == []


@pytest.mark.parametrize("version", [2, 3])
def test_layout_and_both_interfaces(fmus, version):
    names = zipfile.ZipFile(fmus[version]).namelist()
    plat = "linux64" if version == 2 else "x86_64-linux"
    assert f"binaries/{plat}/six_dof_fmi{version}.so" in names
    assert {"sources/lti_core.c", "sources/model_data.c", f"sources/fmi{version}_lti.c",
            "sources/lti_core.h", "sources/lti_model.h"} <= set(names)
    assert ("sources/buildDescription.xml" in names) == (version == 3)
    md = read_model_description(fmus[version])
    assert md.coSimulation is not None and md.modelExchange is not None
    # the generated data file holds numbers only: no user string reaches C
    data = zipfile.ZipFile(fmus[version]).read("sources/model_data.c").decode()
    body = data.split("*/", 1)[1].replace('#include "lti_model.h"', "")
    assert '"' not in body and "F_X" not in body


def test_units_and_base_units(fmus):
    md = read_model_description(fmus[2])
    units = {u.name: u for u in md.unitDefinitions}
    n = units["N"].baseUnit
    assert (n.kg, n.m, n.s) == (1, 1, -2)
    nm = units["N.m"].baseUnit
    assert (nm.kg, nm.m, nm.s) == (1, 2, -2)
    assert units["rad"].baseUnit.rad == 1
    assert (units["m/s2"].baseUnit.m, units["m/s2"].baseUnit.s) == (1, -2)
    var = {v.name: v for v in md.modelVariables}
    assert var["F_RX"].unit == "N.m" and var["F_RX"].declaredType.name == "Torque"
    assert var["der(v_X)"].unit == "m/s2"
    assert var["x0_q_Y"].causality == "parameter"


@pytest.mark.parametrize("version", [2, 3])
def test_model_structure_is_the_true_sparsity(fmus, six_dof, version):
    md = read_model_description(fmus[version])
    names = lambda deps: sorted(d.name for d in deps)
    A, B, C, D = (np.asarray(M) for M in (six_dof.A, six_dof.B, six_dof.C, six_dof.D))
    io = set(six_dof.input_labels) | set(six_dof.output_labels)
    states = [f"x.{s}" if s in io else s for s in six_dof.state_labels]   # clash rule of the exporter
    inputs = six_dof.input_labels
    for i, out in enumerate(md.outputs):
        assert out.variable.name == six_dof.output_labels[i]
        expect = [states[j] for j in np.flatnonzero(C[i])] + [inputs[k] for k in np.flatnonzero(D[i])]
        assert names(out.dependencies) == sorted(expect)
    for i, der in enumerate(md.derivatives):
        expect = [states[j] for j in np.flatnonzero(A[i])] + [inputs[k] for k in np.flatnonzero(B[i])]
        assert names(der.dependencies) == sorted(expect)
    # positions depend on states only (no feedthrough); the acceleration on inputs too
    assert names(md.outputs[0].dependencies) == ["x.q_X"]
    assert "F_X" in names(md.outputs[6].dependencies)


def test_xml_escaping(tmp_path):
    sys = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["u<&>"], outputs=['y"\''], states=["x&"])
    nasty = 'a <b> & "c" \'d\' \n e'
    path = fmu.export(sys, tmp_path / "esc.fmu", fmi_version=2, model_name='M <&"\'> name',
                      descriptions={"u<&>": nasty, 'y"\'': "<&\"'>"}, description=nasty)
    xml = zipfile.ZipFile(path).read("modelDescription.xml")
    root = ET.fromstring(xml)
    assert root.get("modelName") == 'M <&"\'> name'
    assert root.get("description") == nasty
    descs = {sv.get("name"): sv.get("description") for sv in root.iter("ScalarVariable")}
    assert descs["u<&>"] == nasty and descs['y"\''] == "<&\"'>"
    assert validate_fmu(str(path)) == []
    path3 = fmu.export(sys, tmp_path / "esc3.fmu", fmi_version=3, model_name='M <&"\'> name',
                       descriptions={"u<&>": nasty})
    assert validate_fmu(str(path3)) == []


@pytest.mark.parametrize("kwargs, field", [
    (dict(sys="not a system"), "sys"),
    (dict(sys=control.ss([[0.5]], [[1]], [[1]], [[0]], dt=0.1)), "sys.dt"),
    (dict(sys=control.ss([[np.nan]], [[1]], [[1]], [[0]])), "sys.A"),
    (dict(sys=control.ss([[-1.0]], [[1]], [[1]], [[np.inf]])), "sys.D"),
    (dict(fmi_version=4), "fmi_version"),
    (dict(fmi_version="2.1"), "fmi_version"),
    (dict(units={"nope": "N"}), "units"),
    (dict(units={"u[0]": "furlong"}), "units['u[0]']"),
    (dict(descriptions={"zz": "x"}), "descriptions"),
    (dict(start_state=[1.0, 2.0]), "start_state"),
    (dict(start_state=[np.nan]), "start_state"),
    (dict(model_name=""), "model_name"),
    (dict(descriptions={"u[0]": "bell\x07"}), "descriptions['u[0]']"),
])
def test_bad_arguments_name_the_field(tmp_path, kwargs, field):
    args = dict(sys=control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), path=tmp_path / "bad.fmu")
    args.update(kwargs)
    with pytest.raises(ValueError) as info:
        fmu.export(**args)
    assert str(info.value).startswith(field), str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_duplicate_names_rejected(tmp_path):
    sys = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["a"], outputs=["a"], states=["x"])
    with pytest.raises(ValueError, match="signal names"):
        fmu.export(sys, tmp_path / "dup.fmu")


def test_missing_compiler_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    target = tmp_path / "x.fmu"
    with pytest.raises(fmu.FMUBuildError, match="no C compiler found"):
        fmu.export(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), target)
    assert list(tmp_path.iterdir()) == []


def test_compile_error_leaves_nothing_and_old_file_kept(tmp_path, monkeypatch):
    target = tmp_path / "x.fmu"
    target.write_bytes(b"old")
    monkeypatch.setenv("CC", "false")       # an executable that always fails
    with pytest.raises(fmu.FMUBuildError, match="C compilation failed"):
        fmu.export(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), target)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.fmu"]


def test_static_gain(tmp_path):
    gain = control.StateSpace(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[2.0, -1.0]])
    for version in (2, 3):
        p = fmu.export(gain, tmp_path / f"gain{version}.fmu", fmi_version=version)
        assert validate_fmu(str(p)) == []


@pytest.mark.parametrize("version", [2, 3])
def test_fmutool_check(fmus, version):
    exe = shutil.which("fmutool")
    if exe is None:
        pytest.skip("fmutool (fmu-manipulation-toolbox) not installed")
    proc = subprocess.run([exe, "-input", fmus[version], "-check"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
