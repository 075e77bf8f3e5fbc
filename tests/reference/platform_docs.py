"""Platform descriptions (``vibmodel/1`` dictionaries) given to the reference models and to vibmodel.

Plain data builders shared by the test modules: a general hexapod with a bent leg, a chain of mixed
joint types, random chains and random platforms with every joint and section kind. They use neither
vibmodel nor the reference models.
"""
from __future__ import annotations

import math

import numpy as np

JOINT_TYPES = ["spherical", "revolute", "prismatic", "cylindrical", "universal", "planar", "clamped"]


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def platform_doc(chains, body=None, materials=None):
    return {
        "schema": "vibmodel/1",
        "name": "test",
        "body": body or {"mass": 10.0, "inertia": [0.1, 0.12, 0.2]},
        "materials": materials or {"steel": {"E": 2.1e11, "G": 8.0e10},
                                   "alu": {"E": 7.0e10, "G": 2.6e10}},
        "chains": chains,
    }


def hexapod_doc():
    """6-leg platform: spherical at the platform, universal at the base (5 axial struts),
    plus one two-bar leg clamped at the middle and at the base."""
    rp, rb, h = 0.25, 0.4, 0.5
    chains = []
    for i in range(6):
        k = i // 2
        sgn = 1 if i % 2 == 0 else -1
        ap = math.radians(120 * k + sgn * 15)
        ab = math.radians(120 * k + sgn * 45)
        P = np.array([rp * math.cos(ap), rp * math.sin(ap), 0.02 * i])
        B = np.array([rb * math.cos(ab), rb * math.sin(ab), -h])
        if i < 5:
            leg = unit(B - P)
            a1 = unit(np.cross([0.0, 0.0, 1.0], leg))
            a2 = np.cross(leg, a1)
            sec = {"circle": 0.01 + 0.001 * i} if i < 4 else {"tube": [0.02, 0.016]}
            chains.append({
                "name": f"leg{i}",
                "joints": [{"type": "spherical", "at": P.tolist()},
                           {"type": "universal", "at": B.tolist(),
                            "axes": [a1.tolist(), a2.tolist()]}],
                "bars": [{"from": P.tolist(), "to": B.tolist(), "material": "steel",
                          "section": sec}],
            })
        else:
            M = 0.5 * (P + B) + np.array([0.03, -0.02, 0.0])
            chains.append({
                "name": "leg5-bent",
                "joints": [{"type": "spherical", "at": P.tolist()},
                           {"type": "clamped", "at": B.tolist()}],
                "bars": [{"from": P.tolist(), "to": M.tolist(), "material": "alu",
                          "section": {"tube": [0.03, 0.025]}},
                         {"from": M.tolist(), "to": B.tolist(), "material": "steel",
                          "section": {"rectangle": [0.02, 0.008], "y": [0.3, 1.0, 0.2]}}],
            })
    body = {"mass": 25.0, "inertia": [[0.5, 0.01, 0.0], [0.01, 0.55, 0.02], [0.0, 0.02, 0.9]],
            "centre": [0.01, -0.02, 0.05]}
    return platform_doc(chains, body)


def mixed_doc():
    """Revolute + cylindrical chain, a clamped cantilever, and a planar/universal chain."""
    a = unit([1.0, 1.0, 0.0])
    b = unit([-1.0, 1.0, 0.3])
    b = unit(b - (b @ a) * a)  # cylindrical axis orthogonal to the revolute axis
    P0 = [0.2, 0.0, 0.0]
    P1 = [0.35, 0.1, -0.3]
    P2 = [0.3, 0.25, -0.55]
    P3 = [0.2, 0.3, -0.8]
    ch1 = {
        "name": "rev-cyl",
        "joints": [{"type": "revolute", "at": P0, "axis": a.tolist()},
                   {"type": "cylindrical", "at": P1, "axis": b.tolist()}],
        "bars": [
            {"from": P0, "to": P1, "material": "steel",
             "section": {"rectangle": [0.015, 0.03], "y": [0.0, 0.0, 1.0]}},
            {"from": P1, "to": P2, "material": "steel", "section": {"circle": 0.012}},
            {"from": P2, "to": P3, "material": "alu",
             "section": {"A": 2e-4, "Ix": 3e-9, "Iy": 2e-9, "Iz": 4e-9}},
        ],
    }
    ch2 = {
        "name": "cantilever",
        "bars": [{"from": [-0.1, 0.2, 0.0], "to": [-0.15, 0.3, -0.6], "material": "steel",
                  "section": {"rectangle": [0.02, 0.01], "y": [1.0, 0.0, 0.0]}}],
    }
    n = unit([0.0, 0.0, 1.0])
    u1, u2 = [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]
    Q0, Q1, Q2 = [-0.1, -0.25, 0.0], [-0.2, -0.3, -0.4], [-0.25, -0.35, -0.7]
    ch3 = {
        "name": "universal-planar",
        "joints": [{"type": "universal", "at": Q0, "axes": [u1, u2]},
                   {"type": "planar", "at": Q2, "normal": n.tolist()}],
        "bars": [{"from": Q0, "to": Q1, "material": "steel", "section": {"circle": 0.02}},
                 {"from": Q1, "to": Q2, "material": "steel", "section": {"circle": 0.015}}],
    }
    body = {"mass": 5.0, "inertia": [0.05, 0.06, 0.08], "centre": [0.0, 0.05, -0.02]}
    return platform_doc([ch1, ch2, ch3], body)


