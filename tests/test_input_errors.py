"""Bad input gives exit status 2 and one line naming the field; mechanisms and locked platforms are
reported, never a traceback (platform files through the CLI)."""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import pytest
import rtoml

import vibmodel
from vibmodel import config


@pytest.mark.parametrize("mutation, path", [
    (lambda d: d["body"].__setitem__("mass", "10"), "body.mass"),
    (lambda d: d["chains"][0]["bars"][0]["section"].__setitem__("circle", float("nan")), "chains[0].bars[0].section.circle"),
    (lambda d: d["chains"][0]["bars"][1].__setitem__("from", [9.0, 9.0, 9.0]), "chains[0].bars[1].from"),
    (lambda d: d["chains"][1].__setitem__("name", d["chains"][0]["name"]), "chains[1].name"),
    (lambda d: d["chains"][0]["joints"][1].__setitem__("axis", [0.0, 0.0, 0.0]), "chains[0].joints[1].axis"),
    (lambda d: d["chains"][0]["joints"].append({"type": "universal", "at": [0.1, 0.0, 0.0],
                                                "axes": [[1.0, 0.0, 0.0], [-2.0, 0.0, 0.0]]}), "chains[0].joints[2].axes"),
    (lambda d: d["chains"][0]["bars"][0].__setitem__("to", d["chains"][0]["bars"][0]["from"]), "chains[0].bars[0].to"),
    (lambda d: d.__setitem__("chains", []), "chains"),
])
def test_bad_files_one_line_exit_2(tmp_path, run_cli, mutation, path):
    doc = config.to_dict(vibmodel.paper_platform())
    mutation(doc)
    f = tmp_path / "bad.toml"
    f.write_text(rtoml.dumps(doc))
    rc, out, err = run_cli(["modes", str(f), "--json"])
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and path in err and "Traceback" not in err


def test_mechanisms_and_locked(tmp_path, run_cli):
    base = vibmodel.paper_platform()
    two = dataclasses.replace(base, chains=base.chains[:2])
    f = tmp_path / "two.toml"
    config.save(two, f)
    rc, out, err = run_cli(["modes", str(f), "--json"])
    assert rc == 0 and json.loads(out)["mechanism_dof"] == 2
    rc, out, err = run_cli(["static", str(f), "--wrench", "1,0,0,0,0,0"])
    assert rc == 2 and "2 free motion" in err and len(err.strip().splitlines()) == 1
    locked = dataclasses.replace(base, chains=tuple(dataclasses.replace(c, rigid=True) for c in base.chains))
    config.save(locked, f)
    rc, out, err = run_cli(["modes", str(f)])
    assert rc == 2 and "locked" in err


@pytest.mark.parametrize("bad_type", ["[\"spherical\"]", "{ a = 1 }"])
def test_non_string_joint_type_is_an_input_error(tmp_path, run_cli, bad_type):
    """DEFECT: ``type = ["spherical"]`` (or a table) crashes with ``TypeError: unhashable type``
    in ``config._joint`` (``jt not in JOINT_TYPES``) instead of exit 2 naming the field."""
    text = config.dumps(vibmodel.paper_platform()).replace('{ type = "spherical"', "{ type = " + bad_type, 1)
    f = tmp_path / "bad.toml"
    f.write_text(text)
    rc, out, err = run_cli(["modes", str(f)])
    assert rc == 2 and "chains[0].joints[0].type" in err


def test_directory_instead_of_file_is_an_input_error(tmp_path):
    """DEFECT: ``vibmodel modes /some/dir`` prints an IsADirectoryError traceback (exit 1);
    ``config.load`` only catches FileNotFoundError and UnicodeDecodeError."""
    r = subprocess.run([sys.executable, "-m", "vibmodel.cli", "modes", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_dumps_escapes_del_character():
    """DEFECT: a name containing U+007F (valid in a file as "\\u007f") is written raw by
    ``dumps`` (json.dumps does not escape DEL) and the written file no longer parses."""
    p = dataclasses.replace(vibmodel.paper_platform(), name="a\x7fb")
    assert config.loads(config.dumps(p)) == p


@pytest.mark.parametrize("section", [{"circle": 1e-100}, {"circle": 1e100},
                                     {"A": 7.85e-5, "Ix": 1e-300, "Iy": 4.9e-10, "Iz": 4.9e-10}])
def test_extreme_but_positive_sections_never_traceback(tmp_path, section):
    """DEFECT: positive, finite section values whose derived properties under/overflow
    (d⁴ = 0, d⁴ = inf) or whose compliance ratio exceeds ~1e16 crash with ZeroDivisionError,
    OverflowError or LinAlgError tracebacks (the CLI only catches VibmodelError)."""
    doc = config.to_dict(vibmodel.paper_platform())
    doc["chains"][0]["bars"][0]["section"] = section
    f = tmp_path / "x.toml"
    f.write_text(rtoml.dumps(doc))
    r = subprocess.run([sys.executable, "-m", "vibmodel.cli", "modes", str(f), "--json"], capture_output=True, text=True)
    assert "Traceback" not in r.stderr and r.returncode in (0, 2)
    assert "nan" not in r.stdout.lower()
