"""A lean run time (issue 20, items 2 and 3): no toolchain, no SLICOT and no heavy import where they are
not needed.

* ``fmu.export`` and ``vibmodel fmu`` work without ``ziglang`` (the optional extra ``build``) from the
  shipped runtime binaries; a rebuild asked without it is one clear error naming the extra;
* the MIMO disk margin of ``vibmodel damp``'s report says it needs ``slycot`` (the extra ``robust``)
  instead of failing, and the SISO one (no SLICOT needed) is the closed form;
* ``vibmodel --version`` / ``--help`` import no NumPy; ``vibmodel modes`` imports none of the heavy
  optional packages.

Each case runs in a fresh interpreter where the package is hidden (``sys.modules[name] = None`` makes
its import fail and ``importlib.util.find_spec`` return None, as when it is not installed).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def python(code: str, *args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    full = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]), **(env or {}))
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=full, timeout=600)


def hidden(*names: str) -> str:
    return "import sys\n" + "".join(f"sys.modules[{n!r}] = None\n" for n in names)


CLI = "from vibmodel.cli import main\nsys.exit(main())\n"


def test_export_and_cli_fmu_without_ziglang(tmp_path):
    code = hidden("ziglang") + (
        "import importlib.util, control, fmpy, fmu\n"
        "assert importlib.util.find_spec('ziglang') is None\n"
        "s = control.ss([[-1.0, 2.0], [-2.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])\n"
        f"p = fmu.export(s, {str(tmp_path / 'x.fmu')!r})\n"
        "r = fmpy.simulate_fmu(str(p), stop_time=1.0, output_interval=0.1)\n"
        "print(len(r))\n")
    proc = python(code)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "11"
    proc = python(hidden("ziglang") + CLI, "fmu", "paper:i", "-o", str(tmp_path / "p.fmu"))
    assert proc.returncode == 0 and (tmp_path / "p.fmu").is_file(), proc.stderr


def test_rebuild_without_ziglang_names_the_extra(tmp_path):
    env = {"VIBMODEL_FMU_NO_SHIPPED": "1", "VIBMODEL_FMU_CACHE": str(tmp_path / "cache")}
    proc = python(hidden("ziglang") + CLI, "fmu", "paper:i", "-o", str(tmp_path / "p.fmu"), env=env)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install 'vibmodel[build]'" in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "p.fmu").exists()


def test_disk_margin_without_slycot():
    """MIMO: a note naming the extra (never a None that would read as an infinite margin); SISO: the
    closed form α = 1 / max |S(jω) − ½| of L = k/(s+1), S = (s+1)/(s+1+k), computed here by hand."""
    code = hidden("slycot") + (
        "import json, control, numpy as np\n"
        "from vibmodel.report.damping import disk_margins\n"
        "w = np.logspace(-2, 3, 400)\n"
        "mimo = control.ss(-np.eye(2), np.eye(2), np.array([[2.0, 0.5], [0.1, 3.0]]), np.zeros((2, 2)))\n"
        "siso = control.ss([[-1.0]], [[1.0]], [[4.0]], [[0.0]])\n"
        "print(json.dumps([disk_margins(mimo, w), disk_margins(siso, w)]))\n")
    proc = python(code)
    assert proc.returncode == 0, proc.stderr
    mimo, siso = json.loads(proc.stdout)
    assert mimo["disk_margin"] is None and "pip install 'vibmodel[robust]'" in mimo["disk_margin_note"]
    w = np.logspace(-2, 3, 400)
    s = 1j * w
    alpha = 1 / np.max(np.abs((s + 1) / (s + 5) - 0.5))
    assert "disk_margin_note" not in siso
    assert abs(siso["disk_margin"] - alpha) < 1e-9 * alpha


HEAVY = ("control", "scipy.optimize", "fmpy", "tqdm", "matplotlib", "casadi", "slycot", "fmu", "controllers")


def test_version_and_help_import_no_numpy():
    code = ("import sys, contextlib, io\nfrom vibmodel.cli import main\n"
            "for argv in (['--version'], ['--help'], []):\n"
            "    with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
            "        main(argv)\n"
            "print(sorted(m for m in ('numpy', 'scipy') + " + repr(HEAVY) + " if m in sys.modules))\n")
    proc = python(code)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


def test_modes_imports_no_heavy_package():
    code = ("import sys, contextlib, io\nfrom vibmodel.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
            "    status = main(['modes', 'paper:iv', '--json'])\n"
            "assert status == 0 and out.getvalue().startswith('{')\n"
            "print(sorted(m for m in " + repr(HEAVY) + " if m in sys.modules))\n")
    proc = python(code)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


def test_public_api_is_lazy_but_complete():
    """``import vibmodel`` imports no NumPy; every name of ``__all__`` (and the sub-packages) resolves."""
    code = ("import sys, vibmodel\nassert 'numpy' not in sys.modules, 'numpy imported by import vibmodel'\n"
            "missing = [n for n in vibmodel.__all__ if getattr(vibmodel, n, None) is None]\n"
            "assert not missing, missing\n"
            "assert callable(vibmodel.config.to_dict) and set(vibmodel.__all__) <= set(dir(vibmodel))\n"
            "m = vibmodel.paper_platform().model()\n"
            "print(vibmodel.statespace(m).nstates)\n")
    proc = python(code)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "12"
