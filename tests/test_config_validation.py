"""The one validator of ``vibmodel.config`` on hostile documents and at its thresholds.

Documents: the paper, the hexapod and random platforms with every joint and section kind
(tests/reference/platform_docs.py), each mutated 1-4 times by a seeded generator: types (ints for
floats, bools, strings, None, lists, tables), NaN and infinities, zero, negative, huge and tiny values,
values at the validator's thresholds (connection tolerance, axis independence, direction length, mass
range, the triangle inequality, Poisson's ratio), missing and extra keys, duplicate and non-identifier
names, non-connecting bars, bad joint types and axes, sections of every kind with and without ``y``.
Each must give a platform or an :class:`~vibmodel.errors.InputError` naming a field, never another
exception; the threshold cases are decided against the rule written out in each test.
"""
from __future__ import annotations

import copy
import math
import random

import numpy as np
import pytest
from fuzz_platform import doc_get, doc_paths
from reference.platform_docs import hexapod_doc, mixed_doc, random_doc

import vibmodel
from vibmodel import config
from vibmodel.errors import InputError
from vibmodel.mechanics import joints
from vibmodel.mechanics.chains import signal_name

N_DOCUMENTS = 3000


def _bases() -> list[dict]:
    rng = np.random.default_rng(14)
    docs = [config.to_dict(vibmodel.paper_platform(0.2, (0.03, 0.01, 0.02))),
            config.to_dict(vibmodel.paper_platform(0.2, (0.01, 0.01, 0.01), rigid_chain=1)),
            config.to_dict(vibmodel.paper_platform(0.5, (0.01, 0.02, 0.01), reading="published")),
            config.to_dict(vibmodel.hexapod_platform()), hexapod_doc(), mixed_doc()]
    docs += [random_doc(rng, scale=s, nrigid=int(rng.integers(0, 2))) for s in (1.0, 1e-3, 1e3, 0.3, 3.0, 1.0)]
    for d in docs:                       # every path must be exercised by the unmutated bases too
        config.from_dict(d)
    return docs


BASES = _bases()

# -- mutations --------------------------------------------------------------------------------
FLOATS = (0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, 5e-324, 1e-100, 1e-101, 1e100, 1.0000001e100, 1e154, 1e200, 1e308,
          -1e308, 1.7976931348623157e308, 2.2250738585072014e-308, 1e-12, 1e-9, 1e9, 0.49999999999999994,
          -0.9999999999999999, math.nan, -math.nan, math.inf, -math.inf)
OTHERS = (None, True, False, 0, 1, -1, 2, 3, 2**63, -(2**63), 10**400, "", " ", "x" * 201, "x" * 200, "steel", "a b",
          "é", "1a", "_1a", "a_b", "j0", "spherical", "revolute", "prismatic", "cylindrical", "universal", "planar",
          "clamped", "hinge", [], [1.0], [1.0, 2.0], [1.0, 2.0, 3.0], [1, 2, 3], [0.0, 0.0, 0.0], [1.0, 2.0, math.nan],
          [1.0, math.inf, -math.inf], [True, 1.0, 1.0], [1e308, 1e308, 1e308], [1e-300, 0.0, 0.0], [1e-101, 0.0, 0.0],
          [1e101, 0.0, 0.0], [1.0, 2.0, 3.0, 4.0], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
          [[1.0, 0.0, 0.0], [1.0, 1e-10, 0.0]], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]],
          [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], {}, {"x": 1.0}, {"circle": 0.01})
SECTION_KINDS = ("circle", "tube", "rectangle", "explicit")


def _size(r: random.Random) -> object:
    """A section size: mostly plausible, sometimes hostile."""
    k = r.random()
    if k < 0.6:
        return r.choice((0.01, 0.02, 0.005, 0.03)) * 10.0 ** r.choice((0, 0, 0, -3, 3, -60, 60, -100, 100))
    return r.choice(FLOATS + (0, 1, True, None, "0.01"))


