"""Platform files (TOML text) with bar mass, joint springs/dampers and every joint type, for the
real-struts tests (issue 25). Plain geometry: nothing here imports vibmodel, except the paper file
which is ``vibmodel.dumps(vibmodel.paper_platform(0.2))`` edited as a user would."""
from __future__ import annotations

import math
import re

import numpy as np

STEEL = {"E": 2.1e11, "G": 8.0e10, "density": 7850.0}
ALU = {"E": 7.0e10, "G": 2.6e10, "density": 2700.0}


def unit(v) -> list:
    v = np.asarray(v, float)
    return (v / np.linalg.norm(v)).tolist()


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v + '"'
    if isinstance(v, (int, float, np.floating, np.integer)):
        return repr(float(v))
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + " }"
    return "[" + ", ".join(_value(x) for x in v) + "]"


def toml_text(doc: dict) -> str:
    """A ``vibmodel/1`` document as TOML text (tables for body/materials, inline joints and bars)."""
    out = ['schema = "vibmodel/1"', f"name = {_value(doc.get('name', 'test'))}"]
    if "strut_order" in doc:
        out.append(f"strut_order = {int(doc['strut_order'])}")
    out += ["", "[body]"] + [f"{k} = {_value(v)}" for k, v in doc["body"].items()]
    for name, mat in doc["materials"].items():
        out += ["", f"[materials.{name}]"] + [f"{k} = {_value(v)}" for k, v in mat.items()]
    for c in doc["chains"]:
        out += ["", "[[chains]]", f"name = {_value(c['name'])}", f"rigid = {_value(c.get('rigid', False))}"]
        out.append("joints = [\n" + "".join(f"  {_value(j)},\n" for j in c.get("joints", [])) + "]")
        out.append("bars = [\n" + "".join(f"  {_value(b)},\n" for b in c["bars"]) + "]")
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------- the paper, edited
def paper_text(dumped: str, rigid_first: bool = False) -> str:
    """The paper's platform (``dumps`` of ``paper_platform(0.2)``) with steel struts (7850 kg/m³),
    spherical joints with springs (one number; chain 3 one per axis), prismatic actuators with a
    spring and a damper, and an explicit clamped joint at chain 2's base. ``rigid_first``: chain 1
    rigid, every freedom of its joints sprung."""
    t = dumped.replace("G = 80000000000.0\n", "G = 80000000000.0\ndensity = 7850.0\n")
    t = t.replace('name = "A1" }', 'name = "A1", stiffness = 40.0 }')
    t = t.replace('name = "A2" }', 'name = "A2", stiffness = 25.0, damping = 0.02 }')
    t = t.replace('name = "A3" }', 'name = "A3", stiffness = [10.0, 20.0, 30.0] }')
    for i, k in ((1, 3.0e5), (2, 4.0e5), (3, 5.0e5)):
        t = t.replace(f'name = "B{i}" }}', f'name = "B{i}", stiffness = {k!r}, damping = 40.0 }}')
    # chain 2's base end C2, clamped explicitly (the default): the joint list gains a clamped joint
    c2 = re.search(r'\[\[chains\]\]\nname = "A2B2C2".*?bars = \[\n  \{ from = .*?\},\n  \{ from = .*?to = (\[.*?\])',
                   t, re.S)
    assert c2 is not None
    t = t.replace('name = "B2", stiffness = 400000.0, damping = 40.0 },\n',
                  'name = "B2", stiffness = 400000.0, damping = 40.0 },\n'
                  f'  {{ type = "clamped", at = {c2.group(1)}, name = "C2" }},\n')
    if rigid_first:
        t = t.replace('name = "A1B1C1"\nrigid = false', 'name = "A1B1C1"\nrigid = true')
    return t


# ----------------------------------------------------------------------------- hexapods
def _hexapod_points(rp=0.15, rb=0.25, h=0.3):
    pts = []
    for i in range(6):
        k, sgn = i // 2, (1 if i % 2 == 0 else -1)
        ap, ab = math.radians(120 * k + sgn * 15), math.radians(120 * k + sgn * 45)
        P = np.array([rp * math.cos(ap), rp * math.sin(ap), 0.0])
        B = np.array([rb * math.cos(ab), rb * math.sin(ab), -h])
        pts.append((P, B))
    return pts


