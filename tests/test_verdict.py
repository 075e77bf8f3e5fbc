"""One conditioning verdict per model (issue 24, item 2): on hostile-but-loadable files, ``modes``,
``static``, ``response``, ``report`` and ``fmu`` all succeed with finite results that agree, or all exit 2
with the same field-named line; memory bounded by the documented limits.

Independent truth: the residuals of the modes and of statics on the model's own M and K (a backward
error, valid however ill-conditioned K is), the damped response to a constant load settling on the
static deflection (a second method: the closed-form time response), the FMU co-simulated in fmpy
against the same static deflection, the sample counts against the limit computed from ``modes``' highest
eigenpulsation. The families and the fuzzer are in tests/fuzz_verdict.py.
"""
from __future__ import annotations

import json
import math
import os
import random
import subprocess
import sys
from collections import Counter
from pathlib import Path

import fuzz_verdict as fv
import numpy as np
import pytest
import rtoml

import vibmodel
from vibmodel import config
from vibmodel.commands.common import MAX_RECORD_SAMPLES
from vibmodel.mechanics.verdict import ORIGIN_RATIO_LIMIT, PULSATION_LIMIT

ROOT = Path(__file__).resolve().parents[1]
FAMILIES = fv.families()
N_FUZZ = int(os.environ.get("VIBMODEL_FUZZ_VERDICT", "100"))
#: the families whose fmu and report run whole (seconds each): far platform, fast and slow bodies, stiffness
#: ratio 1e12, a near mechanism (the far chain's whole report runs in the 2 GiB test below)
WHOLE = ("all+1e6", "body*1e-12", "body*1e30", "chain0-E*1e12", "near-mechanism-1e-08")


@pytest.mark.parametrize("name", list(FAMILIES))
def test_every_command_agrees_on_the_family(name, tmp_path):
    cls, runs, problems = fv.agreement(FAMILIES[name], tmp_path)
    assert cls in fv.ALLOWED and not problems, (cls, problems, [(r.command, r.status, r.err[:300]) for r in runs])


@pytest.mark.parametrize("name", WHOLE)
def test_fmu_and_report_run_whole_and_agree(name, tmp_path):
    cls, runs, problems = fv.agreement(FAMILIES[name], tmp_path, full=True)
    assert cls in fv.ALLOWED and not problems, (cls, problems, [(r.command, r.status, r.err[:300]) for r in runs])
    if cls == "refused":
        return
    data = json.loads([r for r in runs if r.command == "report"][0].out)
    p_max = max(json.loads(runs[0].out)["eigenpulsations"])
    # the report's records hold at most MAX_RECORD_SAMPLES: window ≤ limit · π / (8 ω_max), ω_max ≥ p_max
    shown = data["beating"]["window_shown_s"]
    assert shown * 8 * max(p_max, 1.0) / math.pi <= MAX_RECORD_SAMPLES * (1 + 1e-9)
    assert all(math.isfinite(v) for v in data["time_histories"]["max_abs"].values())


def test_issue_example_far_platform_is_refused_by_every_command_alike(tmp_path):
    """DEFECT (issue 24): the paper's platform 1.4e9 m from O gave finite `modes`, but `static` failed with
    "numerically invalid (LinAlgError: matrix is not positive definite)" (and response, fmu, report with
    another LinAlgError). Now every command refuses it naming body.centre."""
    cls, runs, _ = fv.agreement(FAMILIES["all+1e9"], tmp_path, full=True)
    assert cls == "refused", [(r.command, r.status, r.err) for r in runs]
    assert runs[0].message.startswith("body.centre: ") and "LinAlgError" not in runs[0].message


def test_issue_example_far_chain_report_has_a_bounded_report(tmp_path):
    """DEFECT (issue 24): a chain moved 1e6 m had finite `modes`, and `report` was refused by its default
    --beat-window (and had grown to 2.6 GB on such a file before the limit). Now the default window is
    shortened to the sample limit: exit 0 in a process limited to 2 GiB of address space."""
    path = tmp_path / "far.toml"
    path.write_text(rtoml.dumps(FAMILIES["chain0-x+1e6"]), encoding="utf-8")
    code = ("import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (2**31, 2**31)); "
            "from vibmodel.cli import main; sys.exit(main(sys.argv[1:]))")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-c", code, "report", str(path), "-o", str(tmp_path / "r.html"), "--json"],
                          capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = json.loads(proc.stdout)
    p_max = max(data["modes"]["eigenpulsations"])
    assert p_max > 1e8                                      # a fast model: 60 s would need 1e10 samples
    assert data["beating"]["window_shown_s"] <= MAX_RECORD_SAMPLES * math.pi / (8 * p_max) * (1 + 1e-9)
    # an explicit window beyond the limit is still refused, naming the option
    run = fv.run_cli(["report", str(path), "-o", str(tmp_path / "r.html"), "--beat-window", "1"])
    assert run.status == 2 and run.message.startswith("--beat-window: ")