def _section(r: random.Random, axis: tuple | None) -> dict:
    kind = r.choice(SECTION_KINDS)
    if kind == "circle":
        s: dict = {"circle": _size(r)}
    elif kind == "tube":
        d = _size(r)
        s = {"tube": [d, (d * r.choice((0.0, 0.5, 0.99, 1.0, 1.5)) if isinstance(d, float) else _size(r))]}
    elif kind == "rectangle":
        s = {"rectangle": [_size(r), _size(r)]}
    else:
        d = r.choice((0.01, 0.02)) * 10.0 ** r.choice((0, 0, 0, -3, 3, -60, 60))
        s = {"A": d * d, "Ix": d**4 / 5, "Iy": d**4 / 7, "Iz": d**4 / 9}
        if r.random() < 0.3:
            s[r.choice(list(s))] = r.choice(FLOATS + (0, 1, None))
        if r.random() < 0.1:
            del s[r.choice(list(s))]
    if r.random() < 0.3:
        if axis is not None and r.random() < 0.4:      # parallel (or nearly) to the bar axis
            s["y"] = [a * r.choice((1.0, -2.0, 1e-50)) + r.choice((0.0, 1e-13, 1e-11)) for a in axis]
        else:
            s["y"] = r.choice(([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.3, 1.0, 0.2], [0, 0, 1], [0.0, 0.0, 0.0]))
    if r.random() < 0.05:
        s[r.choice(("circle", "extra", "A", "y"))] = r.choice(FLOATS + OTHERS)
    return s


def _chains(doc: dict) -> list[dict]:
    c = doc.get("chains")
    return [x for x in c if isinstance(x, dict)] if isinstance(c, list) else []


def _bars(doc: dict) -> list[tuple[dict, int, dict]]:
    out = []
    for c in _chains(doc):
        b = c.get("bars")
        if isinstance(b, list):
            out += [(c, i, x) for i, x in enumerate(b) if isinstance(x, dict)]
    return out


def _joints(doc: dict) -> list[dict]:
    out = []
    for c in _chains(doc):
        j = c.get("joints")
        if isinstance(j, list):
            out += [x for x in j if isinstance(x, dict)]
    return out


