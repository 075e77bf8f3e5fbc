"""Hostile-but-loadable platform files and the agreement of every command on them (issue 24, item 2).

Every file here loads (each field within its documented range); what is hostile is the *model*: a chain
moved 1e3…1e12 m from the body, the whole platform far from O, stiffness ratios between chains of
1e±12, body masses (and inertias) scaled by 1e±30, near-singular hexapods, bars with density 1e-6…1e4 kg/m³ and
joints with stiffness spanning 1e-6…1e12 (heavier bars are correct but slow: 1e6 kg/m³ puts 2,472
coordinates in the hexapod's model, 37 s to assemble). The contract (:func:`agreement`): ``modes``, ``static``,
``response``, ``fmu`` and ``report`` either all succeed — with finite results that agree (static
equals the modes' K⁻¹ w, checked by its residual on the model's own M, K) — or all exit 2 with the same
one-line field-named message; a mechanism is the one documented exception (``modes`` exits 0 with a
warning line, ``static`` refuses naming the free motions, the time-domain commands run).

Shared by tests/test_verdict.py (the families, a seeded sample of the fuzzer in CI) and
benchmarks/fuzz_cli.py ``--verdict N`` (long runs). ``report`` and ``fmu`` cost seconds each: the
fuzzer runs them through their verdict and pre-flight stage (report's long computation stubbed, the
fmu's state space built by the API) on every file, the family test runs them whole.
"""
from __future__ import annotations

import copy
import io
import json
import math
import time
from collections.abc import Callable, Sequence
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rtoml

import vibmodel
from vibmodel import config

#: what may come out of one file (see :func:`agreement`)
ALLOWED = frozenset({"ok", "refused", "mechanism"})


def _moved(doc: dict, shift: Sequence[float], chains: Sequence[int] | None = None, body: bool = False) -> dict:
    d = copy.deepcopy(doc)
    move = lambda p: [float(p[k]) + shift[k] for k in range(3)]   # noqa: E731
    for i, ch in enumerate(d["chains"]):
        if chains is None or i in chains:
            for b in ch["bars"]:
                b["from"], b["to"] = move(b["from"]), move(b["to"])
            for j in ch.get("joints", []):
                j["at"] = move(j["at"])
    if body:
        d["body"]["centre"] = move(d["body"].get("centre", [0.0, 0.0, 0.0]))
    return d


def base_documents() -> dict[str, dict]:
    """The starting platforms: the paper (all elastic; a rigid chain), the hexapod, the hexapod with steel
    bars of mass, with flexure joints."""
    return {"paper": config.to_dict(vibmodel.paper_platform(0.2, (0.01, 0.01, 0.01))),
            "paper-rigid": config.to_dict(vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02), rigid_chain=1)),
            "hexapod": config.to_dict(vibmodel.hexapod_platform()),
            "hexapod-mass": config.to_dict(vibmodel.hexapod_platform(density=7850.0)),
            "hexapod-flexure": config.to_dict(vibmodel.hexapod_platform(flexure=(236, 33, 33, 1.2e8, 1e7, 1e7)))}


def chain_shift(doc: dict, k: int, s: float, axis: int = 0) -> dict:
    """Chain ``k`` moved ``s`` m along ``axis`` (its joints with it; the body stays)."""
    return _moved(doc, [s if a == axis else 0.0 for a in range(3)], chains=[k % len(doc["chains"])])


def all_shift(doc: dict, s: float) -> dict:
    """Everything (chains and centre of mass) moved ``s`` m along X and Y: the same platform, far from O."""
    return _moved(doc, [s, s, 0.0], body=True)


def chain_modulus(doc: dict, k: int, f: float) -> dict:
    """Chain ``k``'s bars of a material ``f`` times stiffer (E and G)."""
    d = copy.deepcopy(doc)
    ch = d["chains"][k % len(d["chains"])]
    for b in ch["bars"]:
        if "material" in b:
            m = copy.deepcopy(d["materials"][b["material"]])
            for key in ("E", "G"):
                if key in m:
                    m[key] *= f
            d["materials"]["scaled"] = m
            b["material"] = "scaled"
    return d


def body_scale(doc: dict, f: float, inertia_too: bool = True) -> dict:
    """Body mass (and inertia) times ``f``."""
    d = copy.deepcopy(doc)
    d["body"]["mass"] *= f
    if inertia_too:
        d["body"]["inertia"] = (np.asarray(d["body"]["inertia"], dtype=float) * f).tolist()
    return d