def test_fmu_co_simulation_settles_on_the_static_deflection(tmp_path):
    """The exported FMU (fmpy, exact co-simulation step) of a far chain (ω spread 1e7) under a constant
    unit F_Z with 70 % modal damping ends at static's displacement."""
    from vibmodel.exporting import build_platform_fmu, simulate_fmu_loads
    from vibmodel.system import InputLoad, Loads
    doc = fv.chain_modulus(fv.base_documents()["paper"], 0, 1e6)
    plat = config.from_dict(doc)
    model = plat.model()
    delta = model.static([0, 0, -1, 0, 0, 0]).delta
    p = model.modes().eigenpulsations
    build_platform_fmu(plat, tmp_path / "p.fmu", damping=0.7, model=model)
    t_end = 40 / (0.7 * p.min())
    res = simulate_fmu_loads(tmp_path / "p.fmu", Loads((InputLoad("F_Z", -1.0, ()),)), t_end, t_end / 200)
    got = np.array([res[n][-1] for n in ("theta_X", "theta_Y", "theta_Z", "delta_X", "delta_Y", "delta_Z")])
    np.testing.assert_allclose(got, delta, rtol=1e-6, atol=1e-9 * np.max(np.abs(delta)))


def test_verdict_limits_are_bounds():
    """The verdict's figures against closed forms: m|c|²/J of a body moved along X, and p_max scaling as
    1/√m with the body's mass and inertia scaled together; each limit decides at its value."""
    doc = fv.base_documents()["paper"]
    j_min = min(np.linalg.eigvalsh(np.diag(doc["body"]["inertia"])) if np.ndim(doc["body"]["inertia"]) == 1
                else np.linalg.eigvalsh(np.array(doc["body"]["inertia"])))
    m = doc["body"]["mass"]
    for s in (10.0, 1e3):
        v = config.from_dict(fv.all_shift(doc, s)).model().verdict
        assert v.origin_ratio == pytest.approx(m * 2 * s * s / j_min, rel=1e-12) and v.accepted
    p0 = config.from_dict(doc).model().verdict.pulsation_max
    for f in (1e-6, 1e6):
        v = config.from_dict(fv.body_scale(doc, f)).model().verdict
        assert v.pulsation_max == pytest.approx(p0 / math.sqrt(f), rel=1e-9)
    f = (p0 / PULSATION_LIMIT) ** 2                         # p_max exactly at the limit, then beyond it
    assert config.from_dict(fv.body_scale(doc, f * 1.001)).model().verdict.accepted
    assert config.from_dict(fv.body_scale(doc, f / 1.001)).model().verdict.field == "body.mass"
    s = math.sqrt(ORIGIN_RATIO_LIMIT * j_min / (2 * m))      # m|c|²/J exactly at the limit, then beyond it
    assert config.from_dict(fv.all_shift(doc, s * 0.999)).model().verdict.accepted
    assert config.from_dict(fv.all_shift(doc, s * 1.001)).model().verdict.field == "body.centre"


def test_modes_json_reports_the_verdict(capsys):
    from vibmodel.cli import main
    assert main(["modes", "paper:i", "--json"]) == 0
    v = json.loads(capsys.readouterr().out)["verdict"]
    assert v["accepted"] and v["field"] == "" and v["pulsation_max"] > 0


def test_fuzz_verdict_agreement(tmp_path):
    """Seeded fuzzer: hostile-but-loadable mutations (far chains, far platforms, stiffness ratios, body
    scales, densities, joint springs) of four platforms; every loadable file ends in ok / refused /
    mechanism, and every ok file passes the consistency checks. ``VIBMODEL_FUZZ_VERDICT`` scales it."""
    counts: Counter = Counter()
    bad = []
    for desc, doc in fv.fuzz_documents(random.Random(24), N_FUZZ):
        if not fv.loadable(doc):
            counts["not-loadable"] += 1
            continue
        cls, runs, problems = fv.agreement(doc, tmp_path)
        counts[cls] += 1
        if cls not in fv.ALLOWED:
            bad.append((desc, cls, problems, [(r.command, r.status, r.err[:200]) for r in runs]))
    print("\nFUZZ verdict: " + ", ".join(f"{k}={v}" for k, v in sorted(counts.items())))
    assert bad == []
    assert counts["ok"] > N_FUZZ // 5 and counts["refused"] > N_FUZZ // 20


def test_api_verdict_of_the_paper_is_accepted():
    v = vibmodel.paper_platform(0.2).model().verdict
    assert v.accepted and v.origin_ratio == 0.0


def test_far_chains_with_mass_are_refused_by_every_command_alike(run_cli):
    """Found by the verdict fuzzer (seed 13, hexapod with mass + all-shift + density + chain-shift): bars with
    mass far from O whose mass matrix about O loses a coordinate to rounding (a negative diagonal) — an
    internal error in ``modes`` before; now every command refuses it, naming ``chains``."""
    path = str(Path(__file__).parent / "data" / "far_chains_with_mass.toml")
    errs = set()
    for argv in (["modes", path], ["static", path, "--wrench", "0,0,1,0,0,0"], ["response", path, "--t-end", "0.01"]):
        rc, _, err = run_cli(argv)
        assert rc == 2, err
        errs.add(err.split("error: ", 1)[1].strip())
    assert len(errs) == 1 and next(iter(errs)).startswith("chains: the mass matrix about O loses the coordinate")