def _mutate_any(doc: dict, r: random.Random) -> None:
    """Any field: a hostile value, a scaled or perturbed number, an int for a float, deleted, or an extra key."""
    path = r.choice([p for p in doc_paths(doc) if p])
    parent, key = doc_get(doc, path[:-1]), path[-1]
    value = parent[key]  # type: ignore[index]
    op = r.randrange(7)
    if op == 0:
        parent[key] = copy.deepcopy(r.choice(FLOATS + OTHERS))  # type: ignore[index]
    elif op == 1 and isinstance(value, float):
        k = r.randint(-330, 330)
        parent[key] = (value or 1.0) * 10.0 ** (k // 2) * 10.0 ** (k - k // 2)  # type: ignore[index]
    elif op == 2 and isinstance(value, float) and math.isfinite(value):
        parent[key] = r.choice((int(value), round(value), int(value * 1000), -value, value + 1e-3,  # type: ignore[index]
                                value * (1 + 1e-15), value * 0.0, 1e-320))
    elif op == 3:
        if isinstance(parent, dict):
            del parent[key]
        else:
            parent.pop(key)  # type: ignore[union-attr]
    elif op == 4 and isinstance(value, dict):
        value[r.choice(("extra", "mass", "axis", "axes", "normal", "y", "rigid", "name", "G", "nu", "x" * 120))] = \
            copy.deepcopy(r.choice(FLOATS + OTHERS))
    elif op == 5 and isinstance(value, list) and value:
        value.append(copy.deepcopy(r.choice(value)))
    else:
        parent[key] = copy.deepcopy(r.choice(OTHERS))  # type: ignore[index]


def _mutate_bar(doc: dict, r: random.Random) -> None:
    """A bar: broken connection (around the tolerance), zero length, another section, material, stiffness length."""
    bars = _bars(doc)
    if not bars:
        return
    chain, i, bar = r.choice(bars)
    op = r.randrange(7)
    if op == 6:         # a hostile coordinate; with a stiffness length the compliance stays finite
        end = bar.get(r.choice(("from", "to")))
        if isinstance(end, list) and end:
            end[r.randrange(len(end))] = r.choice(FLOATS + (0, 1, True))
        if r.random() < 0.5:
            bar["stiffness_length"] = 0.3
    elif op == 0 and isinstance(bar.get("from"), list) and bar["from"]:
        k = r.randrange(len(bar["from"]))
        v = bar["from"][k]
        if isinstance(v, float):
            bar["from"][k] = v + r.choice((1e-12, 1e-10, 5e-10, 1e-9, 2e-9, 1e-6, -1e-3)) * r.choice((1.0, 0.3, 0.7))
    elif op == 1 and "from" in bar:
        bar["to"] = copy.deepcopy(bar["from"])
        if r.random() < 0.5 and isinstance(bar["to"], list) and bar["to"] and isinstance(bar["to"][0], float):
            bar["to"][0] += r.choice((1e-13, 1e-11, 1e-300))
    elif op == 2:
        s, e = bar.get("from"), bar.get("to")
        axis = tuple(b - a for a, b in zip(s, e, strict=True)) if (
            isinstance(s, list) and isinstance(e, list) and len(s) == len(e) == 3
            and all(isinstance(x, float) for x in s + e)) else None
        bar["section"] = _section(r, axis)
    elif op == 3:
        bar["material"] = r.choice(("steel", "alu", "m0", "m1", "nothere", 1, None, ""))
    elif op == 4:
        bar["stiffness_length"] = r.choice((0.2, 0.35, 1e-300, 1e300, 0.0, -0.2, 1, math.nan, math.inf, None, True))
    else:
        bars_d = chain["bars"]
        if r.random() < 0.5 and len(bars_d) > 1:
            bars_d.reverse()                        # connects nowhere (or backwards)
        else:
            bars_d.insert(i, copy.deepcopy(bar))   # a repeated bar: 'from' does not match the previous 'to'


def _mutate_joint(doc: dict, r: random.Random) -> None:
    """A joint: its type, its axes (dependent, tiny, huge, around the thresholds), its name."""
    js = _joints(doc)
    if not js:
        return
    j = r.choice(js)
    op = r.randrange(5)
    if op == 0:
        j["type"] = r.choice(list(joints.JOINT_TYPES) + ["hinge", 1, None])
    elif op == 1:
        a = [r.gauss(0, 1) for _ in range(3)]
        eps = r.choice((0.0, 1e-10, 1e-9, 2e-9, 1e-6, 0.5))
        b = [a[0] + eps, a[1], a[2] * (1 + eps)]
        c = [a[0] + b[0], a[1] + b[1] + eps, a[2] + b[2]]
        if j.get("type") == "spherical":
            j["axes"] = [a, b, c] if r.random() < 0.6 else [a, b]
        elif j.get("type") == "universal":
            j["axes"] = [a, b] if r.random() < 0.8 else [a, b, c]
        else:
            j[r.choice(("axis", "normal", "axes"))] = [x * r.choice((1.0, 1e-101, 1e-99, 1e99, 1e101, 0.0)) for x in a]
    elif op == 2:
        j["name"] = r.choice(("P1", "B1", "j0", "j1", "a b", "é", "1a", "", " ", "x" * 201, None, 3, "theta"))
    elif op == 3:
        j["at"] = r.choice(([0.0, 0.0, 0.0], [1, 2, 3], [math.nan, 0.0, 0.0], [1e308, 1e308, 0.0], [0.1, 0.2], None))
    else:
        others = [x for x in js if x is not j and "name" in x]
        if others:
            j["name"] = r.choice(others)["name"]     # duplicate coordinate labels
        else:
            j.pop("name", None)


def _mutate_chain(doc: dict, r: random.Random) -> None:
    """A chain: rigid flag, a name that repeats another (or its signal name), missing or empty lists."""
    cs = _chains(doc)
    if not cs:
        return
    c = r.choice(cs)
    op = r.randrange(5)
    if op == 0:
        c["rigid"] = r.choice((True, False, not c.get("rigid", False), 1, 0, None))
    elif op == 1 and len(cs) > 1:        # two names of one signal name (or one name twice)
        a, b = r.sample(cs, 2)
        a["name"], b["name"] = r.choice((("a b", "a_b"), ("é", "_"), ("1a", "_1a"), ("a-b", "a_b"), ("leg", "leg"),
                                         ("x", "x "), ("A1", "A1")))
    elif op == 1:
        other = r.choice(cs)
        n = other.get("name")
        c["name"] = r.choice((n, f"{n}" if not isinstance(n, str) else n.replace("_", " ") + " ", "a b", "a_b", "é",
                              "1a", "_1a", "chain1", "chain2"))
    elif op == 2:
        c.pop(r.choice(("name", "bars", "joints", "rigid")), None)
    elif op == 3:
        c[r.choice(("bars", "joints"))] = r.choice(([], {}, None, [{}], "x"))
    else:
        c["joints"] = [copy.deepcopy(j) for j in c.get("joints", [])] * 2 if isinstance(c.get("joints"), list) else []


def _mutate_body_materials(doc: dict, r: random.Random) -> None:
    """Mass range, inertia (principal, full, triangle inequality at the boundary), centre, E/G/nu."""
    body = doc.get("body")
    if r.random() < 0.6 and isinstance(body, dict):
        op = r.randrange(4)
        if op == 0:
            body["mass"] = r.choice((1e-100, 1e100, 9.9e-101, 1.01e100, 10, 0.0, -1.0, math.nan, 20.0))
        elif op == 1:
            body["inertia"] = r.choice(([1.0, 1.0, 2.0], [1.0, 1.0, 2.1], [2.00000000001, 1.0, 1.0], [1.0, 1e-13, 1.0], [1.0, 1.0, 2.000000000002], [1.0, 1.0, 2.0000000000001],
                                        [0.0, 1.0, 1.0], [1e100, 1e100, 1e100], [1.1e100, 1e100, 1e100], [1, 1, 1],
                                        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.5]],
                                        [[1.0, 0.1, 0.0], [0.1, 1.0, 0.0], [0.0, 0.0, 1.5]],
                                        [[1.0, 0.1, 0.0], [0.2, 1.0, 0.0], [0.0, 0.0, 1.5]], [0.3, 0.4, 0.5]))
        elif op == 2:
            body["centre"] = r.choice(([0.0, 0.0, 0.0], [1e154, 0.0, 0.0], [1e160, 1e160, 0.0], [0.01, -0.02, 0.03],
                                       [1, 0, 0], [-0.0, -0.0, -0.0], [1e200, 0.0, 0.0]))
        else:
            body.pop(r.choice(("mass", "inertia", "centre")), None)
        return
    mats = doc.get("materials")
    if isinstance(mats, dict) and mats:
        m = mats[r.choice(list(mats))]
        if isinstance(m, dict):
            op = r.randrange(3)
            if op == 0:
                m.pop("G", None)
                m["nu"] = r.choice((0.3, -1.0, -0.9999999999999999, 0.5, 0.49999999999999994, 0, math.nan))
            elif op == 1:
                m[r.choice(("E", "G"))] = r.choice((2.1e11, 1e-300, 1e308, 0.0, -1.0, 210000000000, math.inf))
            else:
                m["nu"] = 0.3                         # both G and nu
    if r.random() < 0.3:
        doc.setdefault("materials", {})[r.choice(("x" * 201, "alu", "m2"))] = {"E": 7e10, "G": 2.6e10}


