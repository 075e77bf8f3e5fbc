"""The live report's WebAssembly module outside the browser (issue 23), run by wasmtime: the shipped module
matches its sources and zig rebuilds it byte for byte; it imports nothing; its eigenpulsations equal
``vibmodel modes`` of the platform file edited as text, its shapes are mass-normalised for the file's own
mass matrix, its FRF equals the second-order solve of ``vibmodel.analysis.transfer.frf``; bad values are
refused with the parameter named and the last good model kept."""
from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
import rtoml
from ci_tools import need_module
from live_tools import (
    HEXAPOD_PATHS,
    PAPER_PATHS,
    WasmModel,
    edited_file,
    file_modes,
    platform_files,
    relative_error,
)

import fmu
from fmu._wasm import WASM_DIR, WASM_FILE, build_wasm, wasm_module, wasm_source_hash
from vibmodel.analysis.transfer import frf
from vibmodel.commands.response import load_platform
from vibmodel.exporting import platform_parameter_file
from vibmodel.report.live import scalar_names, slider_bounds

ZETA = 0.005


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    need_module("wasmtime")
    return platform_files(tmp_path_factory.mktemp("live"))


def _model(path, paths):
    tape, build, _ = platform_parameter_file(load_platform(str(path)), paths.split(","), damping=ZETA)
    vm = WasmModel(wasm_module(), tape)
    # the tape keeps the FMU's names (body.centre[1] ... [3]); the page names them as the file does
    assert vm.names() == [e for p in build.parameters for e in fmu.Parameter(p.name, p.shape, p.start).element_names()]
    vm.names = lambda: [e for p in build.parameters for e in scalar_names(p.name, p.shape)]
    return vm, build


def test_shipped_module_matches_its_sources_and_imports_nothing():
    manifest = json.loads((WASM_DIR / "MANIFEST.json").read_text())
    assert manifest["source_hash"] == wasm_source_hash(), "stale module: run python -m fmu._wasm"
    data = (WASM_DIR / WASM_FILE).read_bytes()
    assert hashlib.sha256(data).hexdigest() == manifest["sha256"]
    wasmtime = need_module("wasmtime")
    mod = wasmtime.Module(wasmtime.Engine(), data)
    assert list(mod.imports) == []
    assert {"vm_load", "vm_rebuild", "vm_omega", "vm_shapes", "vm_frf", "vm_error"} <= {e.name for e in mod.exports}


def test_zig_rebuilds_the_module_byte_for_byte(tmp_path):
    need_module("ziglang")
    a = build_wasm(tmp_path / "a.wasm").read_bytes()
    b = build_wasm(tmp_path / "b.wasm").read_bytes()
    assert a == b == (WASM_DIR / WASM_FILE).read_bytes()


