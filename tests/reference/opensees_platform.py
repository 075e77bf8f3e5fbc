"""Platform stiffness with OpenSeesPy: a second, independent FE engine.

Each chain is modelled on its own (chains act in parallel on the rigid platform):

- every bar is two ``elasticBeamColumn`` elements (exact 3-D Euler-Bernoulli
  elements, so the free mid node changes nothing but guarantees free DOFs) between
  its own two end nodes; ``geomTransf Linear`` with ``vecxz`` = the bar's local z axis;
- every connection point with releases gets duplicated nodes tied by ``equalDOF`` on
  the *constrained* DOFs only (exact; Transformation constraint handler); a
  connection without release shares one node; a clamped base is ``fix``;
- ``equalDOF`` acts on global DOFs, so the chain is built in a rotated coordinate
  frame ``x' = Q x`` in which every joint axis is a coordinate axis.  Supported:
  all joints of a chain whose axes (revolute / prismatic / cylindrical axis,
  universal axes, planar normal) are mutually parallel or orthogonal; spherical and
  clamped joints fit any frame.  Other chains raise ``NotImplementedError``;
- the platform motion is imposed as unit displacements (``sp`` in a load pattern) of
  the node at the chain's platform point ``P0``: ``u_P0 = transport(P0) u_O``; the
  condensed stiffness is recovered from the strain energy,
  ``K'_ij = sum_e u_e(i) . f_e(j)`` (``f_e`` = element global end forces), which is
  exact for the minimum-energy fields of a static linear analysis;
- ``K = G^T K' G``, ``G = blockdiag(Q, Q)``.

Static analyses only (no eigen-solver on massless DOFs).  A chain whose internal
structure has a zero-energy mode (e.g. spherical-bar-spherical) is singular for
OpenSees; avoid it here (frame_fe handles it).

The rigid-body mass matrix and the reduced eigenproblem are shared with
:mod:`frame_fe` (``mass_matrix``, ``motion_space``, ``eigenpulsations_from``):
only the chain stiffnesses are computed independently here.
"""

from __future__ import annotations

import math
import os

import numpy as np

from . import frame_fe as _fe

_QUIET = True

__all__ = ["chain_stiffness", "platform_stiffness", "eigenpulsations"]


def _skew(r):
    x, y, z = r
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _section(section):
    # independent re-statement of the section formulas
    if section is None:
        return 1.0, 1.0, 1.0, 1.0
    if "circle" in section:
        d = float(section["circle"])
        a, i = math.pi * d * d / 4, math.pi * d**4 / 64
        return a, 2 * i, i, i
    if "tube" in section:
        do, di = map(float, section["tube"])
        a, i = math.pi * (do**2 - di**2) / 4, math.pi * (do**4 - di**4) / 64
        return a, 2 * i, i, i
    if "rectangle" in section:
        b, h = map(float, section["rectangle"])
        big, small = max(b, h), min(b, h)
        j = big * small**3 * (1 / 3 - 0.21 * small / big * (1 - small**4 / (12 * big**4)))
        return b * h, j, b * h**3 / 12, h * b**3 / 12
    return tuple(float(section[k]) for k in ("A", "Ix", "Iy", "Iz"))


def _local_y(x, y_hint):
    if y_hint is not None:
        y = np.asarray(y_hint, float)
        y = y - (y @ x) * x
    else:
        y = np.cross([0.0, 0.0, 1.0], x)
        if np.linalg.norm(y) < 1e-12:
            y = np.array([0.0, 1.0, 0.0]) - x[1] * x
    return y / np.linalg.norm(y)


def _joint_dirs(j):
    """(translation dirs, rotation dirs, all-rotations?) released by a joint."""
    t = j["type"]
    if t == "spherical":
        return [], [], True
    if t == "revolute":
        return [], [_unit(j["axis"])], False
    if t == "prismatic":
        return [_unit(j["axis"])], [], False
    if t == "cylindrical":
        a = _unit(j["axis"])
        return [a], [a], False
    if t == "universal":
        return [], [_unit(a) for a in j["axes"]], False
    if t == "planar":
        n = _unit(j["normal"])
        return ["perp", n], [n], False  # "perp": the two translations orthogonal to n
    if t == "clamped":
        return [], [], False
    raise ValueError(f"unknown joint type {t!r}")