MUTATORS = (_mutate_any, _mutate_bar, _mutate_bar, _mutate_joint, _mutate_chain, _mutate_body_materials)


def mutated(r: random.Random) -> dict:
    doc = copy.deepcopy(r.choice(BASES))
    for _ in range(r.choice((1, 1, 1, 2, 3, 4))):
        r.choice(MUTATORS)(doc, r)
    return doc


# -- outcomes ---------------------------------------------------------------------------------
def outcome(doc: dict) -> str:
    """``"ok"`` or ``"error"``: what ``from_dict`` decides; any exception but a field-named
    :class:`InputError` fails the test."""
    try:
        config.from_dict(doc)
    except InputError as exc:
        assert exc.path or exc.message.startswith("a platform file"), exc
        return "error"
    return "ok"


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")    # numpy norms of huge axes
def test_mutated_documents_give_a_platform_or_a_field_error():
    r = random.Random(20261218)
    seen = {"ok": 0, "error": 0}
    for _ in range(N_DOCUMENTS):
        seen[outcome(mutated(r))] += 1
    # the generator must exercise both outcomes substantially, or the run proves little
    assert seen["ok"] > N_DOCUMENTS // 10 and seen["error"] > N_DOCUMENTS // 10, seen


def test_the_bases_load_and_round_trip():
    for doc in BASES:
        p = config.from_dict(doc)
        assert config.loads(config.dumps(p)) == p


