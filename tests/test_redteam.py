"""Red-team regression tests for the core (screw model, platform files, CLI, public API).

Two kinds of tests live here:

* properties that were attacked and held (random platforms with every joint type vs the
  independent frame FE model, rigid-chain symmetry, scaling laws, round trips, bad inputs);
* reproducers of the defects found by the red team (each names the defect in its docstring).
"""
from __future__ import annotations

import copy
import dataclasses
import subprocess
import sys

import numpy as np
import pytest

import vibmodel
from vibmodel import config
from vibmodel.cli import main
from reference import frame_fe as fe

ETA = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])
JOINT_TYPES = ["spherical", "revolute", "prismatic", "cylindrical", "universal", "planar", "clamped"]


# ------------------------------------------------------------------------------ generators
def _unit(rng):
    v = rng.normal(size=3)
    return (v / np.linalg.norm(v)).tolist()


def _joint(rng, at):
    t = str(rng.choice(JOINT_TYPES))
    j = {"type": t, "at": [float(x) for x in at]}
    if t == "spherical" and rng.random() < 0.5:
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        j["axes"] = [list(map(float, a)) for a in (q + 0.3 * rng.normal(size=(3, 3))).T]
    elif t in ("revolute", "prismatic", "cylindrical"):
        j["axis"] = _unit(rng)
    elif t == "universal":
        j["axes"] = [_unit(rng), _unit(rng)]
    elif t == "planar":
        j["normal"] = _unit(rng)
    return j


def _section(rng, scale):
    k = int(rng.integers(4))
    d = scale * rng.uniform(0.005, 0.03)
    if k == 0:
        s = {"circle": d}
    elif k == 1:
        s = {"tube": [d, d * rng.uniform(0, 0.9)]}
    elif k == 2:
        s = {"rectangle": [d, d * rng.uniform(0.2, 3)]}
    else:
        a = d * d
        s = {"A": a, "Ix": a * a * rng.uniform(0.05, 0.2), "Iy": a * a * rng.uniform(0.05, 0.2),
             "Iz": a * a * rng.uniform(0.05, 0.2)}
    if k >= 2 and rng.random() < 0.5:
        s["y"] = _unit(rng)
    return s


def random_doc(rng, scale=1.0, nrigid=0, max_joints=4):
    """A random platform: 3-7 chains of 1-4 bars, 0-`max_joints` joints of any type at any
    connection point (several at one point allowed), every section kind, offset centre of mass
    and a full (physical) 3×3 inertia."""
    chains = []
    for c in range(int(rng.integers(max(3, nrigid + 1), 8))):
        nb = int(rng.integers(1, 5))
        pts = [scale * rng.normal(size=3) * 0.3]
        for _ in range(nb):
            pts.append(pts[-1] + scale * (rng.normal(size=3) * 0.3 + np.array([0, 0, -0.3])))
        mat = str(rng.choice(["m0", "m1"]))
        bars = [{"from": pts[b].tolist(), "to": pts[b + 1].tolist(), "material": mat,
                 "section": _section(rng, scale)} for b in range(nb)]
        joints = [_joint(rng, pts[int(rng.integers(0, nb + 1))]) for _ in range(int(rng.integers(0, max_joints + 1)))]
        chains.append({"name": f"c{c}", "rigid": c < nrigid, "joints": joints, "bars": bars})
    m = float(rng.uniform(1, 20))
    p = rng.normal(size=(5, 3)) * scale * 0.2
    w = rng.uniform(0.1, 1, 5)
    w = w / w.sum() * m
    c = (w[:, None] * p).sum(0) / m
    J = sum(wi * ((q - c) @ (q - c) * np.eye(3) - np.outer(q - c, q - c)) for wi, q in zip(w, p))
    return {"schema": "vibmodel/1", "name": "random", "body": {"mass": m, "inertia": J.tolist(), "centre": c.tolist()},
            "materials": {"m0": {"E": 2.1e11, "G": 8e10}, "m1": {"E": 7e10, "G": 2.6e10}}, "chains": chains}


def _fe_eigenpulsations(doc):
    """frame_fe eigenpulsations, with the rigid-chain motion space found with an absolute floor
    (frame_fe's relative-only tolerance calls a fully mobile rigid chain 'locked')."""
    st = fe.platform_stiffness(doc)
    rig = [c["K"] for c in st["chains"] if c["rigid"]]
    if rig:
        lc = st["length_scale"]
        d = np.diag([1.0] * 3 + [1.0 / lc] * 3)
        ks = sum(d @ k @ d for k in rig)
        w, v = np.linalg.eigh(0.5 * (ks + ks.T))
        st["P"] = d @ v[:, w <= 1e-10 * max(np.max(np.abs(w)), 1.0 / lc)]
    return st, fe.eigenpulsations_from(st)