def _frame_for(axes):
    """Rotation Q (rows = new axes) making every axis in ``axes`` a coordinate axis."""
    if not axes:
        return np.eye(3)
    e1 = axes[0]
    e2 = None
    for a in axes[1:]:
        w = a - (a @ e1) * e1
        if np.linalg.norm(w) > 1e-9:
            e2 = w / np.linalg.norm(w)
            break
    if e2 is None:
        # any orthogonal completion
        trial = np.eye(3)[int(np.argmin(np.abs(e1)))]
        e2 = _unit(trial - (trial @ e1) * e1)
    q = np.vstack([e1, e2, np.cross(e1, e2)])
    for a in axes:
        c = np.abs(q @ a)
        if not np.isclose(c.max(), 1.0, atol=1e-9):
            raise NotImplementedError(
                "OpenSees reference: joint axes of a chain must be mutually parallel "
                "or orthogonal (equalDOF acts on coordinate DOFs)")
    return q


def _released_dofs(joints, q):
    """1-based OpenSees DOFs (in the rotated frame) released at one point."""
    rel = set()
    for j in joints:
        tr, ro, allrot = _joint_dirs(j)
        if allrot:
            rel |= {4, 5, 6}
        for a in ro:
            rel.add(4 + int(np.argmax(np.abs(q @ a))))
        perp = any(isinstance(a, str) for a in tr)
        for a in tr:
            if isinstance(a, str):
                continue
            k = int(np.argmax(np.abs(q @ a)))
            if perp:
                rel |= {1, 2, 3} - {1 + k}
            else:
                rel.add(1 + k)
    return rel


