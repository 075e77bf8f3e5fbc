"""The platform-file fields of issue 25: material ``density``, joint ``stiffness`` / ``damping``, the
``flexure`` joint, top-level ``strut_order``: each error names its field, each value round-trips
through ``dumps`` / ``loads`` exactly, and a file without them is written as before."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

import vibmodel
from vibmodel import config
from vibmodel.errors import InputError
from vibmodel.mechanics.joints import Joint


def _doc() -> dict:
    """The hexapod's document (each leg: a spherical joint at the platform, a universal one at the base)."""
    return copy.deepcopy(config.to_dict(vibmodel.hexapod_platform()))


def _joint_doc(joint: dict) -> dict:
    """The hexapod's document with the first leg's body-side joint replaced by ``joint`` (at its point)."""
    doc = _doc()
    first = doc["chains"][0]["joints"][0]
    doc["chains"][0]["joints"][0] = {"at": first["at"], **joint}
    return doc


def _error(doc: dict) -> InputError:
    with pytest.raises(InputError) as info:
        config.from_dict(doc)
    return info.value


def _round_trip(doc: dict) -> vibmodel.Platform:
    """The platform of ``doc``, checked to come back equal (and written identically) through the text."""
    p = config.from_dict(doc)
    text = config.dumps(p)
    q = config.loads(text)
    assert q == p and config.dumps(q) == text
    return q


EYE6 = [[float(i == k) for k in range(6)] for i in range(6)]


# -- density ----------------------------------------------------------------------------------
def test_density_round_trips_and_defaults_to_zero():
    doc = _doc()
    assert config.from_dict(doc).chains[0].bars[0].material.density == 0.0
    doc["materials"]["steel"]["density"] = 7850.0
    q = _round_trip(doc)
    assert {b.material.density for c in q.chains for b in c.bars} == {7850.0}
    assert "density = 7850.0" in config.dumps(q)


@pytest.mark.parametrize(("value", "what"), [(-1.0, ">= 0"), (math.inf, "finite"), (math.nan, "finite"),
                                             ("7850", "number"), (True, "number"), (1e101, "at most")])
def test_bad_density_is_named(value, what):
    doc = _doc()
    doc["materials"]["steel"]["density"] = value
    exc = _error(doc)
    assert exc.path == "materials.steel.density" and what in exc.message


def test_density_with_a_stiffness_length_is_refused():
    doc = _doc()
    doc["materials"]["steel"]["density"] = 7850.0
    doc["chains"][2]["bars"][1]["stiffness_length"] = 0.3
    exc = _error(doc)
    assert exc.path == "chains[2].bars[1].stiffness_length"
    assert "cannot be combined with a material density" in exc.message
    doc["materials"]["steel"]["density"] = 0.0          # massless: the paper's published reading is allowed
    assert config.from_dict(doc).chains[2].bars[1].stiffness_length == 0.3


def test_materials_differing_only_in_density_stay_distinct():
    """Two materials of the same name and moduli but different densities are written as two."""
    p = vibmodel.hexapod_platform()
    doc = config.to_dict(p)
    doc["materials"]["dense"] = {"E": 2.1e11, "G": 8e10, "density": 7850.0}
    doc["chains"][0]["bars"][0]["material"] = "dense"
    q = _round_trip(doc)
    assert [b.material.density for b in q.chains[0].bars] == [7850.0, 0.0]


