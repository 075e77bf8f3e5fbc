"""One parameter-path grammar (vibmodel.system.paths) for the sweeps and the parametric FMU.

Truth: the fields each path names are written out by hand from the platforms built here (the
paper's three two-bar chains, a chain made rigid, a rigid bar, a clamped, a flexure and a spring
joint); the two users must then accept the same paths, refuse the same malformed ones with the same
message, and differ only where :data:`LIMITS` says (one number per sweep; the FMU's symbolic build).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import vibmodel
from vibmodel.analysis.sweep import apply_value, resolve, sweep
from vibmodel.errors import InputError
from vibmodel.mechanics.bars import Material
from vibmodel.mechanics.joints import Joint
from vibmodel.system.parameters import resolve_parameter
from vibmodel.system.paths import LIMITS, path_unit, resolve_path


def platform() -> vibmodel.Platform:
    """The paper's platform with chain 2 rigid, bar [0][1] rigid, joint [0][1] clamped, joint [1][0] a
    flexure with a 6×6 stiffness, joint [2][0] a spherical joint with springs (1, 2, 3) N·m/rad, and
    the bars of chain 1 of material "alu"."""
    p = vibmodel.paper_platform(0.2)
    c0, c1, c2 = p.chains
    c0 = replace(c0, bars=(c0.bars[0], replace(c0.bars[1], material=None, section=None, rigid=True)),
                 joints=(c0.joints[0], Joint("clamped", c0.joints[1].at)))
    K = tuple(tuple(float(i == j) for j in range(6)) for i in range(6))
    alu = Material(7e10, 2.6e10, "alu", density=2700.0)
    c1 = replace(c1, rigid=True, bars=tuple(replace(b, material=alu) for b in c1.bars),
                 joints=(Joint("flexure", c1.joints[0].at, stiffness=K), c1.joints[1]))
    c2 = replace(c2, joints=(replace(c2.joints[0], stiffness=(1.0, 2.0, 3.0)), c2.joints[1]))
    return replace(p, chains=(c0, c1, c2))


P = platform()

# path → (kind, bars, joints, index, unit), written from the platform's description above
NAMED = {
    "chains[*].bars[*].section.circle": ("circle", ((0, 0), (1, 0), (1, 1), (2, 0), (2, 1)), (), (), "m"),
    "chains[2].bars[1].section.Iz": ("Iz", ((2, 1),), (), (), "m4"),
    "chains[0].bars[0].stiffness_length": ("stiffness_length", ((0, 0),), (), (), "m"),
    "materials.steel.E": ("E", ((0, 0), (2, 0), (2, 1)), (), (), "Pa"),
    "materials.alu.density": ("density", ((1, 0), (1, 1)), (), (), "kg/m3"),
    "chains[2].material.G": ("G", ((2, 0), (2, 1)), (), (), "Pa"),
    "chains[0].bars[0].material.density": ("density", ((0, 0),), (), (), "kg/m3"),
    "chains[2].joints[0].stiffness": ("joint_stiffness", (), ((2, 0),), (), "N.m/rad"),
    "chains[2].joints[0].stiffness[1]": ("joint_stiffness", (), ((2, 0),), (1,), "N.m/rad"),
    "chains[2].joints[1].damping": ("joint_damping", (), ((2, 1),), (), "N.s/m"),
    "chains[*].joints[*].damping[0]": ("joint_damping", (), ((0, 0), (1, 0), (1, 1), (2, 0), (2, 1)), (0,),
                                       "N.m.s/rad, N.s/m"),
    "body.mass": ("mass", (), (), (), "kg"),
    "body.inertia[*]": ("inertia", (), (), (0, 1, 2), "kg.m2"),
    "body.centre[2]": ("centre", (), (), (2,), "m"),
    "chains[1].rigid": ("rigid", (), (), (), "1"),
    "geometry.scale": ("scale", (), (), (), "1"),
}


@pytest.mark.parametrize("path", NAMED)
def test_paths_name_the_fields_of_the_platform(path):
    a = resolve_path(P, path)
    assert (a.kind, a.bars, a.joints, a.index, a.unit) == NAMED[path]
    assert path_unit(path, P) == NAMED[path][4]


def test_the_fmu_counts_the_bars_of_a_rigid_chain_as_rigid():
    assert resolve_path(P, "chains[*].bars[*].section.circle", "fmu").bars == ((0, 0), (2, 0), (2, 1))
    with pytest.raises(InputError, match="no elastic bar uses material 'alu'"):
        resolve_path(P, "materials.alu.E", "fmu")


# malformed or impossible paths: the same message from the grammar, the sweep and the FMU
REFUSED = {
    "body.colour": "unknown parameter path",
    "chains[0].bars[0].section.diameter": "unknown parameter path",
    "body.centre[*]": "unknown parameter path",
    "chains[0].joints[0].stiffness[x]": "unknown parameter path",
    "chains[3].rigid": "chain index 3 out of range (3 chains)",
    "chains[0].bars[2].section.A": "bar index 2 out of range (2 bars)",
    "chains[0].joints[2].stiffness": "joint index 2 out of range (2 joints)",
    "chains[2].joints[0].stiffness[3]": "freedom index 3 out of range (3 freedoms)",
    "chains[0].bars[1].section.A": "chains[0].bars[1] is rigid (or in a rigid chain)",
    "chains[0].bars[1].stiffness_length": "chains[0].bars[1] is rigid (or in a rigid chain)",
    "chains[0].joints[1].stiffness": "chains[0].joints[1] is clamped: it has no freedom to hold",
    "chains[1].joints[0].stiffness[0]": "chains[1].joints[0].stiffness is a 6×6 matrix",
    "materials.wood.E": "no elastic bar uses material 'wood'; materials: ['alu', 'steel']",
    "chains[0].joints[0].at": "is a structural field",
    "chains[0].bars[0].from": "is a structural field",
    "chains[0].name": "is a structural field",
    "  ": "a parameter must be a non-empty path string",
}


def message(fn, *args) -> str | None:
    try:
        fn(*args)
    except InputError as e:
        return str(e)
    return None


@pytest.mark.parametrize("path", REFUSED)
def test_both_users_refuse_malformed_paths_alike(path):
    grammar = message(resolve_path, P, path)
    assert grammar is not None and REFUSED[path] in grammar
    assert message(resolve, P, path) == grammar
    assert message(resolve_parameter, P, path) == grammar


ACCEPTED_BY_BOTH = ["chains[2].bars[*].section.circle", "chains[0].bars[0].section.A", "materials.steel.G",
                    "chains[2].material.E", "chains[0].bars[0].stiffness_length", "body.mass", "body.inertia[1]",
                    "body.centre[0]", "chains[2].joints[0].stiffness[1]"]
SWEEP_ONLY = ["chains[1].rigid", "geometry.scale", "chains[2].joints[0].damping[2]"]
#: tunable in an FMU only where the file gives them a value: a massless bar or a released freedom is structural
FMU_WHERE_SET = {"materials.steel.density": "massless bars", "chains[0].joints[0].stiffness": "has no spring",
                 "chains[2].joints[0].stiffness": "different values"}
FMU_ONLY = ["body.inertia", "body.centre", "damping.zeta", "chains[2].bars[0].section.tube"]


def test_the_users_differ_only_where_their_limits_say():
    tube = vibmodel.hexapod_platform()          # its strut's second bar is a tube
    for path in ACCEPTED_BY_BOTH:
        assert message(resolve, P, path) is None, path
        assert message(resolve_parameter, P, path) is None, path
    for path in SWEEP_ONLY:
        assert message(resolve, P, path) is None, path
        assert message(resolve_parameter, P, path) == f"{path}: {LIMITS['fmu'][resolve_path(P, path).kind]}"
    for path, text in FMU_WHERE_SET.items():
        assert message(resolve, P, path) is None, path
        assert text in message(resolve_parameter, P, path), path
    for path in FMU_ONLY:
        where = tube if path.endswith("tube") else P
        where_path = "chains[0].bars[1].section.tube" if path.endswith("tube") else path
        assert message(resolve_parameter, where, where_path) is None, path
        kind = resolve_path(where, where_path).kind
        assert message(resolve, where, where_path) == f"{where_path}: {LIMITS['sweep'][kind]}"


def test_new_fields_are_set_by_a_sweep_value():
    """Joint springs and dashpots, material densities: the dataclass fields get the swept value."""
    t = resolve(P, "chains[2].joints[0].stiffness[1]")
    assert apply_value(P, t, 5.0).chains[2].joints[0].stiffness == (1.0, 5.0, 3.0)
    t = resolve(P, "chains[0].joints[0].damping[2]")                  # no dashpots yet: the others stay 0
    assert apply_value(P, t, 0.5).chains[0].joints[0].damping == (0.0, 0.0, 0.5)
    t = resolve(P, "chains[*].joints[1].stiffness")                   # one number on every freedom
    joints = [j for c in apply_value(P, t, 7.0).chains for j in c.joints]  # (the clamped joint skipped)
    assert [j.stiffness for j in joints] == [(), (), K6, (7.0,), (1.0, 2.0, 3.0), (7.0,)]
    with pytest.raises(InputError, match=r"chains\[1\].joints\[0\].stiffness is a 6×6 matrix"):
        resolve(P, "chains[*].joints[*].stiffness")
    t = resolve(P, "materials.alu.density")
    bars = [b for c in apply_value(P, t, 2800.0).chains for b in c.bars]
    assert [None if b.material is None else b.material.density for b in bars] == [0.0, None, 2800.0, 2800.0, 0.0,
                                                                                  0.0]


K6 = P.chains[1].joints[0].stiffness


def test_density_and_joint_sweeps_run_one_by_one_and_check_values():
    paper = vibmodel.paper_platform(0.2)
    sw = sweep(paper, "chains[0].joints[0].stiffness", [0.0, 1.0])
    assert sw.method == "loop" and sw.to_dict()["units"]["values"] == "N.m/rad"
    with pytest.raises(InputError, match="must be >= 0, got -1"):
        sweep(paper, "materials.steel.density", [-1.0])
    with pytest.raises(InputError, match="solved one configuration at a time: use method='loop'"):
        sweep(paper, "materials.steel.density", [0.0], method="batched")
    assert np.isclose(resolve(paper, "materials.steel.density", 2.0).factor, 2.0)
