"""Hostile numbers (issue 13, items 1 and 4): never a wrong number, never NaN, nothing from LAPACK.

Each case of the issue is either computed correctly — checked against an independent computation
(the frame FE reference in high precision with mpmath, a perturbation limit, or the linearity of
statics) — or refused with exit status 2 and one line naming the offending field.
"""
from __future__ import annotations

import copy
import json
import math

import mpmath as mp
import numpy as np
import pytest
from reference import frame_fe as fe

import vibmodel
from vibmodel import config
from vibmodel.cli import main
from vibmodel.errors import InputError


def paper_doc(rigid=None) -> dict:
    return copy.deepcopy(config.to_dict(vibmodel.paper_platform(0.2, (0.01, 0.01, 0.01), rigid_chain=rigid)))


def run_cli(tmp_path, doc, *args, capfd):
    """Write ``doc``, run ``vibmodel <args> FILE`` in-process; returns (status, stdout, stderr) at the
    file-descriptor level (LAPACK's XERBLA writes to fd 1 directly)."""
    path = tmp_path / "p.toml"
    path.write_text(_dump(doc))
    cmd = [a if a != "FILE" else str(path) for a in args]
    try:
        rc = main(cmd)
    except SystemExit as e:     # argparse
        rc = e.code
    out, err = capfd.readouterr()
    return rc, out, err


def _dump(doc: dict) -> str:
    import rtoml
    return rtoml.dumps(doc)


def assert_refused(rc, out, err, field):
    assert rc == 2, (rc, out[:300], err[:300])
    assert out == "", out[:300]
    lines = err.strip().splitlines()
    assert len(lines) == 1, err[:500]
    assert field in lines[0], lines[0]
    assert "Warning" not in err and "Traceback" not in err


def finite_json(out: str) -> dict:
    d = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-finite {c} in JSON output"))
    return d


# ------------------------------------------------------------------ the cases
def test_mass_1e_35_refused_naming_body_mass(tmp_path, capfd):
    """DEFECT: body.mass = 1e-35 gave rotational modes 0 with mechanism_dof 0 (the m → 0 limit is
    41.6 / 19.96 / 19.96 1/s). Now: exit 2 naming body.mass."""
    doc = paper_doc()
    doc["body"]["mass"] = 1e-35
    assert_refused(*run_cli(tmp_path, doc, "modes", "FILE", "--json", capfd=capfd), "body.mass")


def test_mass_5e_324_response_refused(tmp_path, capfd):
    """DEFECT: body.mass = 5e-324 made `response --json` print NaNs. Now: exit 2 naming body.mass."""
    doc = paper_doc()
    doc["body"]["mass"] = 5e-324
    assert_refused(*run_cli(tmp_path, doc, "response", "FILE", "--json", "--points", "11", capfd=capfd), "body.mass")


def _condensed_limit(doc):
    """The m → 0 limit by static condensation of the translations (FE reference, independent)."""
    st = fe.platform_stiffness(doc)
    K, M = st["K"], st["M"]
    t, r = slice(0, 3), slice(3, 6)
    Kc = K[r, r] - K[r, t] @ np.linalg.solve(K[t, t], K[t, r])
    import scipy.linalg as sla
    lam = sla.eigh(Kc, M[r, r], eigvals_only=True)
    return np.sort(np.sqrt(lam))[::-1], np.sort(np.sqrt(np.linalg.eigvalsh(K[t, t]) / doc["body"]["mass"]))[::-1]


@pytest.mark.parametrize("mass", [1e-3, 1e-8, 2e-11])
def test_small_mass_within_limits_matches_condensed_limit(mass):
    """A light body that is accepted gets its rotational modes right: they tend to the statically
    condensed ones (relative correction O(m), far below the tolerance for m ≤ 1e-8)."""
    doc = paper_doc()
    doc["body"]["mass"] = mass
    p = config.from_dict(doc).model().modes().eigenpulsations
    rot, tra = _condensed_limit(doc)
    if mass <= 1e-8:
        np.testing.assert_allclose(p[3:], rot, rtol=1e-6)
        np.testing.assert_allclose(p[:3], tra, rtol=1e-6)
    assert np.all(np.isfinite(p)) and np.all(p > 0)


def test_short_bar_refused_naming_the_bar(tmp_path, capfd):
    """DEFECT: a 1e-9 m bar gave modes without complaint (the red team saw two zero modes with
    mechanism_dof 0). A bar 5e8 times shorter than the platform is beyond the geometry scale that
    double precision resolves: exit 2 naming that bar."""
    doc = paper_doc()
    b = doc["chains"][0]["bars"][1]
    B, C = np.array(b["from"]), np.array(b["to"])
    b["to"] = (B + 1e-9 * (C - B) / np.linalg.norm(C - B)).tolist()
    assert_refused(*run_cli(tmp_path, doc, "modes", "FILE", "--json", capfd=capfd), "chains[0].bars[1]")


