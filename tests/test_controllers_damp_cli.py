"""``vibmodel damp`` on the command line: every option checked before the design (one line, exit 2),
the output folder preflighted, and the designs the issue found failing for no reason."""
import json
import subprocess
import sys
import zipfile

import numpy as np
import pytest


def run(*args):
    return subprocess.run([sys.executable, "-m", "vibmodel.cli", "damp", *args], capture_output=True, text=True)


@pytest.mark.parametrize("args, field", [
    (["--peak-reduction-db", "1e6"], "--peak-reduction-db"),
    (["--peak-reduction-db", "nan"], "--peak-reduction-db"),
    (["--max-force", "-1"], "--max-force"),
    (["--max-force", "inf"], "--max-force"),
    (["--min-damping", "0.95"], "--min-damping"),
    (["--structural-damping", "1.5"], "--structural-damping"),
    (["--order", "3"], "--order"),                                           # order without a dynamic structure
    (["--structure", "dynamic", "--order", "0"], "--order"),
    (["--structure", "dynamic", "--sensors", "platform-points"], "--sensors"),
    (["--objective", "min-damping", "--sensors", "platform-points"], "--sensors"),
])
def test_bad_options_are_one_line_exit_2(tmp_path, args, field):
    r = run("paper:iv", *args, "-o", str(tmp_path / "out"))
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()                               # nothing written, nothing designed


def test_output_that_is_a_file_fails_before_the_design(tmp_path):
    f = tmp_path / "existing"
    f.write_text("keep me")
    r = run("paper:iv", "-o", str(f))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--output" in r.stderr
    assert f.read_text() == "keep me"


@pytest.mark.timeout(120)
def test_point_actuators_min_damping_with_force_limit(tmp_path):
    """Issue 13: ``--actuators points --objective min-damping --max-force 1e3`` used to stop with 'the
    force limit 1000 N is too low (the initial design needs 5.89 N)'. Now it designs (static gain on
    the six point velocities), the forces respect the limit, and the numbers agree with numpy."""
    out = tmp_path / "pts"
    r = run("paper:iv", "--actuators", "points", "--objective", "min-damping", "--max-force", "1e3", "-o", str(out),
            "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["structure"] == "static" and s["sensors"] == "rates" and s["actuators"] == "points"
    assert max(s["peak_force_harmonic_bound"]) <= 1e3 and s["worst_case_min_damping_ratio"] > 0.1
    z = np.load(out / "closed_loop.npz")
    ev = np.linalg.eigvals(z["A"])
    assert np.max(ev.real) < 0
    assert float(np.min(-ev.real / np.abs(ev))) == pytest.approx(s["nominal_min_damping_ratio"], rel=1e-9)
    names = zipfile.ZipFile(out / "controller.fmu").read("modelDescription.xml").decode()
    assert 'name="u_P1Z"' in names and 'name="v_P1Z"' in names


@pytest.mark.timeout(120)
def test_dynamic_controller_outputs(tmp_path):
    """The joint dampers (``--structure decentralised``) are a 3-state controller: every output is
    written, the report describes a dynamic controller, the FMU carries its states, and the JSON's
    ζ_min equals numpy's eigenvalues of the written closed loop."""
    out = tmp_path / "dec"
    r = run("paper:iv", "--structure", "decentralised", "--objective", "min-damping", "-o", str(out), "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["order"] == 3 and s["structure"] == "decentralised" and s["sensors"] == "rates"
    for f in ("controller.npz", "controller.fmu", "closed_loop.npz", "damp_report.html", "damp.json"):
        assert (out / f).stat().st_size > 0, f
    ev = np.linalg.eigvals(np.load(out / "closed_loop.npz")["A"])
    assert float(np.min(-ev.real / np.abs(ev))) == pytest.approx(s["nominal_min_damping_ratio"], rel=1e-9)
    assert "A dynamic controller" in (out / "damp_report.html").read_text()
    md = zipfile.ZipFile(out / "controller.fmu").read("modelDescription.xml").decode()
    assert 'name="xc_0"' in md and "controller state" in md


def test_unreachable_damping_names_the_option(tmp_path):
    r = run("paper:iv", "--structure", "decentralised", "-o", str(tmp_path / "x"))     # h2 with ζ >= 10 %
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--min-damping" in r.stderr
