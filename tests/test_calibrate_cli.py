"""``vibmodel calibrate`` (issue 22): JSON contract, the updated file and report, UFF 58 input, natural
frequencies, and every bad input as one line naming the field, exit 2, no output file left behind."""
import json
import math

import numpy as np
import pytest

import vibmodel
from vibmodel.analysis.calibration import MeasuredFRF, read_uff, write_frf_csv
from vibmodel.analysis.transfer import frf

PATHS = "body.mass,chains[*].bars[*].material.E,damping.zeta"
PAIRS = (("delta_X", "F_X"), ("delta_Z", "F_Z"), ("theta_Z", "M_Z"))
TRUE_MASS, TRUE_E, TRUE_ZETA = 21.0, 2.0e11, 0.012


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A nominal hexapod file, and noise-free FRFs (CSV) of the hexapod with another mass, modulus, damping."""
    d = tmp_path_factory.mktemp("cal")
    vibmodel.save(vibmodel.hexapod_platform(), d / "hexapod.toml")
    truth = vibmodel.hexapod_platform(mass=TRUE_MASS, inertia=(0.45, 0.45, 0.9), E=TRUE_E)
    w = np.geomspace(300, 12000, 90)
    H, outs, ins = frf(truth.model(), w, outputs=("displacement", "acceleration"), damping=TRUE_ZETA)
    pairs = PAIRS + (("delta_Y_ddot", "F_Y"),)
    data = MeasuredFRF(w, pairs, np.column_stack([H[:, outs.index(o), ins.index(i)] for o, i in pairs]))
    (d / "frf.csv").write_text(write_frf_csv(data))
    return d, data


def test_json_contract_and_recovery(files, run_cli, tmp_path):
    d, _ = files
    out = tmp_path / "updated.toml"
    rc, stdout, err = run_cli(["calibrate", str(d / "hexapod.toml"), "--measured", str(d / "frf.csv"),
                               "--parameters", PATHS, "--json", "-o", str(out)])
    assert rc == 0, err
    doc = json.loads(stdout)
    assert {"parameters", "correlation", "status", "iterations", "cost"} <= set(doc)
    assert list(doc["parameters"]) == PATHS.split(",")
    for path, truth in zip(PATHS.split(","), (TRUE_MASS, TRUE_E, TRUE_ZETA), strict=True):
        p = doc["parameters"][path]
        assert set(p) >= {"initial", "value", "std", "ci95"}
        assert p["value"] == pytest.approx(truth, rel=1e-6)
        assert p["initial"] != pytest.approx(truth, rel=1e-3)
        assert len(p["ci95"]) == 2 and p["ci95"][0] <= p["value"] <= p["ci95"][1]
    assert np.shape(doc["correlation"]) == (3, 3)
    assert doc["status"] == "converged" and doc["iterations"] >= 1
    back = vibmodel.load(out)
    assert back.body.mass == pytest.approx(TRUE_MASS, rel=1e-6)
    assert back.chains[0].bars[0].material.E == pytest.approx(TRUE_E, rel=1e-6)
    text = out.read_text()
    assert text.startswith("# updated by vibmodel calibrate") and "#   damping.zeta = " in text


def test_report_has_the_calibration_section(files, run_cli, tmp_path):
    d, _ = files
    rep = tmp_path / "cal.html"
    rc, _, err = run_cli(["calibrate", str(d / "hexapod.toml"), "--measured", str(d / "frf.csv"),
                          "--parameters", "body.mass", "--report", str(rep)])
    assert rc == 0, err
    html = rep.read_text()
    assert "<section id='calibration'>" in html
    assert html.count("<svg class='bode'") == len(PAIRS) + 2          # 4 channels + the residual figure
    assert "sensitivity" in html and "body.mass" in html
    assert "http://" not in html.replace("http://www.w3.org", "")    # self-contained


def test_uff58_input_with_signed_directions(files, run_cli, tmp_path):
    """UFF records written by pyuff (response direction −3, i.e. −Z, with the sign in the data) are read to
    the model's channels and calibrate like the CSV."""
    pyuff = pytest.importorskip("pyuff")
    d, data = files
    sets = []
    dirs = {"delta_X": 1, "delta_Z": -3, "theta_Z": 6}
    forces = {"F_X": 1, "F_Z": 3, "M_Z": 6}
    for c, (o, i) in enumerate(PAIRS):
        sign = np.sign(dirs[o])
        sets.append(pyuff.prepare_58(func_type=4, rsp_node=1, rsp_dir=dirs[o], ref_node=1, ref_dir=forces[i],
                                     ord_data_type=6, data=sign * data.H[:, c], x=data.omega / (2 * np.pi),
                                     abscissa_spec_data_type=18, ordinate_spec_data_type=8, orddenom_spec_data_type=13,
                                     abscissa_axis_units_lab="Hz", binary=1, id1=f"{o}/{i}"))
    path = tmp_path / "frf.uff"
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    got = read_uff(path)
    assert got.channels == PAIRS
    assert np.allclose(got.H, data.H[:, :3], rtol=1e-12, atol=0)
    rc, stdout, err = run_cli(["calibrate", str(d / "hexapod.toml"), "--measured", str(path),
                               "--parameters", PATHS, "--json"])
    assert rc == 0, err
    assert json.loads(stdout)["parameters"]["body.mass"]["value"] == pytest.approx(TRUE_MASS, rel=1e-6)
    rc, _, err = run_cli(["calibrate", str(d / "hexapod.toml"), "--measured", str(path), "--uff-nodes", "2,1",
                          "--parameters", "body.mass"])
    assert rc == 2 and "measured: record 1: rsp_node 1 is not mapped (--uff-nodes 2,1)" in err
    wrong = tmp_path / "mm.uff"
    pyuff.UFF(str(wrong)).write_sets([pyuff.prepare_58(
        func_type=4, rsp_node=1, rsp_dir=3, ref_node=1, ref_dir=3, ord_data_type=6, data=data.H[:, 1] * 1e3,
        x=data.omega / (2 * np.pi), abscissa_spec_data_type=18, ordinate_spec_data_type=8, orddenom_spec_data_type=13,
        abscissa_axis_units_lab="Hz", ordinate_axis_units_lab="mm/N", binary=1)], mode="add")
    rc, _, err = run_cli(["calibrate", str(d / "hexapod.toml"), "--measured", str(wrong), "--parameters", "body.mass"])
    assert rc == 2 and "measured: record 1: ordinate unit 'mm/N', expected the SI unit 'm/N' of delta_Z/F_Z" in err


