"""Structure figures of the source tree: largest function complexity, longest module, function-level
imports, import cycles between modules.

Run from the repository root: ``python tools/structure_metrics.py [packages...]`` (default
``vibmodel fmu controllers``). Complexity is ruff's McCabe (C901) measure; the rest is read with
``ast`` (an import inside a function or method counts as function-level; the import graph
joins modules of the named packages (imports under ``if TYPE_CHECKING:`` left out: they never run), a cycle is a strongly connected component of two or more; the second count joins modules into their
subpackage, e.g. ``vibmodel.analysis``).
"""
from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path


def modules(packages: list[str]) -> dict[str, Path]:
    """Dotted module name → file, for every ``.py`` file below the packages."""
    out = {}
    for pkg in packages:
        for path in sorted(Path(pkg).rglob("*.py")):
            parts = list(path.with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _resolve(name: str, node: ast.ImportFrom | ast.Import, is_pkg: bool, known: dict[str, Path]) -> list[str]:
    """Modules ``node`` imports: ``from p import x`` names the module ``p.x`` when there is one, else ``p``."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    base = name.split(".")
    if node.level:
        base = base[: len(base) - node.level + (1 if is_pkg else 0)]
        prefix = ".".join(base + ([node.module] if node.module else []))
    else:
        prefix = node.module or ""
    return [f"{prefix}.{a.name}" if f"{prefix}.{a.name}" in known else prefix for a in node.names]


def _type_checking_only(tree: ast.Module) -> set[int]:
    """ids of the imports under ``if TYPE_CHECKING:`` (annotations only; they never run)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            out |= {id(n) for stmt in node.body for n in ast.walk(stmt)}
    return out


def imports(mods: dict[str, Path]) -> tuple[dict[str, set[str]], int]:
    """Import graph restricted to ``mods`` and the number of function-level imports."""
    graph: dict[str, set[str]] = {m: set() for m in mods}
    inner = 0
    for name, path in mods.items():
        tree = ast.parse(path.read_text())
        in_functions = {id(n) for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))
                        for n in ast.walk(f) if isinstance(n, (ast.Import, ast.ImportFrom))}
        inner += len(in_functions)
        typing_only = _type_checking_only(tree)
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)) and id(node) not in typing_only:
                for target in _resolve(name, node, path.name == "__init__.py", mods):
                    if target in mods and target != name:
                        graph[name].add(target)
    return graph, inner


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of two or more modules (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def max_complexity(packages: list[str]) -> tuple[int, str]:
    """Largest McCabe complexity (ruff C901 with threshold 0) and where."""
    res = subprocess.run(["ruff", "check", "--isolated", "--select", "C901", "--config",
                          "lint.mccabe.max-complexity=0", "--output-format", "json", *packages],
                         capture_output=True, text=True)
    best = (0, "")
    for item in json.loads(res.stdout or "[]"):
        words = item["message"].split()        # "`name` is too complex (N > 0)"
        n = int(words[-3].lstrip("("))
        if n > best[0]:
            best = (n, f"{item['filename'].split('/', 3)[-1]}:{item['location']['row']} {words[0]}")
    return best


def main(argv: list[str]) -> None:
    packages = argv or ["vibmodel", "fmu", "controllers"]
    mods = modules(packages)
    graph, inner = imports(mods)
    longest = max(mods.items(), key=lambda kv: len(kv[1].read_text().splitlines()))
    comp, where = max_complexity(packages)
    cyc = cycles(graph)
    pkg = {m: ".".join(m.split(".")[:2]) for m in mods}
    coarse: dict[str, set[str]] = {p: set() for p in pkg.values()}
    for m, targets in graph.items():
        coarse[pkg[m]] |= {pkg[t] for t in targets if pkg[t] != pkg[m]}
    pcyc = cycles(coarse)
    print(f"largest function complexity: {comp} ({where})")
    print(f"longest module: {len(longest[1].read_text().splitlines())} lines ({longest[1]})")
    print(f"function-level imports: {inner}")
    print(f"import cycles between modules: {len(cyc)}" + "".join(f"\n  {' <-> '.join(c)}" for c in cyc))
    print(f"import cycles between subpackages: {len(pcyc)}" + "".join(f"\n  {' <-> '.join(c)}" for c in pcyc))


if __name__ == "__main__":
    main(sys.argv[1:])
