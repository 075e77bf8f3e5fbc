"""Mutation fuzzing of platform files and the CLI: mutators, runners and the outcome classifier.

Shared by tests/test_fuzz_cli.py (hypothesis drives the choices, ~3,000 files per CI run) and
benchmarks/fuzz_cli.py (a seeded ``random.Random`` drives them, for long runs).

The contract checked (issue 13): every run ends in one of the *allowed* classes

* ``ok``            exit 0, stdout is JSON with only finite numbers, and consistent: ``dof``
  eigenpulsations, descending, ≥ 0, exactly ``mechanism_dof`` of them zero (modes), a 6-vector
  displacement (static), one value per time point for every output (response); stderr empty or
  the one mechanism warning line;
* ``error-field``   exit 2, empty stdout, one stderr line ``vibmodel <cmd>: error: <field>: <what>``;
* ``error-physics`` exit 2, one line reporting a mechanism (statics) or locked rigid chains;

and every other outcome is a failure class (``internal``, ``error-unnamed``, ``multi-line``,
``nan-json``, ``bad-json``, ``inconsistent``, ``stdout-on-error``, ``warning``, ``exception``).
"""
from __future__ import annotations

import copy
import io
import json
import math
import os
import re
import subprocess
import sys
from collections.abc import Callable, Sequence
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from typing import Any

import rtoml

import vibmodel
from vibmodel import config

ALLOWED = frozenset({"ok", "error-field", "error-physics"})

HOSTILE: tuple = (
    0, 0.0, -0.0, -1, 1, 2, 1e-300, 5e-324, 1e-35, 1e35, 1e308, -1e308, 1e200, 1e-200, 1e-9, 1e9, 1e7,
    math.nan, math.inf, -math.inf, True, False, "", "steel", "x" * 300, "spherical", "prismatic",
    "revolute", "universal", "planar", "clamped", "cylindrical", "consistent", "vibmodel/1",
    [], [0], [1.0, 2.0, 3.0], [0.0, 0.0, 0.0], [1, 2, 3, 4], [[1.0, 0.0, 0.0]] * 3, [[1.0, 0.0, 0.0]] * 2,
    {}, {"circle": 0.01}, {"tube": [0.02, 0.01]}, {"rectangle": [0.01, 0.02]}, 2**63 - 1, -(2**63),
    [1e308, 1e308, 1e308], [1e-300, 0.0, 0.0], [1e200, 0.0, 0.0], ["a", "b", "c"],
    # the fields of this round: joint stiffness / damping shapes, 6×6 flexure matrices, densities, orders
    "flexure", 1e100, 1e101, -1e-300, [1.0] * 6, [0.0] * 6, [-1.0, 1.0, 1.0, 1.0, 1.0, 1.0], [math.nan] * 6,
    [[1.0 if i == j else 0.0 for j in range(6)] for i in range(6)],
    [[1.0 if i == j else (0.5 if j == i + 1 else 0.0) for j in range(6)] for i in range(6)],   # not symmetric
    [[1.0 if i == j else 2.0 for j in range(6)] for i in range(6)],                            # not PSD
    [[1e308] * 6 for _ in range(6)], [[1.0] * 5 for _ in range(6)], 64, 65, 1.5, 2**70,
)


class Chooser:
    """What a mutator may ask for; implemented over hypothesis ``data`` or ``random.Random``."""

    def choice(self, seq: Sequence[Any]) -> Any:
        raise NotImplementedError

    def integer(self, lo: int, hi: int) -> int:
        raise NotImplementedError


class RandomChooser(Chooser):
    """Choices from a seeded :class:`random.Random`."""

    def __init__(self, rng: Any):
        self.rng = rng

    def choice(self, seq: Sequence[Any]) -> Any:
        return seq[self.rng.randrange(len(seq))]

    def integer(self, lo: int, hi: int) -> int:
        return self.rng.randint(lo, hi)


class HypothesisChooser(Chooser):
    """Choices drawn from hypothesis ``data`` (so failures shrink)."""

    def __init__(self, data: Any):
        from hypothesis import strategies as st
        self.data, self.st = data, st

    def choice(self, seq: Sequence[Any]) -> Any:
        return self.data.draw(self.st.sampled_from(list(seq)))

    def integer(self, lo: int, hi: int) -> int:
        return self.data.draw(self.st.integers(lo, hi))


