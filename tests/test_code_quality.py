"""The code-quality contract of pyproject.toml holds: ruff, mypy and import-linter pass, and the only
imports inside functions are the deliberately lazy heavy ones (docs/architecture.md).

Each check runs per package (``vibmodel``, ``fmu``, ``controllers``) so a failure names the package and
the tool's own report. In CI a missing tool fails (see ``require_tool`` in conftest.py).
"""
from __future__ import annotations

import ast
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("vibmodel", "fmu", "controllers")
#: top-level modules that may be imported inside a function: heavy or optional and needed only by some
#: calls (timings in docs/architecture.md); everything else is imported at the top of its module.
LAZY_ALLOWED = ("control", "matplotlib", "scipy.optimize", "casadi", "distributed", "fmpy", "tqdm",
                # import python-control / CasADi at their top: `damp --help`, `ssp --help` and `demo --help`
                # (whose stages include damp's) would pay seconds for them
                "controllers", "fmu", "vibmodel.report.damping",
                # each exists on one platform only: imported where it is used
                "msvcrt", "fcntl")
#: file → modules that only that file may import inside a function: the entry point imports NumPy only once
#: a command runs, so that `vibmodel --version` and `vibmodel --help` start without it
LAZY_ALLOWED_IN = {"vibmodel/cli.py": ("numpy",)}

def run(cmd: list[str]) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)


def report(proc: subprocess.CompletedProcess, limit: int = 6000) -> str:
    return (proc.stdout + proc.stderr)[-limit:]


@pytest.mark.parametrize("package", PACKAGES)
def test_ruff_clean(package, require_tool):
    proc = run([require_tool("ruff"), "check", "--output-format", "concise", package])
    assert proc.returncode == 0, f"ruff finds problems in {package}:\n{report(proc)}"


@pytest.mark.timeout(900)
@pytest.mark.parametrize("package", PACKAGES)
def test_mypy_clean(package, require_tool):
    # errors of imported packages are reported by their own run, not this one
    proc = run([require_tool("mypy"), "--follow-imports=silent", "--no-error-summary", package])
    assert proc.returncode == 0, f"mypy finds problems in {package}:\n{report(proc)}"


def test_import_contract(require_tool):
    proc = run([require_tool("lint-imports"), "--no-cache"])
    broken = [line for line in proc.stdout.splitlines() if line.rstrip().endswith("BROKEN")]
    assert proc.returncode == 0, f"import-linter contracts broken: {broken}\n{report(proc)}"


def function_level_imports(directory: Path) -> list[str]:
    """``file:line module`` of every import statement inside a function below ``directory``."""
    out = []
    for path in sorted(directory.rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        for fn in ast.walk(tree):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom):
                    names = ["." * node.level + (node.module or "")]
                else:
                    continue
                out += [f"{path.relative_to(directory.parent)}:{node.lineno} {n}" for n in names]
    return out


@pytest.mark.parametrize("package", PACKAGES)
def test_only_heavy_optional_imports_are_lazy(package):
    def allowed(entry: str) -> bool:
        where, module = entry.split()
        here = LAZY_ALLOWED + LAZY_ALLOWED_IN.get(where.rsplit(":", 1)[0], ())
        return any(module == m or module.startswith(m + ".") for m in here)
    bad = [e for e in function_level_imports(ROOT / package) if not allowed(e)]
    assert bad == [], f"imports inside functions of {package} (move them to the top of the module):\n" + "\n".join(bad)


def test_function_level_import_scan_sees_imports(tmp_path):
    """The scanner itself: it reports imports inside functions and methods, not module-level ones."""
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "probe.py").write_text(
        "import os\n\ndef f():\n    import json\n\nclass C:\n    def m(self):\n        from . import x\n")
    found = function_level_imports(tmp_path / "pkg")
    assert found == ["pkg/probe.py:4 json", "pkg/probe.py:8 ."]