def _leg_bars(P, B, upper, lower):
    M = 0.5 * (P + B)
    return M, [{"from": P.tolist(), "to": M.tolist(), "material": "steel", "section": upper},
               {"from": M.tolist(), "to": B.tolist(), "material": "steel", "section": lower}]


def ups_flexure_hexapod() -> str:
    """6-6 hexapod: flexure at the platform and at the base (axis along the leg, stiffness 236 N·m/rad
    torsion, 33 N·m/rad bending, 1.2e8 N/m axial, 2e7 N/m shear), a prismatic actuator with k_a and a
    damper at mid-leg, steel struts (rod above, tube below)."""
    chains = []
    flex = [236.0, 33.0, 33.0, 1.2e8, 2.0e7, 2.0e7]
    for i, (P, B) in enumerate(_hexapod_points()):
        M, bars = _leg_bars(P, B, {"circle": 0.012}, {"tube": [0.025, 0.019]})
        a = unit(B - P)
        chains.append({"name": f"leg{i + 1}", "bars": bars, "joints": [
            {"type": "flexure", "at": P.tolist(), "axes": [a], "stiffness": flex, "damping": [0.01] * 6},
            {"type": "prismatic", "at": M.tolist(), "axis": a, "stiffness": 2.0e7, "damping": 150.0},
            {"type": "flexure", "at": B.tolist(), "axes": [a, [0.0, 0.0, 1.0]], "stiffness": flex}]})
    return toml_text({"name": "UPS flexure hexapod", "body": {"mass": 8.0, "inertia": [0.08, 0.08, 0.12]},
                      "materials": {"steel": STEEL}, "chains": chains})


def sps_hexapod() -> str:
    """6-6 hexapod with ideal spherical joints at both ends and a sprung prismatic actuator: each leg
    can spin about its own axis, straining nothing but moving its torsional inertia ρ(Iy+Iz)."""
    chains = []
    for i, (P, B) in enumerate(_hexapod_points(0.12, 0.22, 0.28)):
        M, bars = _leg_bars(P, B, {"circle": 0.014}, {"tube": [0.028, 0.02]})
        chains.append({"name": f"leg{i + 1}", "bars": bars, "joints": [
            {"type": "spherical", "at": P.tolist()},
            {"type": "prismatic", "at": M.tolist(), "axis": unit(B - P), "stiffness": 1.5e7, "damping": 80.0},
            {"type": "spherical", "at": B.tolist()}]})
    return toml_text({"name": "SPS hexapod", "body": {"mass": 6.0, "inertia": [0.05, 0.05, 0.08]},
                      "materials": {"steel": STEEL}, "chains": chains})


# ----------------------------------------------------------------------------- three chains
def _rz(phi, v):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.asarray(v, float)