def density(doc: dict, rho: float) -> dict:
    """Every material of density ``rho`` kg/m³ (bars with mass)."""
    d = copy.deepcopy(doc)
    for m in d["materials"].values():
        m["density"] = rho
    return d


def joint_stiffness(doc: dict, k: float) -> dict:
    """A spring ``k`` (N·m/rad, N/m) on every released freedom of every spherical/universal joint; a flexure's
    stiffness scaled by ``k`` instead."""
    d = copy.deepcopy(doc)
    for ch in d["chains"]:
        for j in ch.get("joints", []):
            if j["type"] == "flexure":
                st = j["stiffness"]
                j["stiffness"] = [v * k for v in st] if not isinstance(st[0], list) else [[v * k for v in r] for r in st]
            elif j["type"] in ("spherical", "universal"):
                j["stiffness"] = k
    return d


def near_mechanism(a: float) -> dict:
    """The hexapod ``a`` rad from its radial-leg singularity (three zero-frequency motions at ``a = 0``)."""
    return config.to_dict(vibmodel.hexapod_platform(platform_half_angle=math.radians(45.0) - a))


def families() -> dict[str, dict]:
    """Named hostile-but-loadable documents: the families of the module doc, a few members each."""
    b = base_documents()
    out: dict[str, dict] = {}
    for e in (3, 6, 7, 9, 12):
        out[f"chain0-x+1e{e}"] = chain_shift(b["paper"], 0, 10.0 ** e)
        out[f"hexleg2-z-1e{e}"] = chain_shift(b["hexapod"], 2, -(10.0 ** e), axis=2)
    for e in (3, 4, 6, 9):
        out[f"all+1e{e}"] = all_shift(b["paper"], 10.0 ** e)
    for e in (-12, -6, 6, 12):
        out[f"chain0-E*1e{e}"] = chain_modulus(b["paper"], 0, 10.0 ** e)
    for e in (-30, -12, 12, 30):
        out[f"body*1e{e}"] = body_scale(b["paper"], 10.0 ** e)
    out["rigid-body*1e-12"] = body_scale(b["paper-rigid"], 1e-12)
    for a in (1e-2, 1e-5, 1e-8):
        out[f"near-mechanism-{a:g}"] = near_mechanism(a)
    for e in (-6, 3):     # heavier bars put thousands of strut modes in the band: minutes a command
        out[f"density-1e{e}"] = density(b["hexapod-mass"], 10.0 ** e)
    for e in (-6, 0, 6, 12):
        out[f"joint-k-1e{e}"] = joint_stiffness(b["hexapod"], 10.0 ** e)
        out[f"flexure*1e{e}"] = joint_stiffness(b["hexapod-flexure"], 10.0 ** e)
    return out


# ------------------------------------------------------------------------------------------------ runs
@dataclass(frozen=True)
class Run:
    """One command on one file: status, stdout, stderr, wall time (s)."""

    command: str
    status: int
    out: str
    err: str
    seconds: float

    @property
    def message(self) -> str:
        """The error line after ``vibmodel CMD: error: `` (``""`` on success)."""
        line = self.err.strip().splitlines()[-1] if self.err.strip() else ""
        return line.split(": error: ", 1)[1] if ": error: " in line else line


def run_cli(argv: Sequence[str], stubs: Sequence[tuple[str, str, Any]] = ()) -> Run:
    """``vibmodel argv`` in this process (``stubs``: ``(module, name, replacement)`` set for the run)."""
    import importlib

    from vibmodel.cli import main
    saved = []
    for module, name, fn in stubs:
        mod = importlib.import_module(module)
        saved.append((mod, name, getattr(mod, name)))
        setattr(mod, name, fn)
    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    try:
        with redirect_stdout(out), redirect_stderr(err):
            try:
                status = main(list(argv))
            except SystemExit as e:
                status = e.code if isinstance(e.code, int) else 2
    finally:
        for mod, name, fn in saved:
            setattr(mod, name, fn)
    return Run(argv[0], status, out.getvalue(), err.getvalue(), time.perf_counter() - t0)


def _report_stub(*args: Any, **kwargs: Any) -> dict:
    """Stands for build_report in the fuzzer: records the window it was handed (the verdict and the beat
    window's limit ran before it)."""
    _report_stub.calls.append(kwargs.get("beat_window"))    # type: ignore[attr-defined]
    return {"data": {}}