def test_thin_bar_chain_matches_perturbation_limit():
    """A chain of 1e-9 m diameter bars (10⁻²⁸ of the others' bending stiffness) is computed right:
    its two soft modes are, to first order in its stiffness, the generalized eigenvalues of its
    stiffness on the mechanism of the two other chains (FE reference), the four others those of
    the platform without it."""
    doc = paper_doc()
    for b in doc["chains"][0]["bars"]:
        b["section"] = {"circle": 1e-9}
    plat = config.from_dict(doc)
    md = plat.model().modes()
    assert md.mechanism_dof == 0
    p = md.eigenpulsations
    # frame_fe cannot factor a bar whose EA/L is 1e17 times its 12EI/L³: the chain's stiffness comes
    # from eq. 12 in compliance form (ηK = N (NᵀCN)⁻¹ Nᵀ), carried to FE ordering; the eigen-solution
    # (projection on the mechanism, generalized eigh) is independent of the modal solver under test
    P = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])
    K1 = P.T @ plat.chains[0].stiffness() @ P
    rest = copy.deepcopy(doc)
    rest["chains"] = rest["chains"][1:]
    st = fe.platform_stiffness(rest)
    w, v = np.linalg.eigh(st["K"])
    Z = v[:, w < 1e-9 * w.max()]
    assert Z.shape[1] == 2
    import scipy.linalg as sla
    soft = np.sort(np.sqrt(sla.eigh(Z.T @ K1 @ Z, Z.T @ st["M"] @ Z, eigvals_only=True)))[::-1]
    hard = fe.eigenpulsations_from(st)[:4]
    np.testing.assert_allclose(p[:4], hard, rtol=1e-7)
    np.testing.assert_allclose(p[4:], soft, rtol=1e-6)


def _mp_eigenpulsations(K: np.ndarray, M: np.ndarray, dps: int = 40) -> np.ndarray:
    """``sqrt(eig(K, M))`` in ``dps``-digit arithmetic (mpmath), descending."""
    with mp.workdps(dps):
        Km, Mm = mp.matrix(K.tolist()), mp.matrix(M.tolist())
        L = mp.cholesky(Mm)
        Li = L ** -1
        A = Li * Km * Li.T
        A = (A + A.T) / 2
        ev = mp.eigsy(A, eigvals_only=True)
        return np.sort(np.array([float(mp.sqrt(e)) for e in ev]))[::-1]


def _mp_transport_stiffness(K_local: np.ndarray, s) -> np.ndarray:
    """``Tᵀ K T`` (T = frame_fe.transport(s), exact in double) in 40 digits, rounded once."""
    T = fe.transport(s)
    with mp.workdps(40):
        Tm, Km = mp.matrix(T.tolist()), mp.matrix(K_local.tolist())
        R = Tm.T * Km * Tm
        return np.array([[float(R[i, j]) for j in range(6)] for i in range(6)])


def test_chain_moved_1e7_m_matches_high_precision_reference():
    """DEFECT: a chain moved 1e7 m from the body gave a top mode 24 % off. Reference: the chain's
    stiffness from the FE model about its own point, carried to O and solved in 40 digits."""
    doc = paper_doc()
    shift = np.array([1e7, 0.0, 0.0])
    ch = doc["chains"][0]
    local = copy.deepcopy(ch)
    for b in ch["bars"]:
        b["from"] = (np.array(b["from"]) + shift).tolist()
        b["to"] = (np.array(b["to"]) + shift).tolist()
    for j in ch["joints"]:
        j["at"] = (np.array(j["at"]) + shift).tolist()
    # the reference chain starts exactly where the moved one does, minus the shift
    for b, bm in zip(local["bars"], ch["bars"], strict=True):
        b["from"] = (np.array(bm["from"]) - shift).tolist()
        b["to"] = (np.array(bm["to"]) - shift).tolist()
    for j, jm in zip(local["joints"], ch["joints"], strict=True):
        j["at"] = (np.array(jm["at"]) - shift).tolist()
    K = _mp_transport_stiffness(fe.chain_stiffness(local, doc["materials"]), shift)
    K = K + sum(fe.chain_stiffness(c, doc["materials"]) for c in doc["chains"][1:])
    ref = _mp_eigenpulsations(K, fe.mass_matrix(doc["body"]))
    p = config.from_dict(doc).model().modes().eigenpulsations
    np.testing.assert_allclose(p, ref, rtol=1e-6)