def random_chain(rng):
    """A random 1-3-bar chain without internal zero-energy modes (OpenSees-solvable):
    spherical or universal or revolute at the platform, clamped in between, and a
    clamped / prismatic / cylindrical base; joint axes orthogonal (one frame)."""
    nb = int(rng.integers(1, 4))
    pts = [rng.uniform(-0.3, 0.3, 3) * [1, 1, 0.1]]
    for _ in range(nb):
        pts.append(pts[-1] + rng.uniform(-0.3, 0.3, 3) + [0, 0, -0.3])
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    top = rng.choice(["spherical", "universal", "revolute", "clamped"])
    base = rng.choice(["clamped", "prismatic", "cylindrical"])
    joints = []
    if top == "spherical":
        joints.append({"type": "spherical", "at": pts[0].tolist()})
    elif top == "universal":
        joints.append({"type": "universal", "at": pts[0].tolist(),
                       "axes": [q[:, 0].tolist(), q[:, 1].tolist()]})
    elif top == "revolute":
        joints.append({"type": "revolute", "at": pts[0].tolist(), "axis": q[:, 2].tolist()})
    if base != "clamped":
        joints.append({"type": base, "at": pts[-1].tolist(), "axis": q[:, 1].tolist()})
    secs = [{"circle": 0.01}, {"tube": [0.02, 0.015]},
            {"rectangle": [0.02, 0.01], "y": rng.normal(size=3).tolist()},
            {"A": 1e-4, "Ix": 2e-9, "Iy": 1e-9, "Iz": 3e-9}]
    bars = [{"from": pts[i].tolist(), "to": pts[i + 1].tolist(),
             "material": str(rng.choice(["steel", "alu"])),
             "section": secs[int(rng.integers(len(secs)))]} for i in range(nb)]
    return {"joints": joints, "bars": bars}


def random_unit(rng):
    v = rng.normal(size=3)
    return (v / np.linalg.norm(v)).tolist()


def random_joint(rng, at):
    t = str(rng.choice(JOINT_TYPES))
    j = {"type": t, "at": [float(x) for x in at]}
    if t == "spherical" and rng.random() < 0.5:
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        j["axes"] = [list(map(float, a)) for a in (q + 0.3 * rng.normal(size=(3, 3))).T]
    elif t in ("revolute", "prismatic", "cylindrical"):
        j["axis"] = random_unit(rng)
    elif t == "universal":
        j["axes"] = [random_unit(rng), random_unit(rng)]
    elif t == "planar":
        j["normal"] = random_unit(rng)
    return j


def random_section(rng, scale):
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
        s["y"] = random_unit(rng)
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
                 "section": random_section(rng, scale)} for b in range(nb)]
        joints = [random_joint(rng, pts[int(rng.integers(0, nb + 1))]) for _ in range(int(rng.integers(0, max_joints + 1)))]
        chains.append({"name": f"c{c}", "rigid": c < nrigid, "joints": joints, "bars": bars})
    m = float(rng.uniform(1, 20))
    p = rng.normal(size=(5, 3)) * scale * 0.2
    w = rng.uniform(0.1, 1, 5)
    w = w / w.sum() * m
    c = (w[:, None] * p).sum(0) / m
    J = sum(wi * ((q - c) @ (q - c) * np.eye(3) - np.outer(q - c, q - c)) for wi, q in zip(w, p, strict=True))
    return {"schema": "vibmodel/1", "name": "random", "body": {"mass": m, "inertia": J.tolist(), "centre": c.tolist()},
            "materials": {"m0": {"E": 2.1e11, "G": 8e10}, "m1": {"E": 7e10, "G": 2.6e10}}, "chains": chains}
