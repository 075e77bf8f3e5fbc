"""Platform files: round trip, validation with field paths, CLI exit codes (docs/file-format.md)."""
import json
import subprocess
import sys

import numpy as np
import pytest

import vibmodel
from vibmodel import config

GOOD = """
schema = "vibmodel/1"
name = "paper, case (i)"

[body]
mass = 10.0
inertia = [0.0125, 0.0125, 0.025]
centre = [0.0, 0.0, 0.0]

[materials.steel]
E = 2.1e11
G = 8.0e10

[[chains]]
name = "A1B1C1"
rigid = false
joints = [
  { type = "spherical", at = [0.1, 0.0, 0.0] },
  { type = "prismatic", at = [0.3, 0.0, -0.34641], axis = [-0.5, 0.0, -0.86603] },
]
bars = [
  { from = [0.1, 0.0, 0.0], to = [0.3, 0.0, -0.34641], material = "steel", section = { circle = 0.01 } },
  { from = [0.3, 0.0, -0.34641], to = [0.2, 0.0, -0.51962], material = "steel", section = { circle = 0.01 } },
]
"""


def run(*args):
    return subprocess.run([sys.executable, "-m", "vibmodel.cli", *args], capture_output=True, text=True)


def test_a_one_chain_file_loads():
    plat = config.loads(GOOD)
    assert plat.chains[0].mobility() == 4
    md = plat.model().modes()
    assert md.mechanism_dof == 4      # one chain constrains only 2 motions


@pytest.mark.parametrize("reading", ["consistent", "published"])
@pytest.mark.parametrize("rigid", [None, 2])
def test_round_trip_is_exact(reading, rigid, tmp_path):
    plat = vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02), rigid_chain=rigid, reading=reading, E=(2e11, 2.1e11, 1e11))
    path = config.save(plat, tmp_path / "p.toml")
    again = config.load(path)
    assert again == plat
    assert np.array_equal(again.model().modes().eigenpulsations, plat.model().modes().eigenpulsations)


def test_hexapod_round_trip_and_special_strings(tmp_path):
    plat = vibmodel.hexapod_platform()
    import dataclasses
    plat = dataclasses.replace(plat, name='quote " back\\slash ünïcode')
    assert config.loads(config.dumps(plat)) == plat


def test_paper_config_cli_matches_api(tmp_path):
    out = tmp_path / "p.toml"
    r = run("paper-config", "--l", "0.2", "--d", "0.01,0.01,0.01", "--rigid-chain", "1", "--reading", "published", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert config.load(out) == vibmodel.paper_platform(0.2, (0.01,) * 3, rigid_chain=1, reading="published")
    r = run("modes", str(out), "--json")
    d = json.loads(r.stdout)
    assert d["dof"] == 4 and d["mechanism_dof"] == 0 and len(d["eigenpulsations"]) == 4
    assert abs(d["eigenpulsations"][0] - 25.83) < 0.01 * 25.83
    assert isinstance(d["blocks"], list)


BAD = [
    ("section = { circle = 0.01 } },\n]", "section = { circle = -0.01 } },\n]", "chains[0].bars[1].section.circle: must be > 0, got -0.01"),
    ('type = "spherical"', 'type = "ball"', "chains[0].joints[0].type: unknown joint type 'ball'"),
    ("mass = 10.0", "", "body.mass: missing required field"),
    ('schema = "vibmodel/1"', 'schema = "vibmodel/2"', "schema: must be 'vibmodel/1'"),
    ("mass = 10.0", "mass = nan", "body.mass: must be finite"),
    ("{ from = [0.3, 0.0, -0.34641], to", "{ from = [0.31, 0.0, -0.34641], to", "chains[0].bars[1].from: must equal the previous bar's 'to'"),
    ('material = "steel", section = { circle = 0.01 } },\n  { from', 'material = "iron", section = { circle = 0.01 } },\n  { from', "chains[0].bars[0].material: unknown material 'iron'"),
    ("E = 2.1e11", "E = 0", "materials.steel.E: must be > 0, got 0"),
    ("axis = [-0.5, 0.0, -0.86603]", "axis = [0, 0, 0]", "chains[0].joints[1].axis: must be a non-zero vector"),
    ("inertia = [0.0125, 0.0125, 0.025]", "inertia = [0.0125, -0.0125, 0.025]", "body.inertia: must be positive definite"),
    ("rigid = false", "rigid = false\ncolour = 'red'", "chains[0].colour: unknown field"),
]


@pytest.mark.parametrize("old,new,message", BAD)
def test_bad_input_names_the_field(old, new, message, tmp_path):
    assert old in GOOD
    text = GOOD.replace(old, new, 1)
    with pytest.raises(vibmodel.InputError) as exc:
        config.loads(text)
    assert message in str(exc.value)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    r = run("modes", str(path))
    assert r.returncode == 2
    assert message in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_chain_that_does_not_reach_the_base():
    text = GOOD.replace(GOOD[GOOD.index("bars = ["):], "bars = []\n")
    with pytest.raises(vibmodel.InputError, match=r"chains\[0\]\.bars: must list at least one bar"):
        config.loads(text)


def test_missing_file_and_bad_toml(tmp_path):
    r = run("modes", str(tmp_path / "nope.toml"))
    assert r.returncode == 2 and "not found" in r.stderr and "Traceback" not in r.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text("schema = \n")
    r = run("modes", str(bad))
    assert r.returncode == 2 and "TOML" in r.stderr


def test_cli_static_and_paper_shortcut():
    r = run("static", "paper:i", "--wrench", "0,0,-10,0,0,0", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    # vertical load, symmetric platform: pure δZ, the three chains share it equally
    assert d["delta"]["delta_Z"] < 0 and abs(d["delta"]["theta_X"]) < 1e-12
    fz = [w[2] for w in d["chain_wrenches"].values()]
    assert np.allclose(fz, -10 / 3)


def test_statics_equilibrium_and_joint_motions():
    """Σ chain wrenches = applied wrench; Δ = C ηF_chain + U ξ for every chain (eq. 24)."""
    from vibmodel.mechanics.screws import ETA
    F = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.05])
    model = vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02)).model()
    res = model.static(F)
    assert np.allclose(sum(res.chain_wrenches.values()), F, atol=1e-10)
    for chain in model.platform.chains:
        w = ETA @ res.chain_wrenches[chain.name]
        recon = chain.compliance() @ w + chain.joint_screws() @ res.joint_motions[chain.name]
        assert np.allclose(recon, res.delta, atol=1e-12 * np.abs(res.delta).max())
        assert np.allclose(chain.joint_screws().T @ w, 0, atol=1e-10)   # joint equilibrium Uᵀ η F = 0