def chain_stiffness(chain: dict, materials: dict | None = None, *, unit: bool = False,
                    lc: float = 1.0) -> np.ndarray:
    """Condensed 6x6 stiffness at O (FE ordering) of one chain, computed by OpenSees."""
    import openseespy.opensees as ops

    materials = materials or {}
    bars = chain["bars"]
    n = len(bars)
    pts = [np.asarray(bars[0]["from"], float)] + [np.asarray(b["to"], float) for b in bars]
    tol = 1e-9 * max(lc, 1.0)
    groups = [[] for _ in pts]
    axes = []
    for j in chain.get("joints") or []:
        at = np.asarray(j["at"], float)
        i = int(np.argmin([np.linalg.norm(at - p) for p in pts]))
        if np.linalg.norm(at - pts[i]) > tol:
            raise ValueError("joint not at a connection point")
        groups[i].append(j)
        tr, ro, _ = _joint_dirs(j)
        axes += [a for a in tr + ro if not isinstance(a, str)]
    q = _frame_for(axes)
    released = [_released_dofs(g, q) for g in groups]

    bar_props = []
    for b in bars:
        if "stiffness_length" in b:
            raise NotImplementedError("stiffness_length (published reading) not modelled")
        sec = b.get("section")
        y_hint = sec.get("y") if isinstance(sec, dict) else None
        if unit:
            E = G = 1.0
            A, J, Iy, Iz = 1.0, lc**2, lc**2, lc**2
        else:
            mat = materials[b["material"]]
            E, G = float(mat["E"]), float(mat["G"])
            A, J, Iy, Iz = _section(sec)
        x = _unit(np.asarray(b["to"], float) - np.asarray(b["from"], float))
        y = _local_y(x, y_hint)
        z = np.cross(x, y)
        bar_props.append((E, G, A, J, Iy, Iz, q @ z))

    p0 = q @ pts[0]
    t0 = np.eye(6)
    t0[:3, 3:] = -_skew(p0)

    def build_and_solve(case: int):
        ops.wipe()
        ops.logFile(os.devnull, "-noEcho") if _QUIET else None  # library code prints nothing
        ops.model("basic", "-ndm", 3, "-ndf", 6)
        tag = [0]

        def new_node(p):
            tag[0] += 1
            ops.node(tag[0], *map(float, q @ p))
            return tag[0]

        eq = []  # (retained, constrained, dofs)
        # platform-side node at P0 (motion imposed)
        plat = new_node(pts[0])
        starts, ends = [], []
        prev = plat
        for i in range(n):
            # start node of bar i at pts[i]: shared with prev if clamped connection
            cons = sorted({1, 2, 3, 4, 5, 6} - released[i])
            if not released[i]:
                s = prev
            else:
                s = new_node(pts[i])
                if cons:
                    eq.append((prev, s, cons))
            e = new_node(pts[i + 1])
            starts.append(s)
            ends.append(e)
            prev = e
        # ground
        cons = sorted({1, 2, 3, 4, 5, 6} - released[n])
        fixed = []
        if not released[n]:
            fixed.append(ends[-1])
        else:
            g = new_node(pts[n])
            fixed.append(g)
            if cons:
                eq.append((g, ends[-1], cons))
        for f in fixed:
            ops.fix(f, 1, 1, 1, 1, 1, 1)
        for r, c, dofs in eq:
            ops.equalDOF(r, c, *dofs)
        # every bar = two elements with a free mid node (exact for Euler-Bernoulli
        # elements; guarantees free DOFs, e.g. for a cantilever clamped at both ends)
        elems = []
        for i, (E, G, A, J, Iy, Iz, vecxz) in enumerate(bar_props):
            ops.geomTransf("Linear", i + 1, *map(float, vecxz))
            mid = new_node(0.5 * (pts[i] + pts[i + 1]))
            for a, b in ((starts[i], mid), (mid, ends[i])):
                tg = len(elems) + 1
                ops.element("elasticBeamColumn", tg, a, b, A, E, G, J, Iy, Iz, i + 1)
                elems.append((tg, a, b))
        ops.timeSeries("Constant", 1)
        ops.pattern("Plain", 1, 1)
        u = t0[:, case]
        for dof in range(6):
            ops.sp(plat, dof + 1, float(u[dof]))
        ops.constraints("Transformation")
        ops.numberer("Plain")
        ops.system("FullGeneral")
        ops.test("NormDispIncr", 1e-12, 1, 0)
        ops.algorithm("Linear")
        ops.integrator("LoadControl", 1.0)
        ops.analysis("Static")
        ok = ops.analyze(1)
        if ok != 0:
            raise RuntimeError(f"OpenSees static analysis failed (code {ok})")
        disp, force = [], []
        for tg, a, b in elems:
            disp.append(np.array(ops.nodeDisp(a) + ops.nodeDisp(b), float))
            force.append(np.array(ops.eleResponse(tg, "globalForce"), float))
        ops.wipe()
        return disp, force

    results = [build_and_solve(k) for k in range(6)]
    kp = np.zeros((6, 6))
    for i in range(6):
        for j in range(6):
            kp[i, j] = sum(u @ f for u, f in zip(results[i][0], results[j][1]))
    kp = 0.5 * (kp + kp.T)
    gq = np.zeros((6, 6))
    gq[:3, :3] = q
    gq[3:, 3:] = q
    return gq.T @ kp @ gq


def platform_stiffness(doc: dict) -> dict:
    """Same return convention as :func:`frame_fe.platform_stiffness`."""
    materials = doc.get("materials") or {}
    lc = _fe.length_scale(doc)
    chains, rigid_k = [], []
    K = np.zeros((6, 6))
    for c, ch in enumerate(doc.get("chains") or []):
        rigid = bool(ch.get("rigid", False))
        k = chain_stiffness(ch, materials, unit=rigid, lc=lc)
        chains.append({"name": ch.get("name", f"chain{c}"), "rigid": rigid, "K": k})
        if rigid:
            rigid_k.append(k)
        else:
            K = K + k
    return {"chains": chains, "K": K, "M": _fe.mass_matrix(doc["body"]),
            "P": _fe.motion_space(rigid_k, lc), "ordering": _fe.ORDERING,
            "length_scale": lc}


def eigenpulsations(doc: dict) -> np.ndarray:
    """Eigenpulsations (1/s, descending) from the OpenSees stiffness."""
    return _fe.eigenpulsations_from(platform_stiffness(doc))
