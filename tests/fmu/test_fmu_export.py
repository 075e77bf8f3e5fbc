"""Model description, packaging, validation and argument checking of fmu.export."""
from __future__ import annotations

import os
import subprocess
import sys as pysys
import xml.etree.ElementTree as ET
import zipfile

import control
import numpy as np
import pytest
from _tools import require_tool
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import fmu


@pytest.mark.parametrize("version", [2, 3])
def test_validate_reports_nothing(fmus, version):
    assert validate_fmu(fmus[version]) == []


PLATFORMS = {2: {"linux64": ".so", "win64": ".dll", "darwin64": ".dylib"},
             3: {"x86_64-linux": ".so", "aarch64-linux": ".so", "x86_64-windows": ".dll",
                 "x86_64-darwin": ".dylib", "aarch64-darwin": ".dylib"}}


@pytest.mark.parametrize("version", [2, 3])
def test_layout_and_both_interfaces(fmus, version):
    names = set(zipfile.ZipFile(fmus[version]).namelist())
    for plat, ext in PLATFORMS[version].items():
        assert f"binaries/{plat}/six_dof_fmi{version}{ext}" in names
    assert {"sources/lti_core.c", "sources/lti_model.c", "sources/lti_instance.c", f"sources/fmi{version}_lti.c",
            "sources/lti_core.h", "sources/lti_model.h", "sources/lti_instance.h",
            f"sources/fmi{version}Functions.h", "resources/lti_model.bin"} <= names
    assert ("sources/buildDescription.xml" in names) == (version == 3)
    md = read_model_description(fmus[version])
    assert md.coSimulation is not None and md.modelExchange is not None
    # the model file holds numbers only: no user string reaches C
    data = zipfile.ZipFile(fmus[version]).read("resources/lti_model.bin")
    assert b"F_X" not in data and data[:8] == b"LTIMODEL"


@pytest.mark.parametrize("version", [2, 3])
def test_metadata(fmus, six_dof, version):
    md = read_model_description(fmus[version])
    root = ET.fromstring(zipfile.ZipFile(fmus[version]).read("modelDescription.xml"))
    assert root.get("version") == "1.0" and root.get("generationTool").startswith("vibmodel fmu exporter")
    w = np.abs(np.linalg.eigvals(np.asarray(six_dof.A)))
    de = md.defaultExperiment
    # five of the slowest periods, a twentieth of the fastest (two significant digits)
    assert float(de.stopTime) == pytest.approx(5 * 2 * np.pi / w.min(), rel=0.05)
    assert float(de.stepSize) == pytest.approx(2 * np.pi / w.max() / 20, rel=0.05)
    assert all(v.description for v in md.modelVariables)


def test_vibmodel_statespace_carries_units_and_descriptions(tmp_path):
    """fmu.export(statespace(...)) alone: units and descriptions on every signal; point loads say
    their point and direction (the metadata protocol: sys.signal_units / sys.signal_descriptions)."""
    from vibmodel.presets.paper import paper_platform
    from vibmodel.system import PointLoad, statespace
    model = paper_platform().model()
    loads = [PointLoad("F1", (0.1, 0.0, 0.0), (1.0, 0.0, 0.0)), PointLoad("F2", (0.0, 0.2, 0.0), (0.0, 0.0, 1.0))]
    p = fmu.export(statespace(model, inputs=loads), tmp_path / "p.fmu", fmi_version=3)
    md = read_model_description(str(p))
    sig = [v for v in md.modelVariables if v.causality in ("input", "output") or v.name in
           [s for s in md.modelVariables if False]]
    assert all(v.unit for v in sig) and all(v.description for v in md.modelVariables)
    f2 = next(v for v in md.modelVariables if v.name == "F2")
    assert f2.unit == "N" and "(0, 0.2, 0)" in f2.description and "(0, 0, 1)" in f2.description
    assert validate_fmu(str(p)) == []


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


def test_export_without_any_c_compiler(tmp_path, six_dof):
    """PATH stripped of every C compiler and CC unset: export works and the FMU simulates."""
    bindir = tmp_path / "bin"
    bindir.mkdir()
    os.symlink(pysys.executable, bindir / "python")
    env = {k: v for k, v in os.environ.items() if k not in ("CC", "CXX")}
    env["PATH"] = str(bindir)
    code = ("import shutil, control, fmu, fmpy, numpy as np\n"
            "assert not any(shutil.which(c) for c in ('gcc', 'cc', 'clang', 'tcc', 'zig'))\n"
            "s = control.ss([[-1.0, 2.0], [-2.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])\n"
            f"p = fmu.export(s, {str(tmp_path / 'x.fmu')!r})\n"
            "r = fmpy.simulate_fmu(str(p), stop_time=1.0, output_interval=0.1)\n"
            "print(len(r))\n")
    proc = subprocess.run([pysys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "11"


def test_missing_directory_names_path(tmp_path):
    with pytest.raises(fmu.FMUBuildError, match="path"):
        fmu.export(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), tmp_path / "nope" / "x.fmu")


def test_write_through_symlink_and_old_file_kept_on_failure(tmp_path, monkeypatch):
    target = tmp_path / "real.fmu"
    target.write_bytes(b"old")
    link = tmp_path / "link.fmu"
    link.symlink_to(target)
    fmu.export(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), link)
    assert link.is_symlink() and zipfile.is_zipfile(target)
    import fmu._build as b

    def boom(*a, **k):
        raise OSError("disk full")
    monkeypatch.setattr(b.zipfile.ZipFile, "writestr", boom)
    target.write_bytes(b"old")
    with pytest.raises(OSError):
        fmu.export(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), target)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.fmu", "real.fmu"]


def test_static_gain(tmp_path):
    gain = control.StateSpace(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[2.0, -1.0]])
    for version in (2, 3):
        p = fmu.export(gain, tmp_path / f"gain{version}.fmu", fmi_version=version)
        assert validate_fmu(str(p)) == []


@pytest.mark.parametrize("version", [2, 3])
def test_fmutool_check(fmus, version):
    exe = require_tool("fmutool")
    proc = subprocess.run([exe, "-input", fmus[version], "-check"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