def test_rigid_chain_joint_at_1e308_refused_nothing_on_stdout(tmp_path, capfd):
    """DEFECT: a rigid-chain joint at z = 1e308 printed LAPACK's `** On entry to DLASCL …` on stdout,
    then NaNs (invalid JSON). Now: exit 2 naming the coordinate, stdout empty (fd level)."""
    doc = paper_doc(rigid=1)
    doc["chains"][0]["joints"][0]["at"][2] = 1e308
    assert_refused(*run_cli(tmp_path, doc, "modes", "FILE", "--json", capfd=capfd), "chains[0].joints[0].at[2]")


@pytest.mark.parametrize("z", [1e9, 1e50])
def test_far_rigid_joint_refused_by_geometry_scale(tmp_path, capfd, z):
    """Coordinates that are finite but far beyond the platform are refused by the geometry scale."""
    doc = paper_doc(rigid=1)
    doc["chains"][0]["joints"][0]["at"][2] = z
    assert_refused(*run_cli(tmp_path, doc, "modes", "FILE", "--json", capfd=capfd), "chains[0].joints[0].at")


def test_static_wrench_1e308_is_linear_or_refused(tmp_path, capfd):
    """DEFECT: `static --wrench 1e308,…` printed `+nan`. Now a wrench of 1e308 along X gives exactly
    1e308 times the unit response (statics is linear), and all six at 1e308 — whose results overflow
    — exit 2 naming the wrench."""
    doc = paper_doc()
    rc, out, err = run_cli(tmp_path, doc, "static", "FILE", "--wrench", "1,0,0,0,0,0", "--json", capfd=capfd)
    unit = finite_json(out)["delta"]
    rc, out, err = run_cli(tmp_path, doc, "static", "FILE", "--wrench", "1e308,0,0,0,0,0", "--json", capfd=capfd)
    assert rc == 0 and err == ""
    big = finite_json(out)["delta"]
    scale = max(abs(v) for v in unit.values())
    for k in unit:
        assert big[k] == pytest.approx(1e308 * unit[k], rel=1e-9, abs=1e308 * 1e-12 * scale)
    rc, out, err = run_cli(tmp_path, doc, "static", "FILE", "--wrench", ",".join(["1e308"] * 6), capfd=capfd)
    assert_refused(rc, out, err, "wrench")


@pytest.mark.parametrize("axis", [[1e200, 0.0, 0.0], [1e-300, 0.0, 0.0], [1e200, 1e200, 0.0]])
def test_extreme_axis_lengths_no_runtime_warning(tmp_path, capfd, axis):
    """DEFECT: axes of length 1e200 or 1e-300 printed NumPy RuntimeWarnings before the error. Now an
    axis (only its direction matters) is accepted with the same modes as the unit axis, or refused
    naming it, and no warning is printed."""
    doc = paper_doc()
    j = doc["chains"][0]["joints"][1]
    ref = config.from_dict(doc).model().modes().eigenpulsations
    u = np.array(axis) / np.max(np.abs(axis))
    j["axis"] = (u / np.linalg.norm(u)).tolist()
    ref = config.from_dict(doc).model().modes().eigenpulsations
    j["axis"] = axis
    rc, out, err = run_cli(tmp_path, doc, "modes", "FILE", "--json", capfd=capfd)
    assert "Warning" not in err
    if rc == 0:
        np.testing.assert_allclose(finite_json(out)["eigenpulsations"], ref, rtol=1e-9)
    else:
        assert_refused(rc, out, err, "chains[0].joints[1].axis")


def test_every_assembly_reports_its_condition(tmp_path, capfd):
    """`modes --json` reports the condition: geometry scale, gyration ratios, mass condition and each
    chain's compliance ratio (finite numbers; None only for rigid chains)."""
    rc, out, err = run_cli(tmp_path, paper_doc(rigid=1), "modes", "FILE", "--json", capfd=capfd)
    assert rc == 0
    cond = finite_json(out)["condition"]
    assert cond["compliance_ratios"][0] is None and all(r >= 1 for r in cond["compliance_ratios"][1:])
    # the paper's geometry: farthest point (a base point, |C_i| = √(l² + (l√3 + 2l·cos30°)²)/…) over the
    # shortest bar (l); both from design data, so the ratio is exactly computable
    l = 0.2
    far = math.hypot(l, (2 * l + l) * math.cos(math.radians(30)))
    assert cond["geometry_scale"] == pytest.approx(far / l, rel=1e-12)
    assert cond["mass_condition"] >= 1