def _run(argv, capsys):
    try:
        rc = main(argv)
    except SystemExit as e:  # argparse
        rc = e.code
    out, err = capsys.readouterr()
    return rc, out, err


# ------------------------------------------------------------------------------ held up
@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("scale", [1e-3, 1.0, 10.0])
def test_random_platforms_every_joint_type_match_frame_fe(seed, scale):
    """Chain stiffnesses (ηK = Πᵀ K_FE Π) and eigenpulsations agree with frame_fe to 1e-6."""
    rng = np.random.default_rng(1000 * seed + int(np.log10(scale) + 3))
    for nrigid in (0, 1, 2):
        doc = random_doc(rng, scale=scale, nrigid=nrigid, max_joints=6 if nrigid else 4)
        plat = config.from_dict(doc)
        try:
            model = plat.model()
        except vibmodel.LockedError:
            st, pf = _fe_eigenpulsations(doc)
            assert pf.size == 0
            continue
        st, pf = _fe_eigenpulsations(doc)
        p = model.modes().eigenpulsations
        typical = max([np.linalg.norm(k["K"]) for k in st["chains"] if not k["rigid"]] + [0.0])
        for ch, kfe, ks in zip(plat.chains, st["chains"], model.chain_stiffness):
            if ks is not None:
                ref = ETA @ kfe["K"] @ ETA
                den = max(np.linalg.norm(ref), 1e-12 * typical)
                if den > 1e-6:       # (a fully mobile chain has K = 0 up to rounding)
                    assert np.linalg.norm(ks - ref) / den < 1e-6, ch.name
        assert p.shape == pf.shape
        if pf.size and pf.max() > 1e-6:
            nz = pf > 1e-9 * pf.max()
            np.testing.assert_allclose(p[nz], pf[nz], rtol=1e-6)
            assert np.all(p[~nz] == 0)


@pytest.mark.parametrize("reading", ["consistent", "published"])
@pytest.mark.parametrize("d", [(0.01, 0.01, 0.01), (0.03, 0.01, 0.02)])
def test_rigid_chain_index_is_a_relabelling(reading, d):
    """By the 120° symmetry, chain k rigid with diameters d equals chain 1 rigid with d rotated."""
    p1 = vibmodel.paper_platform(0.2, d, rigid_chain=1, reading=reading).model().modes().eigenpulsations
    for k in (2, 3):
        dk = tuple(np.roll(d, k - 1))
        pk = vibmodel.paper_platform(0.2, dk, rigid_chain=k, reading=reading).model().modes().eigenpulsations
        np.testing.assert_allclose(pk, p1, rtol=1e-12)


def test_scaling_laws():
    """p ∝ 1/√m (J ∝ m), p ∝ √E (G alike), p ∝ √s under full geometric similarity (l, d × s)."""
    ref = vibmodel.paper_platform(0.2).model().modes().eigenpulsations
    np.testing.assert_allclose(vibmodel.paper_platform(0.2, m=40.0).model().modes().eigenpulsations, ref / 2, rtol=1e-12)
    np.testing.assert_allclose(vibmodel.paper_platform(0.2, E=8.4e11, G=3.2e11).model().modes().eigenpulsations,
                               2 * ref, rtol=1e-12)
    np.testing.assert_allclose(vibmodel.paper_platform(2.0, (0.1,) * 3).model().modes().eigenpulsations,
                               np.sqrt(10) * ref, rtol=1e-12)


def test_random_round_trip_exact():
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = config.from_dict(random_doc(rng, nrigid=int(rng.integers(0, 2))))
        text = config.dumps(p)
        p2 = config.loads(text)
        assert p2 == p
        assert config.dumps(p2) == text


def test_modes_mass_normalised_and_residuals_on_random_platforms():
    rng = np.random.default_rng(7)
    for it in range(15):
        try:
            m = config.from_dict(random_doc(rng, nrigid=it % 3)).model()
        except vibmodel.LockedError:
            continue
        md = m.modes()
        phi, p = md.shapes, md.eigenpulsations
        assert np.all(np.isfinite(p)) and np.all(np.diff(p) <= 0)
        np.testing.assert_allclose(phi.T @ m.mass @ phi, np.eye(m.dof), atol=1e-9)
        r = m.stiffness @ phi - m.mass @ phi * p**2
        assert np.max(np.abs(r)) <= 1e-12 * np.abs(m.stiffness).max() * max(1.0, np.abs(phi).max())
        assert len(md.blocks) == 1   # no symmetry: one block