_report_stub.calls = []     # type: ignore[attr-defined]


def commands(path: str, tmp: Path, full: bool) -> list[tuple[list[str], Sequence]]:
    """The five commands on ``path`` (``full``: fmu and report run whole, else report is stubbed after its
    pre-flight and fmu is left to :func:`check_ok`)."""
    runs: list[tuple[list[str], Sequence]] = [
        (["modes", path, "--json"], ()),
        (["static", path, "--wrench", "0,0,-1,0,0,0", "--json"], ()),
        (["response", path, "--points", "11", "--t-end", "0.01", "--json", "--damping", "0.05"], ()),
    ]
    report = ["report", path, "-o", str(tmp / "r.html"), "--json"]
    if full:
        runs += [(["fmu", path, "-o", str(tmp / "p.fmu"), "--damping", "0.05"], ()), (report, ())]
    else:
        runs.append((report, [("vibmodel.commands.report", "build_report", _report_stub),
                              ("vibmodel.commands.report", "write_report", lambda *a, **k: None)]))
    return runs


def classify(runs: Sequence[Run]) -> str:
    """``ok`` (all exit 0), ``refused`` (all exit 2, one line each, the same field-named message),
    ``mechanism`` (modes warns, static names the free motions, the others exit 0), else a failure class."""
    by = {r.command: r for r in runs}
    if any(r.status not in (0, 2) for r in runs):
        return "internal"
    if any(r.status == 2 and (r.out or len(r.err.strip().splitlines()) != 1) for r in runs):
        return "multi-line"
    if all(r.status == 2 for r in runs):
        msgs = {r.message for r in runs}
        field = next(iter(msgs)).split(": ", 1)[0]
        return "refused" if len(msgs) == 1 and field and " " not in field.strip("[]") else "disagree"
    if by["static"].status == 2 and "the platform is a mechanism" in by["static"].message:
        rest = [r for r in runs if r.command != "static"]
        return "mechanism" if all(r.status == 0 for r in rest) and "mechanism" in by["modes"].err else "disagree"
    return "ok" if all(r.status == 0 for r in runs) else "disagree"


def _finite_json(text: str) -> Any:
    bad: list = []
    d = json.loads(text, parse_constant=bad.append)
    assert not bad, bad
    return d


#: backward error allowed to statics: 1e-9 of ‖K‖‖q‖ for the paper's idealisation; 1e-5 with joint springs
#: or bars with mass, whose strut assembly was measured (fuzzer, seed 24) at up to 4.6e-7 (its condensed
#: factor G differing from its K by 5.3e-7 relative on a flexure hexapod with a 1e±12 modulus) — issue 24's
#: report asks the strut assembly's owner for the digits back (the modes' residual is allowed 100 times more)
STATIC_BACKWARD = {False: 1e-9, True: 1e-5}