def test_a_signed_zero_survives_a_load_and_a_save():
    """-0.0 written in the file is kept (== alone would equate it with 0.0)."""
    base = config.dumps(vibmodel.paper_platform(0.2))
    doc = config.to_dict(config.loads(base))
    x, y, z = doc["chains"][0]["bars"][0]["from"]
    doc["chains"][0]["joints"][0]["at"] = [x, -0.0 if y == 0 else y, -0.0 if z == 0 else z]
    q = config.from_dict(doc)
    j = q.chains[0].joints[0]
    assert [math.copysign(1.0, v) for v in j.at] == [math.copysign(1.0, v) for v in doc["chains"][0]["joints"][0]["at"]]
    flipped = (y == 0) + (z == 0)
    assert flipped and config.dumps(q).count("-0.0") == base.count("-0.0") + flipped


# -- thresholds, document by document ---------------------------------------------------
def _hexapod_with(chain: dict) -> dict:
    """The hexapod's document with its first chain replaced by ``chain``."""
    doc = config.to_dict(vibmodel.hexapod_platform())
    doc["chains"][0] = chain
    return doc


def _bar(start: list, end: list, **extra: object) -> dict:
    return {"from": start, "to": end, "material": "steel", "section": {"circle": 0.02}, **extra}


@pytest.mark.parametrize("length", [5e-324, 1e-313, 9.9e-313, 1e-312, 1.1e-312, 1e-305, 1e-300, 1.1e-300, 1e-290])
def test_tiny_bars_are_decided_by_the_rule(length):
    """A bar of subnormal or tiny length from O: the zero-length test ``L <= 1e-12 max(scale, 1e-300)``
    refuses it up to 1e-312 m, whatever the stiffness length."""
    doc = _hexapod_with({"name": "leg1", "bars": [_bar([0.0, 0.0, 0.0], [length, 0.0, 0.0], stiffness_length=0.3)]})
    assert outcome(doc) == ("error" if length <= 1e-12 * 1e-300 else "ok")


@pytest.mark.parametrize("through_origin", [False, True])
@pytest.mark.parametrize("gap", [0.0, 0.5, 0.99, 1.01, 1.5, 2.0, 3.0])
def test_bars_joined_within_the_tolerance(gap, through_origin):
    """A second bar starting ``gap`` connection tolerances (CONNECT_RTOL times the largest of its end
    points' norms and its length) away from the first bar's end: joined below 1, refused above."""
    mid, end = ([0.5, 0.0, 0.0], [-1.5, 0.0, 0.0]) if through_origin else ([0.3, 0.2, -0.3], [0.5, 0.1, -0.6])
    scale = max(math.hypot(*mid), math.hypot(*end), math.dist(mid, end))
    start = [mid[0], mid[1], mid[2] + gap * config.CONNECT_RTOL * scale]
    doc = _hexapod_with({"name": "leg1", "bars": [_bar([0.2, 0.2, 0.0], mid), _bar(start, end)]})
    assert outcome(doc) == ("ok" if gap < 1.0 else "error")


@pytest.mark.parametrize("inner", [(0.0, -0.0), (-0.0, 0.0), (0.0, 0.0), (-0.0, -0.0), (0.03, 0.03)])
def test_tube_inner_zeros_keep_their_sign(inner):
    """Two bars of tubes whose inner diameters are equal floats: the same section object only when
    the numbers are the same bits (a zero's sign stays in the section's ``shape``)."""
    doc = config.to_dict(vibmodel.hexapod_platform())
    for chain, d_in in zip(doc["chains"][:2], inner, strict=True):
        chain["bars"][1]["section"] = {"tube": [0.04, d_in]}
    assert outcome(doc) == "ok"
    p = config.from_dict(doc)
    first, second = (p.chains[k].bars[1].section for k in (0, 1))
    assert [math.copysign(1.0, s.shape[2]) for s in (first, second)] == [math.copysign(1.0, v) for v in inner]


@pytest.mark.parametrize("moments", [(0.45, 0.45, 0.0), (0.0, 0.45, 0.45), (0.45, 0.0, 0.45), (0.45, 0.45, -0.0),
                                     (0.45, -1e-300, 0.45), (1.0, 1.0, 2.0), (2.0, 1.0, 1.0), (1.0, 2.0, 1.0),
                                     (1.0, 1.0, 2.000000001), (2.000000001, 1.0, 1.0), (1.0, 2.000000001, 1.0),
                                     (3.0, 3.0, 3.0), (1e100, 1e100, 1e100), (1.0000001e100, 1e100, 1e100)])