# -- joint stiffness and damping --------------------------------------------------------------
@pytest.mark.parametrize(("joint", "stored"), [
    ({"type": "spherical", "stiffness": 100.0}, (100.0,)),
    ({"type": "spherical", "stiffness": [1.0, 0.0, 3.0]}, (1.0, 0.0, 3.0)),
    ({"type": "spherical", "stiffness": 0}, (0.0,)),
    ({"type": "revolute", "axis": [0.0, 0.0, 1.0], "stiffness": [5.0]}, (5.0,)),
    ({"type": "prismatic", "axis": [0.0, 0.0, 1.0], "stiffness": 2e7}, (2e7,)),
    ({"type": "cylindrical", "axis": [0.0, 0.0, 1.0], "stiffness": [10.0, 1e6]}, (10.0, 1e6)),
    ({"type": "planar", "normal": [0.0, 0.0, 1.0], "stiffness": [1.0, 2.0, 3.0]}, (1.0, 2.0, 3.0)),
    ({"type": "universal", "axes": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], "stiffness": [1.0, 2.0]}, (1.0, 2.0)),
])
def test_joint_stiffness_forms_are_stored_and_round_trip(joint, stored):
    q = _round_trip(_joint_doc(joint))
    j = q.chains[0].joints[0]
    assert j.stiffness == stored and j.damping == ()
    # the spring matrix: k·I for one number, diag(k) for one per freedom (the file format's rule)
    n = j.freedoms()
    expected = stored[0] * np.eye(n) if len(stored) == 1 else np.diag(stored)
    assert np.array_equal(j.spring_matrix(), expected)


def test_damping_beside_stiffness_round_trips():
    q = _round_trip(_joint_doc({"type": "spherical", "stiffness": 100.0, "damping": [0.1, 0.2, 0.3]}))
    assert q.chains[0].joints[0].damping == (0.1, 0.2, 0.3)
    assert "damping = [0.1, 0.2, 0.3]" in config.dumps(q)


@pytest.mark.parametrize("field", ["stiffness", "damping"])
@pytest.mark.parametrize(("value", "what"), [
    (-1.0, ">= 0"), (math.inf, "finite"), (math.nan, "finite"), ("1", "number"), (True, "number"),
    (1e101, "at most"), ([1.0, 2.0], "list of 3"), ([1.0, 2.0, 3.0, 4.0], "list of 3"), ([1.0, -2.0, 3.0], ">= 0"),
    ([1.0, True, 3.0], "number"), ([], "list of 3"), (EYE6, "flexure only"), ({"k": 1.0}, "number"),
])
def test_bad_joint_coefficients_are_named(field, value, what):
    exc = _error(_joint_doc({"type": "spherical", field: value}))
    assert exc.path.startswith(f"chains[0].joints[0].{field}") and what in exc.message, exc


@pytest.mark.parametrize("field", ["stiffness", "damping"])
def test_a_clamped_joint_takes_no_spring(field):
    exc = _error(_joint_doc({"type": "clamped", field: 1.0}))
    assert exc.path == f"chains[0].joints[0].{field}" and "clamped" in exc.message


def test_an_ideal_joint_is_written_as_before():
    """A file without the new fields is written byte for byte as the code before them wrote it:
    no density, stiffness, damping nor strut_order line (the text is the writer's layout)."""
    text = config.dumps(vibmodel.hexapod_platform())
    for word in ("density", "stiffness =", "damping", "strut_order"):
        assert word not in text
    assert config.dumps(config.loads(text)) == text


# -- flexure ----------------------------------------------------------------------------------
def _psd(seed: int) -> list[list[float]]:
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(6, 6))
    m = a @ a.T * 1e4
    return [[float(x) for x in row] for row in 0.5 * (m + m.T)]


@pytest.mark.parametrize("axes", [None, [[0.0, 0.0, 1.0]], [[0.0, 0.0, 1.0], [1.0, 1.0, 0.0]]])
@pytest.mark.parametrize("stiffness", ["diag", "matrix"])
def test_flexure_round_trips(axes, stiffness):
    k = [1e3, 2e3, 3e3, 1e6, 2e6, 3e6] if stiffness == "diag" else _psd(3)
    joint = {"type": "flexure", "stiffness": k, "damping": [1.0] * 6}
    if axes is not None:
        joint["axes"] = axes
    q = _round_trip(_joint_doc(joint))
    j = q.chains[0].joints[0]
    assert j.type == "flexure" and len(j.axes) == (0 if axes is None else len(axes))
    assert np.array_equal(np.asarray(j.stiffness), np.asarray(k))
    assert j.freedoms() == 6


def test_flexure_without_stiffness_is_refused():
    exc = _error(_joint_doc({"type": "flexure"}))
    assert exc.path == "chains[0].joints[0].stiffness" and "missing" in exc.message