def test_compliance_ratio_beyond_limit_refused_naming_chain():
    """A chain whose compliances (for the wrenches it carries) differ by more than 1e12 cannot be
    resolved: InputError naming the chain's bars."""
    doc = paper_doc()
    doc["chains"][1]["bars"][0]["section"] = {"A": 7.85e-5, "Ix": 1e-9, "Iy": 4.9e-10, "Iz": 4.9e-24}
    with pytest.raises(InputError) as ei:
        config.from_dict(doc).model()
    assert ei.value.path == "chains[1].bars"


# ------------------------------------------------------------------ the one-line error path
class _CasadiLike(RuntimeError):
    pass


_CasadiLike.__module__ = "casadi.casadi"


class _SlycotLike(ArithmeticError):
    pass


_SlycotLike.__module__ = "slycot.exceptions"


@pytest.mark.parametrize("exc", [
    _CasadiLike("Error in Function::call for 'solver' [IpoptInterface] at .../casadi.cpp:1401:\n"
                ".../nlpsol.cpp:395: Assertion failed\nmore\nlines"),
    _SlycotLike("\nThe QR algorithm failed to compute all the eigenvalues;\n  elements 1:3 have converged."),
    np.linalg.LinAlgError("Matrix is not positive definite\nsecond line"),
    ValueError("sys.dt: only continuous-time systems can be exported (dt = 1)"),
])
def test_third_party_errors_map_to_one_line_exit_2(exc, monkeypatch, capfd):
    """DEFECT: multi-line Slycot and CasADi messages. Every solver failure is exit 2 and one line."""
    import vibmodel.commands.core as core

    def fail(args):
        raise exc
    monkeypatch.setattr(core, "_cmd_modes", fail)
    rc = main(["modes", "paper:i"])
    out, err = capfd.readouterr()
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "internal error" not in err


def test_internal_bug_is_exit_1_one_line(monkeypatch, capfd):
    """A genuine bug (here a KeyError from a command) is exit 1 with one line, no traceback."""
    import vibmodel.commands.core as core

    def boom(args):
        raise KeyError("x" * 10_000)
    monkeypatch.setattr(core, "_cmd_modes", boom)
    rc = main(["modes", "paper:i"])
    out, err = capfd.readouterr()
    assert rc == 1 and len(err.strip().splitlines()) == 1 and "internal error" in err and len(err) < 400


def test_fmu_into_missing_directory_is_exit_2(tmp_path, capfd):
    """DEFECT: `fmu -o` into a missing directory was exit 1 `internal error`. Now exit 2, one line."""
    rc = main(["fmu", "paper:i", "-o", str(tmp_path / "missing" / "deeper" / "x.fmu")])
    out, err = capfd.readouterr()
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "internal error" not in err


def test_huge_value_quoted_at_most_80_characters(tmp_path, capfd):
    """DEFECT: a 10 MB value was echoed whole. Values in errors are quoted with at most ~80 characters."""
    doc = paper_doc()
    doc["body"]["mass"] = "x" * 1_000_000
    rc, out, err = run_cli(tmp_path, doc, "modes", "FILE", capfd=capfd)
    assert_refused(rc, out, err, "body.mass")
    assert len(err) < 300
    doc = paper_doc()
    doc["chains"][0]["name"] = "n" * 1_000_000
    rc, out, err = run_cli(tmp_path, doc, "modes", "FILE", capfd=capfd)
    assert_refused(rc, out, err, "chains[0].name")
    assert len(err) < 300


def test_response_huge_t_end_refused_not_nan(capfd):
    """`response --t-end 1e308` printed NaN in its JSON (ω·t overflows). Now exit 2 naming --t-end."""
    rc = main(["response", "paper:i", "--json", "--points", "11", "--t-end", "1e308"])
    out, err = capfd.readouterr()
    assert_refused(rc, out, err, "--t-end")


def test_response_points_bounded_under_2_gib():
    """`--points 1e8` was OOM-killed; now refused naming --points (in a subprocess under a 2 GiB limit)."""
    import os
    import subprocess
    import sys
    code = ("import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30)); "
            "from vibmodel.cli import main; sys.exit(main(['response', 'paper:i', '--json', '--points', '100000000']))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert_refused(proc.returncode, proc.stdout, proc.stderr, "--points")


@pytest.mark.parametrize("argv, field", [
    (["paper-config", "--l", "1e308"], "--l"),
    (["paper-config", "--l", "1e-300"], "--l"),
    (["hexapod-config", "--strut-diameter", "1e300"], "--strut-diameter"),
])
def test_preset_options_out_of_range_exit_2(argv, field, capfd):
    """Preset options beyond the double range were `internal error` (exit 1) or an unnamed
    OverflowError; now exit 2 naming the option."""
    rc = main(argv)
    out, err = capfd.readouterr()
    assert_refused(rc, out, err, field)
