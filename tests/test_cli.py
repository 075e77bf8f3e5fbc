"""The command line a new user meets: --version, bare usage, every --help, every plausible mistake."""
import argparse
import re
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg as sla

import vibmodel
from vibmodel.cli import build_parser


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "vibmodel.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_version_and_bare_usage():
    r = run("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"vibmodel {vibmodel.__version__}"
    r = run()
    assert r.returncode == 0 and r.stdout.startswith("usage: vibmodel")
    for name in ("modes", "report", "demo", "fmu", "damp"):
        assert name in r.stdout


def _subparsers():
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


#: words that state a unit (SI, or an explicit count / dimensionless ratio)
UNIT = re.compile(r"(\b(m|s|N|kg|Pa|Hz|dB|rad|degrees|count|dimensionless|number)\b|N·m|1/s)")


@pytest.mark.parametrize("name", list(_subparsers()))
def test_every_help_has_description_example_and_units(name):
    r = run(name, "--help")
    assert r.returncode == 0, r.stderr
    text = r.stdout
    lines = text.splitlines()
    # a one-line description right after the usage block
    desc = next(i for i, ln in enumerate(lines) if i > 0 and ln.strip() and not ln.startswith(" ")
                and not ln.startswith("usage"))
    assert len(lines[desc]) > 20 and not lines[desc].startswith(("options", "positional"))
    # an example that runs this very command
    assert "example:" in text
    example = text[text.index("example:"):]
    assert f"vibmodel {name}" in example
    # every numeric option states a unit or its default
    sub = _subparsers()[name]
    helps = {}
    for a in sub._actions:
        if not a.option_strings or a.help == argparse.SUPPRESS or (a.help is None and a.nargs == 0):
            continue
        formatted = sub.formatter_class(prog=sub.prog)._get_help_string(a) % {"default": a.default}
        helps[a.option_strings[-1]] = formatted
        numeric = a.type in (int, float) or hasattr(a.type, "interval") or \
            isinstance(a.default, (int, float)) and not isinstance(a.default, bool)
        if numeric:
            assert "default" in formatted or UNIT.search(formatted), f"{name} {a.option_strings}: {formatted!r}"
        assert " ".join(formatted.split())[:40] in " ".join(text.split()), f"{a.option_strings} not shown"


def test_inputs_paper_points_is_explained():
    r = run("fmu", "--help")
    t = " ".join(r.stdout.split())
    assert "paper-points" in t and "F1 along X" in t and "F3 along Z" in t


def _platform_toml(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text('schema = "vibmodel/1"\n[body\nmass = 1\n')
    good = tmp_path / "p.toml"
    good.write_text(vibmodel.dumps(vibmodel.paper_platform(0.2, (0.01,) * 3)))
    return bad, good


#: (arguments, what the one-line message must name); {tmp} is the test's folder
MISTAKES = [
    (["simulate", "{tmp}/p.toml", "--loads", "paper:1", "-o", "{tmp}/o.csv"], r"p\.toml is not an FMU"),
    (["fmu", "paper:i", "-o", "{tmp}/missing/x.fmu"], r"-o/--output: folder .*missing.* does not exist"),
    (["modes", "paper:"], r"'paper:' names no case"),
    (["modes", "paper:iv:rigid4"], r"rigid chain must be 1\.\.3, got 4"),
    (["response", "paper:iv:published", "--reading", "consistent"], r"--reading: 'consistent' conflicts .*published"),
    (["modes", "{tmp}/broken.toml"], r"broken\.toml: not valid TOML"),
    (["report", "paper:1", "-o", "{tmp}/nowhere/r.html"], r"-o/--output: folder .*nowhere"),
    (["response", "paper:1", "--loads", "paper:1", "-o", "{tmp}/nowhere/r.png"], r"-o/--output: folder .*nowhere"),
    (["paper-config", "-o", "{tmp}/nowhere/p.toml"], r"-o/--output: folder .*nowhere"),
    (["modes", "paper:v"], r"unknown paper case 'v'"),
    (["modes", "paper:i:stiff"], r"unknown paper option 'stiff'"),
    (["modes", "{tmp}/absent.toml"], r"absent\.toml: file not found"),
    (["static", "paper:i", "--wrench", "1,2,3"], r"--wrench: needs 6 values"),
    (["response", "paper:1", "--loads", "paper:8"], r"loads\.case"),
    (["response", "paper:1", "--loads", "case1"], r"--loads"),
    (["response", "paper:1", "--damping", "-0.1"], r"--damping: must be a finite number in \[0, 100\]"),
    (["response", "paper:1", "--t-end", "-1"], r"--t-end: must be a finite number in \(0, 1e\+09\] s"),
    (["fmu", "paper:i", "-o", "{tmp}/x.fmu", "--damping", "nan"], r"--damping: must be a finite number in \[0, 100\] dimensionless"),
    (["simulate", "{tmp}/none.fmu", "--loads", "paper:1", "-o", "{tmp}/o.csv"], r"FMU: file not found"),
    (["sweep", "paper:i", "--values", "1:2:3"], r"--param"),
    (["hexapod-config", "--height", "0"], r"--height: must be a finite number in \[1e-06, 1000\] m"),
    (["nonsense"], r"invalid choice: 'nonsense'"),
]


@pytest.mark.parametrize("argv,message", MISTAKES, ids=[" ".join(a[:2]) for a, _ in MISTAKES])
def test_mistake_is_exit_2_and_one_line(argv, message, tmp_path):
    _platform_toml(tmp_path)
    r = run(*[a.replace("{tmp}", str(tmp_path)) for a in argv])
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert re.search(message, lines[0]), lines[0]
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_static_text_has_wrenches_and_joint_motions_with_units():
    r = run("static", "paper:i", "--wrench", "0,0,-10,0,0,0")
    assert r.returncode == 0 and r.stderr == ""
    out = r.stdout
    assert "delta_Z" in out and " m\n" in out and " rad\n" in out
    assert "F_Z (N)" in out and "M_X (N·m)" in out
    # vertical load on the symmetric platform: each chain carries a third of F_Z = -10 N
    rows = [ln.split() for ln in out.splitlines() if ln.strip().startswith("A") and "B" in ln.split()[0]
            and len(ln.split()) == 7]
    assert len(rows) == 3 and all(abs(float(r[3]) + 10 / 3) < 1e-6 for r in rows)
    assert "joint motions" in out and re.search(r"A1B1C1_B1_delta\s+= [-+]\d\.\d+e[-+]\d+ m", out)


def test_results_on_stdout_diagnostics_on_stderr(tmp_path):
    r = run("response", "paper:1", "--t-end", "0.05", "--points", "11", "-o", str(tmp_path / "f.png"))
    assert r.returncode == 0 and "wrote" in r.stdout and r.stderr == ""
    r = run("paper-config", "-o", str(tmp_path / "p.toml"))
    assert r.returncode == 0 and "wrote" in r.stdout and r.stderr == ""
    r = run("modes", "paper:i", "--json")
    assert r.returncode == 0 and r.stdout.lstrip().startswith("{") and r.stderr == ""


def _pencil_eigenpulsations(platform):
    """Independent of the modal code: generalised symmetric eigenproblem of the assembled M, K."""
    m = platform.model()
    lam = sla.eigh(np.asarray(m.stiffness), np.asarray(m.mass), eigvals_only=True)
    return np.sqrt(np.clip(lam, 0, None))


def test_hexapod_defaults_six_nonzero_modes_and_cli_equals_api(tmp_path):
    api = vibmodel.hexapod_platform()
    p_ref = _pencil_eigenpulsations(api)
    assert p_ref.size == 6 and np.all(np.isfinite(p_ref))
    # non-singular: the smallest eigenpulsation is far from zero relative to the largest
    assert p_ref.min() > 1e-3 * p_ref.max()
    out = tmp_path / "h.toml"
    r = run("hexapod-config", "-o", str(out))
    assert r.returncode == 0, r.stderr
    cli = vibmodel.load(out)
    assert cli == api
    p_cli = np.sort(cli.model().modes().eigenpulsations)
    assert p_cli == pytest.approx(np.sort(p_ref), rel=1e-9)
    r = run("modes", str(out), "--json")
    import json
    d = json.loads(r.stdout)
    assert d["mechanism_dof"] == 0 and min(d["eigenpulsations"]) > 0


def test_radial_legs_are_the_singular_hexapod_the_defaults_avoid():
    """Legs in radial planes (platform_half_angle = 60° − base_half_angle) leave three zero-frequency
    motions (the issue's report of the former CLI defaults); the defaults have none."""
    for a in (10.0, 30.0):
        plat = vibmodel.hexapod_platform(base_half_angle=np.radians(a), platform_half_angle=np.radians(60 - a))
        p = _pencil_eigenpulsations(plat)
        assert np.sum(p < 1e-6 * p.max()) == 3
    assert plat.model().modes().mechanism_dof == 3