def test_natural_frequencies_alone(files, run_cli, tmp_path):
    """Natural frequencies of the hexapod with another modulus (CSV with shape columns left out): E found."""
    d, _ = files
    md = vibmodel.hexapod_platform(E=TRUE_E).model().modes()
    path = _csv(tmp_path, "mode,frequency_hz\n" + "".join(
        f"{k},{float(p) / (2 * math.pi)!r}\n" for k, p in enumerate(sorted(md.eigenpulsations))), "modes.csv")
    rc, stdout, err = run_cli(["calibrate", str(d / "hexapod.toml"), "--modes", path,
                               "--parameters", "chains[*].bars[*].material.E", "--json"])
    assert rc == 0, err
    assert json.loads(stdout)["parameters"]["chains[*].bars[*].material.E"]["value"] == pytest.approx(TRUE_E, rel=1e-9)


def _csv(tmp_path, text, name="bad.csv"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


GOOD_HEAD = "frequency_hz,delta_Z/F_Z.re,delta_Z/F_Z.im\n"
ROWS = "100,1e-8,0\n200,2e-8,-1e-9\n300,1e-8,-2e-9\n"


@pytest.mark.parametrize("text, message", [
    ("", "measured: the file is empty"),
    ("# only a comment\n\n", "measured: the file is empty"),
    (GOOD_HEAD, "measured: line 1: a header and no data rows"),
    ("frequency_hz,delta_Q/F_Z.re,delta_Q/F_Z.im\n" + ROWS, "measured: channel delta_Q/F_Z: unknown output 'delta_Q'"),
    ("frequency_hz,delta_Z/F_Q.re,delta_Z/F_Q.im\n" + ROWS, "measured: channel delta_Z/F_Q: unknown input 'F_Q'"),
    ("frequency_khz,delta_Z/F_Z.re,delta_Z/F_Z.im\n" + ROWS, "measured: line 1: first column 'frequency_khz'"),
    ("frequency_hz,delta_Z/F_Z.re [mm/N],delta_Z/F_Z.im\n" + ROWS, "measured: line 1: column 'delta_Z/F_Z.re [mm/N]': "
                                                                  "unit 'mm/N', expected the SI unit 'm/N'"),
    ("frequency_hz,delta_Z/F_Z.re\n100,1\n", "measured: line 1: channel delta_Z/F_Z has no .im column"),
    (GOOD_HEAD + "100,1e-8,0\n300,1e-8,0\n200,1e-8,0\n", "measured: line 4: frequencies must increase strictly"),
    (GOOD_HEAD + "100,1e-8,0\n200,nan,0\n", "measured: line 3: column 'delta_Z/F_Z.re': not a finite number"),
    (GOOD_HEAD + "100,1e-8,0\n200,abc,0\n", "measured: line 3: column 'delta_Z/F_Z.re': not a number"),
    (GOOD_HEAD + "100,1e-8\n", "measured: line 2: 2 values, the header has 3 columns"),
    (GOOD_HEAD + "-5,1e-8,0\n", "measured: line 2: frequency must be >= 0"),
])
def test_bad_measured_data(files, run_cli, tmp_path, text, message):
    d, _ = files
    out = tmp_path / "updated.toml"
    rc, stdout, err = run_cli(["calibrate", str(d / "hexapod.toml"), "--measured", _csv(tmp_path, text),
                               "--parameters", "body.mass", "-o", str(out), "--report", str(tmp_path / "r.html")])
    assert rc == 2
    assert err.count("\n") == 1 and message in err, err
    assert not out.exists() and not (tmp_path / "r.html").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv"]        # nothing half-written


@pytest.mark.parametrize("args, message", [
    (["--parameters", "body.mas"], "--parameters: 'body.mas': unknown parameter path"),
    (["--parameters", "chains[7].bars[0].section.circle"], "--parameters: 'chains[7].bars[0].section.circle'"),
    (["--parameters", ","], "--parameters: no parameter path given"),
    (["--parameters", "body.mass", "--bounds", "body.mass=30:10"], "--bounds: body.mass: needs LO < HI"),
    (["--parameters", "body.mass", "--bounds", "body.mass=1:x"], "--bounds: expected PATH=LO:HI"),
    (["--parameters", "body.mass", "--bounds", "body.mass=25:40"], "--bounds: body.mass: the start [20.0] is outside"),
    (["--parameters", "body.mass", "--bounds", "damping.zeta=0:1"], "--bounds: 'damping.zeta' is not one of"),
    (["--parameters", "body.mass", "--uff-nodes", "1"], "--uff-nodes: expected two node numbers"),
])
def test_bad_options(files, run_cli, tmp_path, args, message):
    d, _ = files
    out = tmp_path / "updated.toml"
    rc, _, err = run_cli(["calibrate", str(d / "hexapod.toml"), "--measured", str(d / "frf.csv"), *args,
                          "-o", str(out)])
    assert rc == 2
    assert err.count("\n") == 1 and message in err, err
    assert not out.exists()


def test_no_data_at_all(files, run_cli):
    d, _ = files
    rc, _, err = run_cli(["calibrate", str(d / "hexapod.toml"), "--parameters", "body.mass"])
    assert rc == 2 and "--measured: give measured FRFs" in err


def test_bad_modes_file(files, run_cli, tmp_path):
    d, _ = files
    rc, _, err = run_cli(["calibrate", str(d / "hexapod.toml"), "--modes", _csv(tmp_path, "mode,f\n1,2\n"),
                          "--parameters", "body.mass"])
    assert rc == 2 and "modes: line 1: the header must start mode,frequency_hz" in err