CASES = {
    "paper": (PAPER_PATHS, [{"body.mass": 12.5}, {"chains[0].bars[*].section.circle": 0.004},
                            {"body.mass": 3.0, "chains[0].bars[*].section.circle": 0.03, "damping.zeta": 0.05}]),
    "hexapod": (HEXAPOD_PATHS, [{"body.mass": 31.0}, {"materials.steel.E": 7.0e10, "body.centre[2]": -0.05},
                                {"chains[1].bars[1].section.tube[0]": 0.05, "chains[1].bars[1].section.tube[1]": 0.01,
                                 "body.centre[0]": 0.02}]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_eigenpulsations_equal_vibmodel_modes_of_the_edited_file(files, tmp_path, name):
    paths, edits = CASES[name]
    vm, _ = _model(files[name], paths)
    assert vm.loaded == 1, vm.error()
    names = vm.names()
    start = vm.params()
    for k, values in enumerate(edits):
        p = start.copy()
        for key, v in values.items():
            p[names.index(key)] = v
        assert vm.rebuild(p) == 1, vm.error()
        truth = file_modes(edited_file(files[name], values, tmp_path / f"{name}{k}.toml"))
        assert relative_error(vm.omega(), truth) < 1e-10
        assert not np.allclose(truth, file_modes(files[name]), rtol=1e-6) or set(values) == {"damping.zeta"}


def test_shapes_are_mass_normalised_for_the_files_mass_matrix(files, tmp_path):
    vm, _ = _model(files["hexapod"], HEXAPOD_PATHS)
    names = vm.names()
    p = vm.params()
    p[names.index("body.mass")] = 27.0
    p[names.index("body.centre[1]")] = 0.03
    assert vm.rebuild(p) == 1
    path = edited_file(files["hexapod"], {"body.mass": 27.0, "body.centre[1]": 0.03}, tmp_path / "h.toml")
    model = load_platform(str(path)).model()
    Phi, M, K = vm.shapes(), np.asarray(model.mass), np.asarray(model.stiffness)
    assert np.allclose(Phi.T @ M @ Phi, np.eye(6), atol=1e-10)
    assert np.allclose(Phi.T @ K @ Phi, np.diag(vm.omega() ** 2), rtol=1e-9, atol=1e-9 * vm.omega().max() ** 2)
    assert all(col[np.argmax(np.abs(col))] > 0 for col in Phi.T)      # the sign convention of vibmodel modes


@pytest.mark.parametrize("name", sorted(CASES))
def test_frf_equals_the_second_order_solve(files, tmp_path, name):
    paths, edits = CASES[name]
    vm, build = _model(files[name], paths)
    names, p = vm.names(), vm.params()
    values = edits[-1]
    for key, v in values.items():
        p[names.index(key)] = v
    assert vm.rebuild(p) == 1
    zeta = values.get("damping.zeta", ZETA)
    model = load_platform(str(edited_file(files[name], values, tmp_path / "e.toml"))).model()
    w = np.concatenate([np.geomspace(0.1, 3, 7) * vm.omega().min(), vm.omega() * (1 + zeta / 3)])
    H, outs, ins = frf(model, w, inputs="wrench", outputs=("displacement",), damping=zeta)
    assert list(outs) == list(build.output_names)
    Hw = vm.frf(w)
    # each channel against the geometric mean of the peaks of the driving-point channels of its output and
    # its input (theta_j <-> M_j, delta_j <-> F_j): a channel zero by symmetry is then judged on that scale
    P = np.abs(H).max(axis=0)
    dp = [3, 4, 5, 0, 1, 2]
    scale = np.sqrt(np.outer([P[o, dp[o]] for o in range(6)], [P[dp[i], i] for i in range(6)]))
    assert np.max(np.abs(Hw - H) / scale) < 1e-9


def test_bad_values_are_refused_naming_the_parameter_and_the_model_is_kept(files):
    vm, _ = _model(files["paper"], PAPER_PATHS)
    names, start = vm.names(), vm.params()
    assert vm.rebuild(start) == 1
    good = vm.omega()
    p = start.copy()
    p[names.index("body.mass")] = -1.0
    assert vm.rebuild(p) == -1
    assert names[vm.call("vm_bad")] == "body.mass" and vm.error() == "must be > 0"
    p = start.copy()
    p[names.index("damping.zeta")] = float("nan")
    assert vm.rebuild(p) == -1 and vm.error() == "must be finite"
    p = start.copy()
    p[names.index("chains[0].bars[*].section.circle")] = 1e-7        # ω_min / ω_max ≈ 4e-11 (docs/fmu.md)
    assert vm.rebuild(p) == 0
    assert vm.error().startswith("the platform is a mechanism")
    assert np.array_equal(vm.omega(), good)
    assert np.array_equal(vm.params(), start)


def test_live_option_refusals_name_the_option(files, tmp_path, run_cli):
    """A path the parametric FMU refuses, and a platform it cannot represent (joint dashpots are not modal
    damping), end in one line naming ``--live``, exit 2, before the report is computed."""
    out = str(tmp_path / "r.html")
    rc, _, err = run_cli(["report", str(files["paper"]), "--live", "body.mas", "-o", out])
    assert rc == 2 and "--live: body.mas: unknown parameter path" in err
    rc, _, err = run_cli(["report", str(files["paper"]), "--live", "chains[0].rigid", "-o", out])
    assert rc == 2 and "--live: chains[0].rigid: is a structural parameter" in err
    doc = rtoml.loads(files["hexapod"].read_text())
    for chain in doc["chains"]:
        chain["joints"][0].update(stiffness=50.0, damping=0.01)
    for material in doc["materials"].values():        # bars with mass: the dashpots act on coordinates
        material["density"] = 7850.0                  # that carry mass, so the platform itself is valid
    doc["strut_order"] = 2
    damped = tmp_path / "dashpots.toml"
    damped.write_text(rtoml.dumps(doc))
    rc, _, err = run_cli(["report", str(damped), "--live", "body.mass", "-o", out])
    assert rc == 2 and "--live: chains[0].joints[0].damping: the parametric model has modal damping only" in err
    assert not (tmp_path / "r.html").exists()


def test_slider_ranges_and_scalar_names():
    """The documented ranges (docs/report.md): positive 0.2–5× on a log scale, nonnegative 0–5× (0–1 from
    0), finite ± max(0.8 |start|, scale); scalars named 0-based, row-major, as the platform file indexes."""

    assert slider_bounds("positive", 10.0, 0.0) == (2.0, 50.0, True)
    assert slider_bounds("nonnegative", 0.01, 0.0) == (0.0, 0.05, False)
    assert slider_bounds("nonnegative", 0.0, 0.0) == (0.0, 1.0, False)
    assert slider_bounds("finite", 0.5, 0.1) == (0.09999999999999998, 0.9, False)
    assert slider_bounds("finite", 0.0, 0.1) == (-0.1, 0.1, False)
    assert scalar_names("body.centre", (3,)) == ["body.centre[0]", "body.centre[1]", "body.centre[2]"]
    assert scalar_names("body.inertia", (3, 3))[1] == "body.inertia[0][1]"
    assert scalar_names("body.mass", ()) == ["body.mass"]