def base_documents() -> list[dict]:
    """Valid starting points: the paper (all elastic, rigid chain 1, published), a hexapod, and the
    paper with an offset centre of mass and a full inertia tensor."""
    docs = [config.to_dict(vibmodel.paper_platform(0.2, (0.01, 0.01, 0.01))),
            config.to_dict(vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02), rigid_chain=1)),
            config.to_dict(vibmodel.paper_platform(0.5, (0.01, 0.01, 0.01), reading="published")),
            config.to_dict(vibmodel.hexapod_platform())]
    off = copy.deepcopy(docs[0])
    off["body"]["centre"] = [0.01, -0.02, 0.03]
    off["body"]["inertia"] = [[0.0125, 0.001, 0.0], [0.001, 0.0125, 0.0], [0.0, 0.0, 0.025]]
    docs.append(off)
    return docs + new_field_documents()


def new_field_documents() -> list[dict]:
    """Starting points with the fields of this round (docs/file-format.md): the page's tripod with steel of
    ``density`` 7850 kg/m³, a spherical joint's ``stiffness``/``damping`` and a ``flexure`` (``strut_order``
    4: its model takes 0.2 s); the same massless with a universal joint's two springs, a flexure given as a
    6×6 ``stiffness`` matrix with a 6×6 ``damping``, and a per-freedom damping list."""
    mass = {
        "schema": "vibmodel/1", "name": "tripod with mass and flexures", "strut_order": 4,
        "body": {"mass": 10.0, "inertia": [0.1, 0.1, 0.15]},
        "materials": {"steel": {"E": 2.1e11, "G": 8.1e10, "density": 7850.0}},
        "chains": [
            {"name": "leg1", "joints": [{"type": "spherical", "at": [0.2, 0.0, 0.0], "stiffness": 50.0,
                                         "damping": [0.01, 0.01, 0.01]}],
             "bars": [{"from": [0.2, 0.0, 0.0], "to": [0.3, 0.0, -0.4], "material": "steel", "section": {"circle": 0.01}}]},
            {"name": "leg2", "joints": [{"type": "spherical", "at": [-0.1, 0.17320508075688773, 0.0]}],
             "bars": [{"from": [-0.1, 0.17320508075688773, 0.0], "to": [-0.15, 0.2598076211353316, -0.4],
                       "material": "steel", "section": {"circle": 0.01}}]},
            {"name": "leg3", "joints": [{"type": "flexure", "at": [-0.1, -0.17320508075688773, 0.0],
                                         "axes": [[0.0, 0.0, 1.0]], "stiffness": [20.0, 20.0, 5.0, 1e7, 1e7, 1e8]}],
             "bars": [{"from": [-0.1, -0.17320508075688773, 0.0], "to": [-0.15, -0.2598076211353316, -0.4],
                       "material": "steel", "section": {"circle": 0.01}}]},
        ],
    }
    massless = copy.deepcopy(mass)
    del massless["strut_order"]
    massless["materials"]["steel"]["density"] = 0.0
    massless["chains"][1]["joints"] = [{"type": "universal", "at": [-0.1, 0.17320508075688773, 0.0],
                                        "axes": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], "stiffness": [30.0, 40.0],
                                        "damping": 0.02}]
    flex = massless["chains"][2]["joints"][0]
    flex["stiffness"] = [[20.0 if i == j else 0.0 for j in range(6)] for i in range(6)]
    flex["damping"] = [[0.01 if i == j else 0.0 for j in range(6)] for i in range(6)]
    return [mass, massless]