def test_rigid_limit_on_random_platform():
    """Stiffening one chain by s: the low eigenpulsations converge to the rigid-chain ones with an
    error ∝ 1/s (checked from 1e12 to 1e14) and are within 1e-9 at s = 1e16."""
    rng = np.random.default_rng(11)
    done = 0
    while done < 3:
        doc = random_doc(rng)
        doc["materials"]["stiff"] = {"E": 2.1e11, "G": 8e10}
        for b in doc["chains"][0]["bars"]:
            b["material"] = "stiff"
        rig = copy.deepcopy(doc)
        rig["chains"][0]["rigid"] = True
        try:
            pr = config.from_dict(rig).model().modes().eigenpulsations
        except vibmodel.LockedError:
            continue
        if pr.size == 6 or pr.min() <= 0:
            continue
        err = []
        for s in (1e12, 1e14, 1e16):
            doc["materials"]["stiff"] = {"E": 2.1e11 * s, "G": 8e10 * s}
            pe = config.from_dict(doc).model().modes().eigenpulsations
            err.append(np.max(np.abs(pe[6 - pr.size:] - pr) / pr))
        assert err[2] < 1e-9
        assert 80 < err[0] / err[1] < 120
        done += 1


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
def test_bad_files_one_line_exit_2(tmp_path, capsys, mutation, path):
    doc = config.to_dict(vibmodel.paper_platform())
    mutation(doc)
    f = tmp_path / "bad.toml"
    f.write_text(_dump_doc(doc))
    rc, out, err = _run(["modes", str(f), "--json"], capsys)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and path in err and "Traceback" not in err


def _dump_doc(doc):
    """Write a (possibly invalid) platform dict as TOML with vibmodel's own value writer."""
    from vibmodel.config import _toml_key, _toml_value
    out = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in doc.items() if k not in ("body", "materials", "chains")]
    if "body" in doc:
        out += ["[body]"] + [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in doc["body"].items()]
    for name, m in doc.get("materials", {}).items():
        out += [f"[materials.{_toml_key(name)}]"] + [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in m.items()]
    if doc.get("chains") == []:
        out.insert(0, "chains = []")
    for c in doc.get("chains", []):
        out += ["[[chains]]"] + [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in c.items()]
    return "\n".join(out) + "\n"


def test_mechanisms_and_locked(tmp_path, capsys):
    base = vibmodel.paper_platform()
    two = dataclasses.replace(base, chains=base.chains[:2])
    f = tmp_path / "two.toml"
    config.save(two, f)
    rc, out, err = _run(["modes", str(f), "--json"], capsys)
    import json
    assert rc == 0 and json.loads(out)["mechanism_dof"] == 2
    rc, out, err = _run(["static", str(f), "--wrench", "1,0,0,0,0,0"], capsys)
    assert rc == 2 and "2 free motion" in err and len(err.strip().splitlines()) == 1
    locked = dataclasses.replace(base, chains=tuple(dataclasses.replace(c, rigid=True) for c in base.chains))
    config.save(locked, f)
    rc, out, err = _run(["modes", str(f)], capsys)
    assert rc == 2 and "locked" in err


# ------------------------------------------------------------------------------ defects found
def test_vibmodel_statespace_callable_twice():
    """DEFECT: ``vibmodel.statespace`` is a lazy attribute, but importing the submodule
    ``vibmodel.statespace`` binds the *module* to that name, so the second call (or any call after
    anything imported ``vibmodel.statespace``) raises ``TypeError: 'module' object is not callable``."""
    m = vibmodel.paper_platform().model()
    vibmodel.statespace(m)
    assert callable(vibmodel.statespace)
    vibmodel.statespace(m)


@pytest.mark.parametrize("bad_type", ["[\"spherical\"]", "{ a = 1 }"])
def test_non_string_joint_type_is_an_input_error(tmp_path, capsys, bad_type):
    """DEFECT: ``type = ["spherical"]`` (or a table) crashes with ``TypeError: unhashable type``
    in ``config._joint`` (``jt not in JOINT_TYPES``) instead of exit 2 naming the field."""
    text = config.dumps(vibmodel.paper_platform()).replace('{ type = "spherical"', "{ type = " + bad_type, 1)
    f = tmp_path / "bad.toml"
    f.write_text(text)
    rc, out, err = _run(["modes", str(f)], capsys)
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