def test_principal_moments_are_decided_by_the_rule(moments):
    """Principal moments in every order: positive (a zero or negative one in any place refused, even
    where the triangle inequality alone holds), the triangle inequality at its bound, the range's end."""
    doc = config.to_dict(vibmodel.hexapod_platform())
    doc["body"]["inertia"] = list(moments)
    ok = min(moments) > 0 and max(moments) <= 1e100 and 2 * max(moments) <= sum(moments) + 1e-12 * max(moments)
    assert outcome(doc) == ("ok" if ok else "error")


@pytest.mark.parametrize(("end", "start"), [([0.35, 0.0, -0.3], [0.35, -0.0, -0.3]), ([0.35, -0.0, -0.3], [0.35, 0.0, -0.3]),
                                            ([0.35, -0.0, -0.3], [0.35, -0.0, -0.3]), ([0.0, 0.0, -0.3], [0.0, 0.0, -0.3])])
def test_joined_bars_keep_signed_zeros(end, start):
    """A bar's start equal to the previous bar's end but for a zero's sign joins it, and keeps the file's sign."""
    doc = config.to_dict(vibmodel.hexapod_platform())
    b0, b1 = doc["chains"][0]["bars"]
    b0["to"], b1["from"] = end, start
    assert outcome(doc) == "ok"
    bar0, bar1 = config.from_dict(doc).chains[0].bars
    assert bar1.start == bar0.end
    assert [math.copysign(1.0, v) for v in bar1.start] == [math.copysign(1.0, v) for v in start]


@pytest.mark.parametrize("names", [("P1", "B1"), ("é", "è"), ("é", "B1"), ("P-1", "P_1"), ("P 1", "P1"), (None, "j0"),
                                   ("j1", None), (None, None), ("_", "__"), ("1", "2"), ("P1", "P1")])
@pytest.mark.parametrize("chain", ["leg7", "leg 7", "7leg"])
def test_coordinate_labels_are_decided_by_the_rule(names, chain):
    """Joint names that give the same coordinate names once made signal names (non-ASCII letters,
    other characters, an unnamed joint's ``j<i>``) are refused, the others kept, whatever the chain's
    name (one that is not an identifier too)."""
    doc = config.to_dict(vibmodel.hexapod_platform())
    doc["chains"][1]["name"] = chain
    for joint, name in zip(doc["chains"][1]["joints"], names, strict=True):
        joint.pop("name")
        joint.pop("axes", None)
        joint["type"] = "spherical"             # the same components: only the joint names tell them apart
        if name is not None:
            joint["name"] = name
    labels = [signal_name(f"{chain}_{name or f'j{k}'}_{c}") for k, name in enumerate(names) for c in "xyz"]
    assert outcome(doc) == ("ok" if len(set(labels)) == len(labels) else "error")


# -- sections whose sizes leave the doubles ----------------------------------------------------
@pytest.mark.parametrize("section", [{"rectangle": [1e-200, 1e-200]}, {"rectangle": [1e-200, 1.0]},
                                     {"rectangle": [1e-170, 1e170]}, {"rectangle": [1e200, 1e200]},
                                     {"circle": 1e-200}, {"circle": 1e100}, {"tube": [1e-100, 0.0]},
                                     {"tube": [1e200, 1e199]}])
@pytest.mark.parametrize("rigid", [False, True])
def test_a_section_that_under_or_overflows_is_named(section, rigid):
    """Its area or moments (b·h, b·h³/12, π d⁴/64, the rectangle's torsion ratio c/a …) round to 0 or
    overflow: an error naming the section, rigid chain or not (issue 20's leak: ZeroDivisionError)."""
    doc = config.to_dict(vibmodel.paper_platform(0.2))
    doc["chains"][0]["rigid"] = rigid
    doc["chains"][0]["bars"][0]["section"] = section
    with pytest.raises(InputError) as info:
        config.from_dict(doc)
    assert info.value.path == "chains[0].bars[0].section", info.value
    assert "overflow" in info.value.message


def test_the_cli_names_the_1e_200_rectangle(tmp_path, capsys):
    from vibmodel.cli import main
    path = tmp_path / "tiny.toml"
    path.write_text(config.dumps(vibmodel.paper_platform(0.2)).replace(
        "section = { circle = 0.01 }", "section = { rectangle = [1e-200, 1e-200] }", 1))
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "tiny.toml: chains[0].bars[0].section:" in err and "numerically" not in err, err