def doc_paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path (tuple of keys / indices) into ``node``, containers included."""
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += doc_paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += doc_paths(v, prefix + (i,))
    return out


def doc_get(doc: Any, path: tuple) -> Any:
    for k in path:
        doc = doc[k]
    return doc


def _set(doc: Any, path: tuple, value: Any) -> None:
    doc_get(doc, path[:-1])[path[-1]] = value


def _mutate_dict(doc: dict, ch: Chooser) -> None:
    paths = [p for p in doc_paths(doc) if p]
    path = ch.choice(paths)
    value = doc_get(doc, path)
    op = ch.integer(0, 7)
    if op == 0:
        _set(doc, path, copy.deepcopy(ch.choice(HOSTILE)))
    elif op == 1 and isinstance(value, (int, float)) and not isinstance(value, bool):
        k = ch.integer(-330, 330)          # two factors: 10.0 ** k alone raises beyond 1e308
        _set(doc, path, (float(value) or 1.0) * 10.0 ** (k // 2) * 10.0 ** (k - k // 2))
    elif op == 2:
        parent = doc_get(doc, path[:-1])
        if isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent.pop(path[-1])
    elif op == 3 and isinstance(value, dict):
        value[ch.choice(["extra", "mass", "axis", "y", "rigid", "x" * 120, "stiffness", "damping", "density",
                         "strut_order", "type"])] = copy.deepcopy(ch.choice(HOSTILE))
    elif op == 4 and isinstance(value, list) and value:
        value.append(copy.deepcopy(ch.choice(value)))
    elif op == 5 and isinstance(value, (int, float)) and not isinstance(value, bool):
        _set(doc, path, float(value) + ch.choice([1e-12, -1e-6, 1e-3, 1e7, -1e7]))   # break connections
    elif op == 6 and "chains" in doc and isinstance(doc["chains"], list) and doc["chains"]:
        c = ch.choice(doc["chains"])
        if isinstance(c, dict):
            c["rigid"] = not bool(c.get("rigid", False))
    else:
        _set(doc, path, copy.deepcopy(ch.choice(HOSTILE)))


def _mutate_text(text: str, ch: Chooser) -> str:
    if not text:
        return text
    i = ch.integer(0, len(text) - 1)
    op = ch.integer(0, 4)
    if op == 0:
        return text[:i]                                             # truncation
    if op == 1:
        return text[:i] + ch.choice(["[", "]", "{", "}", '"', "=", "\n", ",", "0", "e9", "-", "\x00", "é", "#"]) + text[i:]
    if op == 2:
        return text[:i] + text[i + 1:]
    if op == 3:
        lines = text.splitlines(keepends=True)
        k = ch.integer(0, len(lines) - 1)
        return "".join(lines[:k] + [lines[k]] + lines[k:])          # duplicated line
    return text[:i] + ch.choice(["9", "1e308", "-", ".", "nan", "inf"]) + text[i + 1:]


def mutated_file(ch: Chooser, bases: list[dict]) -> str:
    """A platform file: a base document with 1–3 mutations (dict-level, and sometimes text-level)."""
    doc = copy.deepcopy(ch.choice(bases))
    for _ in range(ch.integer(1, 3)):
        _mutate_dict(doc, ch)
    try:
        text = rtoml.dumps(doc)
    except Exception:  # noqa: BLE001 — a mutation the TOML writer cannot express: fall back to the base
        text = rtoml.dumps(ch.choice(bases))
    if ch.integer(0, 4) == 0:
        text = _mutate_text(text, ch)
    return text


WRENCHES = ("1,2,3,4,5,6", "0,0,-98.1,0,0,0", "1e308,0,0,0,0,0", ",".join(["1e308"] * 6), "nan,0,0,0,0,0",
            "1,2,3", "a,b,c,d,e,f", "1e-320,0,0,0,0,1", "-1e300,1e300,0,0,0,0", "")


def command_for(ch: Chooser, path: str) -> list[str]:
    """CLI arguments: mostly ``modes FILE --json``, sometimes ``static`` with a hostile wrench or the
    closed-form ``response`` (11 time points)."""
    k = ch.integer(0, 7)
    if k <= 1:
        return ["static", path, "--wrench", ch.choice(WRENCHES), "--json"]
    if k == 2:
        return ["response", path, "--json", "--points", "11"]
    return ["modes", path, "--json"]


# ------------------------------------------------------------------ classification
_ERR = re.compile(r"^vibmodel [\w-]+: error: (.*)$")
_FIELD = re.compile(r"^(?P<field>[^\s:][^:]{0,300}?): \S")
_PHYSICS = ("the platform is a mechanism", "leave the solid no admissible motion")


def _finite_numbers(node: Any) -> bool:
    if isinstance(node, float):
        return math.isfinite(node)
    if isinstance(node, dict):
        return all(_finite_numbers(v) for v in node.values())
    if isinstance(node, list):
        return all(_finite_numbers(v) for v in node)
    return True


def _consistent(argv: Sequence[str], d: dict) -> bool:
    if argv[0] == "modes":
        p = d["eigenpulsations"]
        zeros = sum(1 for v in p if v == 0.0)
        # a zero is a mechanism motion, or (bars with mass) a leg spinning about its own axis: each labelled
        return (len(p) == d["dof"] and all(a >= b for a, b in zip(p, p[1:], strict=False)) and min(p) >= 0
                and zeros == d["kinds"].count("zero") >= d["mechanism_dof"] and len(d["shapes"]) == d["dof"])
    if argv[0] == "static":
        return len(d["delta"]) == 6
    return bool(d["outputs"]) and all(len(v) == len(d["t"]) for v in d["outputs"].values())


def classify(argv: Sequence[str], status: int, out: str, err: str) -> str:
    """The outcome class of one run (see the module documentation)."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if "Traceback" in err:
        return "exception"
    if "Warning" in err and "warning: the platform is a mechanism" not in err:
        return "warning"
    if status == 0:
        if len(lines) > 1 or (lines and "warning: the platform is a mechanism" not in lines[0]):
            return "multi-line"
        bad = []
        try:
            d = json.loads(out, parse_constant=lambda c: bad.append(c))
        except ValueError:
            return "bad-json"
        if bad or not _finite_numbers(d):
            return "nan-json"
        try:
            return "ok" if _consistent(argv, d) else "inconsistent"
        except (KeyError, TypeError):
            return "inconsistent"
    if status == 2:
        if out:
            return "stdout-on-error"
        if len(lines) != 1:
            return "multi-line"
        m = _ERR.match(lines[0])
        if not m or len(lines[0]) > 600:
            return "error-unnamed"
        msg = m.group(1)
        if any(s in msg for s in _PHYSICS):
            return "error-physics"
        if msg.startswith("input: numerically invalid"):
            return "error-unnamed"
        return "error-field" if _FIELD.match(msg) else "error-unnamed"
    return "internal" if status == 1 else f"status-{status}"