def test_chain_named_rigid_keeps_its_wrench():
    """DEFECT: ``StaticResult.chain_wrenches["rigid"]`` (the rigid chains' reaction) overwrites
    the wrench of an elastic chain that is legitimately named ``rigid``."""
    p = vibmodel.paper_platform(rigid_chain=1)
    p = dataclasses.replace(p, chains=(p.chains[0], dataclasses.replace(p.chains[1], name="rigid"), p.chains[2]))
    m = p.model()
    st = m.static([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    own = vibmodel.mechanics.screws.ETA @ (m.chain_stiffness[1] @ st.delta)
    np.testing.assert_allclose(st.chain_wrenches["rigid"], own, atol=1e-12)


def _vertical_doc(eps):
    chains = []
    for i in range(3):
        a = 2 * np.pi * i / 3
        p0 = [0.2 * np.cos(a), 0.2 * np.sin(a), 0.0]
        p1 = [p0[0], p0[1] + (eps if i == 0 else 0.0), -1.0]
        chains.append({"name": f"c{i}", "joints": [{"type": "spherical", "at": p0}],
                       "bars": [{"from": p0, "to": p1, "material": "s", "section": {"rectangle": [0.01, 0.03]}}]})
    return {"schema": "vibmodel/1", "body": {"mass": 5.0, "inertia": [0.1, 0.1, 0.15]},
            "materials": {"s": {"E": 2e11, "G": 8e10}}, "chains": chains}


@pytest.mark.parametrize("eps", [1e-11, 1e-10, 5e-10])
def test_nearly_vertical_rectangular_bar_matches_frame_fe(eps):
    """DEFECT: a bar tilted by 1e-12..1e-9 from vertical gets the fallback local y (e_Y) in
    ``screws.frame_from_x`` (threshold 1e-9) but e_Z × x in frame_fe (threshold 1e-12): the
    rectangle is turned 90°, eigenpulsations differ by 36 %."""
    doc = _vertical_doc(eps)
    p = config.from_dict(doc).model().modes().eigenpulsations
    np.testing.assert_allclose(p, fe.eigenpulsations(doc), rtol=1e-6)


def test_near_parallel_prismatic_pair_translation_invariant():
    """DEFECT: the rank decision for a chain's joint screws (``chains.span_basis``:
    ``s > 1e-9·max(1, s0)`` on screws whose translations are scaled by 1/ℓ, ℓ = distance of
    the chain from O) depends on where O is: two prismatic joints 3e-8 rad apart are independent
    near O and 'redundant' 100 m away, so translating the platform changes the eigenpulsations
    (3 zero modes appear / disappear)."""
    doc = config.to_dict(vibmodel.paper_platform(0.2))
    for c in doc["chains"]:
        ax = np.array(c["joints"][1]["axis"])
        perp = np.cross(ax, [0.0, 0.0, 1.0])
        b = ax + 3e-8 * perp / np.linalg.norm(perp)
        c["joints"].append({"type": "prismatic", "at": c["joints"][1]["at"], "axis": (b / np.linalg.norm(b)).tolist()})
    far = copy.deepcopy(doc)
    t = np.array([100.0, 0.0, 0.0])
    for c in far["chains"]:
        for j in c["joints"]:
            j["at"] = (np.array(j["at"]) + t).tolist()
        for bar in c["bars"]:
            bar["from"], bar["to"] = (np.array(bar["from"]) + t).tolist(), (np.array(bar["to"]) + t).tolist()
    far["body"]["centre"] = t.tolist()
    a = config.from_dict(doc).model().modes()
    b = config.from_dict(far).model().modes()
    assert a.mechanism_dof == b.mechanism_dof
    np.testing.assert_allclose(a.eigenpulsations, b.eigenpulsations, rtol=1e-6)


@pytest.mark.parametrize("section", [{"circle": 1e-100}, {"circle": 1e100},
                                     {"A": 7.85e-5, "Ix": 1e-300, "Iy": 4.9e-10, "Iz": 4.9e-10}])
def test_extreme_but_positive_sections_never_traceback(tmp_path, section):
    """DEFECT: positive, finite section values whose derived properties under/overflow
    (d⁴ = 0, d⁴ = inf) or whose compliance ratio exceeds ~1e16 crash with ZeroDivisionError,
    OverflowError or LinAlgError tracebacks (the CLI only catches VibmodelError)."""
    doc = config.to_dict(vibmodel.paper_platform())
    doc["chains"][0]["bars"][0]["section"] = section
    f = tmp_path / "x.toml"
    f.write_text(_dump_doc(doc))
    r = subprocess.run([sys.executable, "-m", "vibmodel.cli", "modes", str(f), "--json"], capture_output=True, text=True)
    assert "Traceback" not in r.stderr and r.returncode in (0, 2)
    assert "nan" not in r.stdout.lower()