@pytest.mark.parametrize(("value", "path", "what"), [
    (1e4, "stiffness", "6 numbers or a 6×6"),
    ([1.0] * 5, "stiffness", "6 numbers or a 6×6"),
    ([[1.0] * 6] * 5, "stiffness", "6×6"),
    ([[1.0] * 5] * 6, "stiffness", "6×6"),
    ([[1.0, 2.0, 0, 0, 0, 0], [2.1, 5.0, 0, 0, 0, 0]] + EYE6[2:], "stiffness", "symmetric"),
    ([[1.0, 2.0, 0, 0, 0, 0], [2.0, 1.0, 0, 0, 0, 0]] + EYE6[2:], "stiffness", "positive semi-definite"),
    ([[math.nan] * 6] * 6, "stiffness[0][0]", "finite"),
    ([[1e101 if i == k else 0.0 for k in range(6)] for i in range(6)], "stiffness", "at most"),
    ([[True] * 6] * 6, "stiffness[0][0]", "number"),
])
def test_bad_flexure_stiffness_is_named(value, path, what):
    exc = _error(_joint_doc({"type": "flexure", "stiffness": value}))
    assert exc.path == f"chains[0].joints[0].{path}" and what in exc.message, exc


def test_flexure_symmetry_tolerance_is_relative_1e_9():
    """An asymmetry below 1e-9 of the largest entry is rounding (kept as given); above, refused."""
    k = _psd(5)
    big = max(abs(x) for row in k for x in row)
    k[0][1] += 0.5e-9 * big
    assert config.from_dict(_joint_doc({"type": "flexure", "stiffness": k})).chains[0].joints[0].stiffness[0][1] == k[0][1]
    k[0][1] += 2e-9 * big
    assert "symmetric" in _error(_joint_doc({"type": "flexure", "stiffness": k})).message


@pytest.mark.parametrize(("axes", "what"), [([], "1 or 2 axes"), ([[0.0, 0.0, 1.0]] * 3, "1 or 2 axes"),
                                            ([[0.0, 0.0, 1.0], [0.0, 0.0, -2.0]], "not be parallel"),
                                            ([[0.0, 0.0, 0.0]], "non-zero")])
def test_bad_flexure_axes_are_named(axes, what):
    exc = _error(_joint_doc({"type": "flexure", "axes": axes, "stiffness": [1.0] * 6}))
    assert exc.path.startswith("chains[0].joints[0].axes") and what in exc.message, exc


def test_flexure_frame_axis_first():
    """Its released screws are its own frame's: x = the axis given (a revolute-like column first)."""
    q = config.from_dict(_joint_doc({"type": "flexure", "axes": [[0.0, 0.0, 2.0]], "stiffness": [1.0] * 6}))
    j: Joint = q.chains[0].joints[0]
    s = j.screws()
    assert np.allclose(s[:3, 0], [0.0, 0.0, 1.0]) and np.allclose(s[:3, 3:], 0.0)
    assert np.allclose(s[3:, 3], [0.0, 0.0, 1.0])        # delta_x along the axis too


# -- strut_order ------------------------------------------------------------------------------
@pytest.mark.parametrize("order", [2, 12, 64])
def test_strut_order_round_trips(order):
    doc = _doc()
    doc["strut_order"] = order
    q = _round_trip(doc)
    assert q.strut_order == order and f"\nstrut_order = {order}\n" in config.dumps(q)


@pytest.mark.parametrize("value", [1, 65, 0, -3, 12.0, True, "12", [12]])
def test_bad_strut_order_is_named(value):
    doc = _doc()
    doc["strut_order"] = value
    exc = _error(doc)
    assert exc.path == "strut_order" and "integer 2 … 64" in exc.message


def test_strut_order_in_a_text_file():
    text = config.dumps(vibmodel.hexapod_platform()).replace('reading = "custom"\n', 'reading = "custom"\nstrut_order = 8\n')
    assert config.loads(text).strut_order == 8
    with pytest.raises(InputError, match="strut_order"):
        config.loads(text.replace("strut_order = 8", "strut_order = 8.5"))