@dataclass(frozen=True)
class Outcome:
    """One run: its class, the arguments and (for failures) the streams."""

    cls: str
    argv: tuple
    status: int
    out: str
    err: str


def run_in_process(argv: Sequence[str], read_fd: Callable[[], tuple[str, str]] | None = None) -> Outcome:
    """Run ``vibmodel argv`` through :func:`vibmodel.cli.main` in this process.

    ``read_fd`` (e.g. pytest's ``capfd.readouterr``) returns what reached the file descriptors, so
    output written by C code (LAPACK's XERBLA) is seen too; without it Python-level streams are used.
    """
    from vibmodel.cli import main
    out_buf, err_buf = io.StringIO(), io.StringIO()
    with redirect_stdout(out_buf), redirect_stderr(err_buf):
        try:
            status = main(list(argv))
        except SystemExit as e:
            status = e.code if isinstance(e.code, int) else 2
        except Exception as exc:  # noqa: BLE001 — counted, never raised
            status, err_buf = -1, io.StringIO(f"Traceback (escaped main): {type(exc).__name__}: {exc}")
    out, err = out_buf.getvalue(), err_buf.getvalue()
    if read_fd is not None:
        fd_out, fd_err = read_fd()
        out, err = fd_out + out, fd_err + err
    return Outcome(classify(argv, status, out, err), tuple(argv), status, out, err)


def run_subprocess(argv: Sequence[str], timeout: float = 120) -> Outcome:
    """Run ``python -m vibmodel.cli argv`` in a fresh interpreter (same ``sys.path``)."""
    from fuzz_options import package_roots
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(package_roots() + [p for p in sys.path if p])}
    proc = subprocess.run([sys.executable, "-m", "vibmodel.cli", *argv], capture_output=True, text=True,
                          timeout=timeout, env=env, errors="replace")
    return Outcome(classify(argv, proc.returncode, proc.stdout, proc.stderr), tuple(argv), proc.returncode,
                   proc.stdout, proc.stderr)


def run_api(text: str) -> str:
    """The library path: ``loads → model → modes`` must raise a :class:`vibmodel.VibmodelError`
    or return finite, consistent modes. Returns ``"ok"``, ``"error"`` or a failure class."""
    import numpy as np
    try:
        md = config.loads(text).model().modes()
    except vibmodel.VibmodelError:
        return "error"
    except Exception as exc:  # noqa: BLE001
        return f"api-{type(exc).__name__}"
    p = md.eigenpulsations
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(md.shapes))):
        return "api-nan"
    if int(np.sum(p == 0)) != md.mechanism_dof or np.any(np.diff(p) > 0):
        return "api-inconsistent"
    return "ok"
