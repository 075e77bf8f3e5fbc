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

import ci_tools
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("vibmodel", "fmu", "controllers")
#: top-level modules that may be imported inside a function: heavy or optional and needed only by some
#: calls (timings in docs/architecture.md); everything else is imported at the top of its module.
LAZY_ALLOWED = ("control", "matplotlib", "scipy.optimize", "casadi", "distributed", "fmpy", "tqdm",
                # import python-control / CasADi at their top: `damp --help`, `ssp --help` and `demo --help`
                # (whose stages include damp's) would pay seconds for them
                "controllers", "fmu", "vibmodel.report.damping", "vibmodel.report.strut_damping",
                # the UFF reader (0.5 s to import): only UFF input needs it
                "pyuff",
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


#: the largest cyclomatic complexity of a function, counted as radon counts it (every ``and``/``or``,
#: comprehension ``if`` and conditional expression adds one; ruff's C901 does not count them)
MAX_COMPLEXITY = 15


def complex_functions(directory: Path, limit: int = MAX_COMPLEXITY) -> list[str]:
    """``file:line name complexity`` of every function or method below ``directory`` above ``limit``."""
    complexity = ci_tools.need_module("radon.complexity")

    def functions(blocks: list, nested: bool = False) -> list:
        # radon lists the functions and the methods of top-level classes (each with its closures); the
        # methods of a nested class only inside it
        out = []
        for b in blocks:
            if hasattr(b, "methods"):
                out += functions((b.methods if nested else []) + b.inner_classes, True)
            else:
                out += [b, *functions(b.closures, True)]
        return out
    return [f"{path.relative_to(directory.parent)}:{b.lineno} {b.fullname} {b.complexity}"
            for path in sorted(directory.rglob("*.py")) for b in functions(complexity.cc_visit(path.read_text()))
            if b.complexity > limit]


@pytest.mark.parametrize("package", PACKAGES)
def test_functions_are_simple(package):
    bad = complex_functions(ROOT / package)
    assert bad == [], (f"functions of {package} above complexity {MAX_COMPLEXITY} (radon, and/or counted; split "
                       "them into well-named steps):\n" + "\n".join(bad))


def test_complexity_scan_counts_boolean_operators(tmp_path):
    """The scanner itself: 15 decisions pass; an ``and`` or an ``or`` more fails, in a function or a method."""
    body = "".join(f"    if y{i}:\n        pass\n" for i in range(14))          # 1 + 14 = 15
    method = "".join("    " + line + "\n" for line in (body + "    x = z or z\n").splitlines())
    src = (f"def ok():\n{body}\n\ndef too(z):\n{body}    if z and z:\n        pass\n\n\n"
           f"class C:\n    def m(self, z):\n{method}")
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "probe.py").write_text(src)
    lines = src.splitlines()
    too, m = lines.index("def too(z):") + 1, lines.index("    def m(self, z):") + 1
    assert complex_functions(tmp_path / "pkg") == [f"pkg/probe.py:{too} too 17", f"pkg/probe.py:{m} C.m 16"]