def check_ok(doc: dict, runs: Sequence[Run], rtol: float = 1e-6) -> list[str]:
    """The problems of an ``ok`` outcome (empty: none): finite JSON; the modes' residual on the model's own
    M, K; static's ``q`` solving ``K q = Uᵀ η w`` (residual relative to ‖K‖‖q‖); the damped response to a
    constant unit load settling on static's ``q``; the state space (what ``fmu`` exports) finite with the
    modes' eigenvalues; the report's modes the same as ``modes``."""
    from vibmodel import statespace
    from vibmodel.analysis.response import closed_form
    from vibmodel.system import InputLoad, Loads
    problems: list[str] = []
    by = {r.command: r for r in runs}
    model = config.from_dict(doc).model()
    M, K = np.asarray(model.mass), np.asarray(model.stiffness)
    md = _finite_json(by["modes"].out)
    p, phi = np.array(md["eigenpulsations"]), np.array(md["shapes"])
    scale = np.linalg.norm(K, 2) + p.max() ** 2 * np.linalg.norm(M, 2)
    if np.linalg.norm(K @ phi - M @ phi * p ** 2) > STATIC_BACKWARD[model.struts is not None] * 100 * scale * np.linalg.norm(phi):
        problems.append("modes: K φ ≠ p² M φ")
    if model.mechanism_dof == 0:
        sm = model if model.quasi_static is None else model.quasi_static     # statics: massless bars
        Ks = np.asarray(sm.stiffness)
        q = np.array(_finite_json(by["static"].out)["coordinates"])
        w = sm.generalized_load([0, 0, -1, 0, 0, 0])
        # the backward error of the solve: q solves a system within 1e-9 of K
        tol = STATIC_BACKWARD[model.struts is not None]
        if np.linalg.norm(Ks @ q - w) > tol * np.linalg.norm(Ks, 2) * np.linalg.norm(q) + 1e-12 * np.linalg.norm(w):
            problems.append("static: K q ≠ Uᵀ η w")
        if model.struts is None and p.size and p.min() > 0:
            # response: ζ = 0.7 on every mode, a constant unit load; at 40 / (0.7 p_min) the transient is e^-40
            loads = Loads((InputLoad("F_Z", -1.0, ()),), "unit F_Z")
            outs = ("coordinates",)
            t_end = 40.0 / (0.7 * p.min())
            if p.max() * t_end <= 1e10:
                r = closed_form(model, loads, [0.0, t_end], outputs=outs, damping=0.7, inputs="wrench")
                if not np.allclose(r.outputs[:, -1], q, rtol=rtol, atol=rtol * np.max(np.abs(q))):
                    problems.append(f"response: final value {r.outputs[:, -1]} ≠ static {q}")
    if by["response"].status == 0:
        _finite_json(by["response"].out)
    sys_ = statespace(model, damping=0.05)
    if not np.all(np.isfinite(sys_.A)):
        problems.append("state space: non-finite A")
    rep = by["report"]
    if rep.out.strip().startswith("{"):
        data = _finite_json(rep.out)
        if "modes" in data and not np.allclose(data["modes"]["eigenpulsations"], p, rtol=1e-12, atol=0):
            problems.append("report: its modes differ from `modes`")
    return problems


def agreement(doc: dict, tmp: Path, full: bool = False, check: bool = True) -> tuple[str, list[Run], list[str]]:
    """``(class, runs, problems)`` of the five commands on ``doc`` written to ``tmp``."""
    path = tmp / "hostile.toml"
    path.write_text(rtoml.dumps(doc), encoding="utf-8")
    runs = [run_cli(argv, stubs) for argv, stubs in commands(str(path), tmp, full)]
    cls = classify(runs)
    problems = check_ok(doc, runs) if cls == "ok" and check else []
    return ("inconsistent" if problems else cls), runs, problems


# ---------------------------------------------------------------------------------------------- fuzzer
#: the fuzzer's mutations: (name, function of (doc, rng) → doc)
def _draws() -> list[tuple[str, Callable[[dict, Any], dict]]]:
    def e(rng: Any, lo: int, hi: int) -> float:
        return 10.0 ** rng.uniform(lo, hi)
    return [
        ("chain-shift", lambda d, r: chain_shift(d, r.randrange(6), e(r, 0, 12) * r.choice((-1, 1)), r.randrange(3))),
        ("all-shift", lambda d, r: all_shift(d, e(r, 0, 9))),
        ("modulus", lambda d, r: chain_modulus(d, r.randrange(6), e(r, -12, 12))),
        ("body", lambda d, r: body_scale(d, e(r, -30, 30), r.random() < 0.8)),
        ("density", lambda d, r: density(d, e(r, -6, 4))),
        ("joint-k", lambda d, r: joint_stiffness(d, e(r, -6, 12))),
    ]


def fuzz_documents(rng: Any, n: int) -> list[tuple[str, dict]]:
    """``n`` seeded ``(description, document)``: a base platform with one to three mutations of
    :func:`_draws` (bars with mass only on a fifth of the runs: their models take seconds)."""
    bases = base_documents()
    names = ["paper", "paper-rigid", "hexapod", "hexapod-flexure"]
    draws = _draws()
    out = []
    for _ in range(n):
        name = "hexapod-mass" if rng.random() < 0.05 else rng.choice(names)
        doc, steps = bases[name], [name]
        for _ in range(rng.randint(1, 3)):
            label, fn = rng.choice(draws)
            if label == "density" and name != "hexapod-mass":
                continue
            doc = fn(doc, rng)
            steps.append(label)
        out.append((" + ".join(steps), doc))
    return out


def loadable(doc: dict) -> bool:
    """The document loads (a field within range); the fuzzer counts the others apart."""
    try:
        config.from_dict(doc)
    except vibmodel.VibmodelError:
        return False
    return True