def mixed_joints() -> str:
    """Three bent aluminium chains: revolute + cylindrical (+ explicit clamped base), universal +
    planar, spherical + revolute; springs on most freedoms, dampers on some; an off-axis section."""
    P0, M0, B0 = np.array([0.12, 0.0, 0.0]), np.array([0.2, 0.03, -0.15]), np.array([0.26, 0.0, -0.32])
    geo = [(_rz(phi, P0), _rz(phi, M0), _rz(phi, B0)) for phi in (0.0, 2 * math.pi / 3, -2 * math.pi / 3)]
    (P1, M1, B1), (P2, M2, B2), (P3, M3, B3) = geo
    rect = {"rectangle": [0.014, 0.009], "y": [0.0, 0.0, 1.0]}
    bars = lambda P, M, B, s1, s2: [{"from": P.tolist(), "to": M.tolist(), "material": "alu", "section": s1},  # noqa: E731
                                    {"from": M.tolist(), "to": B.tolist(), "material": "alu", "section": s2}]
    chains = [
        {"name": "RC", "bars": bars(P1, M1, B1, {"circle": 0.012}, rect), "joints": [
            {"type": "revolute", "at": P1.tolist(), "axis": _rz(0.0, [0, 1, 0]).tolist(), "stiffness": 60.0},
            {"type": "cylindrical", "at": M1.tolist(), "axis": unit(B1 - M1), "stiffness": [15.0, 4.0e6],
             "damping": [0.05, 200.0]},
            {"type": "clamped", "at": B1.tolist()}]},
        {"name": "UP", "bars": bars(P2, M2, B2, {"tube": [0.016, 0.01]}, {"circle": 0.013}), "joints": [
            {"type": "universal", "at": P2.tolist(), "axes": [unit(_rz(2.1, [0, 1, 0.2])), unit(_rz(2.1, [1, 0, 0.1]))],
             "stiffness": [8.0, 12.0]},
            {"type": "planar", "at": M2.tolist(), "normal": unit([0.3, -0.4, 1.0]), "stiffness": [5.0, 3.0e5, 2.0e5],
             "damping": [0.0, 30.0, 0.0]}]},
        {"name": "SR", "bars": bars(P3, M3, B3, {"circle": 0.011}, {"circle": 0.012}), "joints": [
            {"type": "spherical", "at": P3.tolist(), "axes": [unit([1, 0.2, 0]), unit([0, 1, 0.3]), unit([0.1, 0, 1])],
             "stiffness": [20.0, 30.0, 50.0]},
            {"type": "revolute", "at": M3.tolist(), "axis": unit(np.cross(M3 - P3, [0, 0, 1])), "stiffness": 40.0}]},
    ]
    return toml_text({"name": "mixed joints", "body": {"mass": 4.0, "inertia": [0.02, 0.025, 0.035]},
                      "materials": {"alu": ALU}, "chains": chains})


def off_centre() -> str:
    """Five chains (spherical–universal tripod legs of steel, a welded aluminium bar, a rigid bar on a
    six-way sprung flexure) under a body whose centre of mass is off O, with a full inertia tensor."""
    chains = []
    for i, phi in enumerate((0.3, 2.3, 4.4)):
        P, M, B = _rz(phi, [0.14, 0.0, 0.02]), _rz(phi, [0.18, 0.05, -0.14]), _rz(phi, [0.24, 0.02, -0.3])
        leg = unit(B - M)
        a1 = unit(np.cross(leg, [0.0, 0.0, 1.0]))
        chains.append({"name": f"T{i + 1}", "joints": [
            {"type": "spherical", "at": P.tolist(), "stiffness": 5.0 + i},
            {"type": "universal", "at": B.tolist(), "axes": [a1, unit(np.cross(leg, a1))]}],
            "bars": [{"from": P.tolist(), "to": M.tolist(), "material": "steel", "section": {"circle": 0.01}},
                     {"from": M.tolist(), "to": B.tolist(), "material": "steel", "section": {"tube": [0.018, 0.012]}}]})
    chains.append({"name": "W", "bars": [{"from": [0.0, 0.02, 0.0], "to": [0.02, 0.0, -0.3], "material": "alu",
                                          "section": {"rectangle": [0.012, 0.006], "y": [1.0, 1.0, 0.0]}}]})
    # a rigid chain on a flexure sprung in all six directions: an elastic chain like any other
    chains.append({"name": "RF", "rigid": True, "bars": [{"from": [-0.02, -0.05, 0.0], "to": [-0.05, -0.08, -0.3]}],
                   "joints": [{"type": "flexure", "at": [-0.05, -0.08, -0.3], "axes": [unit([-0.03, -0.03, -0.3])],
                               "stiffness": [50.0, 80.0, 80.0, 3.0e6, 2.0e5, 3.0e5]}]})
    body = {"mass": 5.0, "inertia": [[0.05, 0.004, -0.002], [0.004, 0.06, 0.003], [-0.002, 0.003, 0.08]],
            "centre": [0.03, -0.02, 0.05]}
    return toml_text({"name": "off-centre", "body": body, "materials": {"steel": STEEL, "alu": ALU},
                      "chains": chains})
