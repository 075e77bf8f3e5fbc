"""3-D Euler-Bernoulli frame finite-element reference model of a rigid platform
hung by chains of massless bars (direct stiffness method).

Written independently of ``vibmodel`` (nothing is imported from it).  Input is the
parsed platform file (schema ``vibmodel/1``, a dict as returned by ``tomllib``).

Conventions (FE ordering, *not* the screw ordering of docs/method.md):

- generalized displacement of the platform at O (the origin):
  ``u = [ux, uy, uz, rx, ry, rz]`` (m, rad);
- generalized force at O: ``f = [Fx, Fy, Fz, Mx, My, Mz]`` (N, N m);
- ``K`` maps ``u`` to ``f`` (symmetric), ``M`` is such that the kinetic energy is
  ``1/2 u_dot^T M u_dot``.

Model
-----
Every bar is one exact 12-DOF Euler-Bernoulli frame element with its own two
nodes.  At every connection point (platform-bar 1, bar i-bar i+1, last bar-ground)
the relative motion ``d = [du; dtheta]`` (body-side node to base-side node) is
constrained to the span of the releases of the joints located at that point.
The constraints are eliminated exactly by a master-slave parametrization
``u_int = P u_O + N z`` (no penalty).  The bars being massless, ``z`` is
condensed statically.  With ``K_int = F^T F`` (an exact factor built from each
bar's cantilever stiffness) the condensed stiffness is

    K_chain = W_perp^T W_perp,   W = F P,   W_perp = (I - Pi) W,

where ``Pi`` is the orthogonal projector on ``range(F N)``.  This is exactly the
minimum strain energy for a prescribed platform motion, also when the internal
structure has zero-energy modes (e.g. a bar spinning between two spherical
joints), and it is symmetric positive semi-definite by construction.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg as sla

__all__ = [
    "ORDERING",
    "skew",
    "transport",
    "section_properties",
    "bar_axes",
    "local_frame_stiffness",
    "bar_stiffness_global",
    "joint_releases",
    "chain_stiffness",
    "mass_matrix",
    "length_scale",
    "motion_space",
    "platform_stiffness",
    "eigenpulsations",
    "eigenpulsations_from",
    "paper_doc",
]

ORDERING = ("ux", "uy", "uz", "rx", "ry", "rz")

# Relative tolerance on coincident points (times the platform length scale).
POINT_TOL = 1e-9
# Relative rank tolerance for internal zero-energy modes and rigid-chain null spaces.
RANK_TOL = 1e-10
# Eigenvalues p^2 below this fraction of the largest one are reported as 0 (mechanisms).
ZERO_EIG_TOL = 1e-9


# ----------------------------------------------------------------------------- basics
def skew(r) -> np.ndarray:
    """Cross-product matrix: ``skew(r) @ v == np.cross(r, v)``."""
    x, y, z = (float(v) for v in r)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def transport(p) -> np.ndarray:
    """6x6 map from a rigid motion at O (origin) to the motion of point ``p``.

    ``u_p = u_O + theta x p``, ``theta_p = theta_O`` (FE ordering).  The wrench at O
    of a force screw ``f_p`` applied at ``p`` is ``transport(p).T @ f_p``.
    """
    t = np.eye(6)
    t[:3, 3:] = -skew(p)
    return t


def _vec(v, name: str) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: expected 3 finite numbers, got {v!r}")
    return a


def _unit(v, name: str) -> np.ndarray:
    a = _vec(v, name)
    n = np.linalg.norm(a)
    if n == 0.0:
        raise ValueError(f"{name}: zero vector")
    return a / n


# ----------------------------------------------------------------------------- bars
def section_properties(section: dict | None) -> dict:
    """Return ``{A, Ix, Iy, Iz}`` (Ix = torsion constant J) of a section dict.

    ``None`` means the unit section (used for rigid chains without data).
    """
    if section is None:
        return {"A": 1.0, "Ix": 1.0, "Iy": 1.0, "Iz": 1.0}
    if "circle" in section:
        d = float(section["circle"])
        if not d > 0:
            raise ValueError(f"section.circle: must be > 0, got {d}")
        return {"A": math.pi * d**2 / 4, "Ix": math.pi * d**4 / 32,
                "Iy": math.pi * d**4 / 64, "Iz": math.pi * d**4 / 64}
    if "tube" in section:
        do, di = (float(v) for v in section["tube"])
        if not (do > di >= 0):
            raise ValueError(f"section.tube: need d_out > d_in >= 0, got {section['tube']}")
        return {"A": math.pi * (do**2 - di**2) / 4, "Ix": math.pi * (do**4 - di**4) / 32,
                "Iy": math.pi * (do**4 - di**4) / 64, "Iz": math.pi * (do**4 - di**4) / 64}
    if "rectangle" in section:
        b, h = (float(v) for v in section["rectangle"])
        if not (b > 0 and h > 0):
            raise ValueError(f"section.rectangle: must be > 0, got {section['rectangle']}")
        a, c = max(b, h), min(b, h)
        j = a * c**3 * (1.0 / 3.0 - 0.21 * (c / a) * (1.0 - c**4 / (12.0 * a**4)))
        return {"A": b * h, "Ix": j, "Iy": b * h**3 / 12.0, "Iz": h * b**3 / 12.0}
    if all(k in section for k in ("A", "Ix", "Iy", "Iz")):
        out = {k: float(section[k]) for k in ("A", "Ix", "Iy", "Iz")}
        if not all(v > 0 for v in out.values()):
            raise ValueError(f"section: A, Ix, Iy, Iz must be > 0, got {out}")
        return out
    raise ValueError(f"section: unknown section {section!r}")


def bar_axes(p_from, p_to, y_hint=None) -> np.ndarray:
    """Rotation ``Lam`` whose rows are the local x, y, z axes in global coordinates.

    x = from -> to; y = ``y_hint`` projected orthogonal to x, or by default
    normalize(e_Z x x), or e_Y projected orthogonal to x when x is parallel to e_Z;
    z = x cross y.
    """
    d = _vec(p_to, "to") - _vec(p_from, "from")
    length = np.linalg.norm(d)
    if length == 0.0:
        raise ValueError("bar of zero length")
    x = d / length
    if y_hint is not None:
        y = _vec(y_hint, "section.y")
        y = y - (y @ x) * x
        if np.linalg.norm(y) < 1e-12 * max(1.0, np.linalg.norm(_vec(y_hint, "y"))):
            raise ValueError("section.y: parallel to the bar")
    else:
        y = np.cross([0.0, 0.0, 1.0], x)
        if np.linalg.norm(y) < 1e-12:
            y = np.array([0.0, 1.0, 0.0]) - x[1] * x
    y = y / np.linalg.norm(y)
    z = np.cross(x, y)
    return np.vstack([x, y, z])


def local_frame_stiffness(L, E, G, A, Ix, Iy, Iz) -> np.ndarray:
    """Standard 12x12 local stiffness of a 3-D Euler-Bernoulli frame element.

    DOFs ``[u1 v1 w1 rx1 ry1 rz1, u2 v2 w2 rx2 ry2 rz2]``, node 1 at x=0, node 2 at x=L;
    bending in x-y uses Iz, bending in x-z uses Iy.
    """
    k = np.zeros((12, 12))
    ea, gj = E * A / L, G * Ix / L
    for i, j, v in ((0, 0, ea), (6, 6, ea), (0, 6, -ea), (3, 3, gj), (9, 9, gj), (3, 9, -gj)):
        k[i, j] = k[j, i] = v
    # x-y plane: (v1, rz1, v2, rz2)
    c = E * Iz / L**3
    kb = c * np.array([[12, 6 * L, -12, 6 * L],
                       [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                       [-12, -6 * L, 12, -6 * L],
                       [6 * L, 2 * L**2, -6 * L, 4 * L**2]])
    idx = [1, 5, 7, 11]
    k[np.ix_(idx, idx)] = kb
    # x-z plane: (w1, ry1, w2, ry2), ry = -dw/dx
    c = E * Iy / L**3
    kb = c * np.array([[12, -6 * L, -12, -6 * L],
                       [-6 * L, 4 * L**2, 6 * L, 2 * L**2],
                       [-12, 6 * L, 12, 6 * L],
                       [-6 * L, 2 * L**2, 6 * L, 4 * L**2]])
    idx = [2, 4, 8, 10]
    k[np.ix_(idx, idx)] = kb
    return k


def _bar_data(bar: dict, materials: dict, unit: bool, lc: float, where: str):
    if "stiffness_length" in bar:
        raise NotImplementedError(
            f"{where}.stiffness_length: the 'published reading' is not modelled by the "
            "frame FE reference (bar length = distance between its ends)")
    p0, p1 = _vec(bar["from"], f"{where}.from"), _vec(bar["to"], f"{where}.to")
    section = bar.get("section")
    y_hint = section.get("y") if isinstance(section, dict) else None
    if unit:
        # Fictitious, well-conditioned properties (rigid chains: null space only).
        E = G = 1.0
        props = {"A": 1.0, "Ix": lc**2, "Iy": lc**2, "Iz": lc**2}
    else:
        mat_name = bar.get("material")
        if mat_name is None or mat_name not in materials:
            raise ValueError(f"{where}.material: unknown material {mat_name!r}")
        E = float(materials[mat_name]["E"])
        G = float(materials[mat_name]["G"])
        props = section_properties(section)
    return p0, p1, E, G, props, y_hint


def bar_stiffness_global(p_from, p_to, E, G, props, y_hint=None) -> np.ndarray:
    """12x12 global stiffness of one bar (node 1 = ``from``, node 2 = ``to``)."""
    lam = bar_axes(p_from, p_to, y_hint)
    L = float(np.linalg.norm(_vec(p_to, "to") - _vec(p_from, "from")))
    kl = local_frame_stiffness(L, E, G, props["A"], props["Ix"], props["Iy"], props["Iz"])
    t = sla.block_diag(lam, lam, lam, lam)
    k = t.T @ kl @ t
    return 0.5 * (k + k.T)


def _bar_factor(p_from, p_to, E, G, props, y_hint) -> np.ndarray:
    """Exact factor ``F`` (6x12) with ``K_bar = F^T F``.

    ``K_bar = D^T K_ss D`` with ``K_ss`` the ``from``-node block (cantilever clamped at
    ``to``) and ``D = [I, -transport(from - to)]`` the deformation of ``from`` relative
    to the rigid motion of ``to``; ``K_ss = C C^T`` (Cholesky), ``F = C^T D``.
    """
    k = bar_stiffness_global(p_from, p_to, E, G, props, y_hint)
    kss = k[:6, :6]
    c = np.linalg.cholesky(kss)
    d = np.hstack([np.eye(6), -transport(_vec(p_from, "from") - _vec(p_to, "to"))])
    return c.T @ d


# ----------------------------------------------------------------------------- joints
def _complement(vectors: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal bases (3xr, 3x(3-r)) of span(vectors) and of its complement in R^3."""
    if not vectors:
        return np.zeros((3, 0)), np.eye(3)
    a = np.column_stack(vectors)
    u, s, _ = np.linalg.svd(a, full_matrices=True)
    r = int(np.sum(s > 1e-10 * s[0])) if s.size else 0
    return u[:, :r], u[:, r:]


def joint_releases(joints: list[dict], where: str = "joints") -> np.ndarray:
    """6xr orthonormal basis of the relative motions ``[du; dtheta]`` released by the
    joints located at one connection point (translations and rotations separately)."""
    trans: list[np.ndarray] = []
    rot: list[np.ndarray] = []
    for k, j in enumerate(joints):
        t = j.get("type")
        w = f"{where}[{k}]"
        if t == "spherical":
            rot += [np.eye(3)[i] for i in range(3)]
        elif t == "revolute":
            rot.append(_unit(j["axis"], f"{w}.axis"))
        elif t == "prismatic":
            trans.append(_unit(j["axis"], f"{w}.axis"))
        elif t == "cylindrical":
            a = _unit(j["axis"], f"{w}.axis")
            rot.append(a)
            trans.append(a)
        elif t == "universal":
            axes = j["axes"]
            if len(axes) != 2:
                raise ValueError(f"{w}.axes: a universal joint needs 2 axes")
            rot += [_unit(a, f"{w}.axes") for a in axes]
        elif t == "planar":
            n = _unit(j["normal"], f"{w}.normal")
            rot.append(n)
            _, perp = _complement([n])
            trans += [perp[:, 0], perp[:, 1]]
        elif t == "clamped":
            pass
        else:
            raise ValueError(f"{w}.type: unknown joint type {t!r}")
    bt, _ = _complement(trans)
    br, _ = _complement(rot)
    r = np.zeros((6, bt.shape[1] + br.shape[1]))
    r[:3, : bt.shape[1]] = bt
    r[3:, bt.shape[1]:] = br
    return r


# ----------------------------------------------------------------------------- chains
def _chain_points(chain: dict, where: str, tol: float) -> list[np.ndarray]:
    bars = chain.get("bars") or []
    if not bars:
        raise ValueError(f"{where}.bars: a chain needs at least one bar")
    pts = [_vec(bars[0]["from"], f"{where}.bars[0].from")]
    for i, b in enumerate(bars):
        f = _vec(b["from"], f"{where}.bars[{i}].from")
        if np.linalg.norm(f - pts[-1]) > tol:
            raise ValueError(f"{where}.bars[{i}].from: does not meet the previous bar's end")
        pts.append(_vec(b["to"], f"{where}.bars[{i}].to"))
    return pts


def _joints_by_point(chain: dict, pts: list[np.ndarray], where: str, tol: float):
    groups: list[list[dict]] = [[] for _ in pts]
    for k, j in enumerate(chain.get("joints") or []):
        at = _vec(j["at"], f"{where}.joints[{k}].at")
        dist = [np.linalg.norm(at - p) for p in pts]
        i = int(np.argmin(dist))
        if dist[i] > tol:
            raise ValueError(f"{where}.joints[{k}].at: not at a connection point of the chain")
        groups[i].append(j)
    return groups


def chain_stiffness(chain: dict, materials: dict | None = None, *, unit: bool = False,
                    lc: float = 1.0, where: str = "chain") -> np.ndarray:
    """Condensed 6x6 stiffness at O of one chain (FE ordering, symmetric PSD).

    ``unit=True`` uses fictitious properties E = G = 1, A = 1, Ix = Iy = Iz = lc^2
    (used for rigid chains, whose stiffness only serves to find their mechanism).
    """
    materials = materials or {}
    tol = POINT_TOL * max(lc, 1.0)
    pts = _chain_points(chain, where, tol)
    groups = _joints_by_point(chain, pts, where, tol)
    rel = [joint_releases(g, f"{where}.joints@{i}") for i, g in enumerate(groups)]
    bars = chain["bars"]
    n = len(bars)
    # internal DOFs: bar b has start node s_b = 12b..12b+5, end node e_b = 12b+6..12b+11
    nint = 12 * n
    # particular solution: s_1 = transport(P0) u_O, everything else 0
    P = np.zeros((nint, 6))
    P[0:6, :] = transport(pts[0])
    # null-space parameters z
    cols: list[np.ndarray] = []

    def add(block_rows: list[tuple[int, np.ndarray]], ncol: int):
        m = np.zeros((nint, ncol))
        for r0, blk in block_rows:
            m[r0:r0 + 6, :] += blk
        cols.append(m)

    # connection 0: s_1 = T u_O + R_0 xi_0
    if rel[0].shape[1]:
        add([(0, rel[0])], rel[0].shape[1])
    for i in range(1, n):
        # connection i between e_i (bar i-1, 0-based) and s_{i+1} (bar i):
        #   e free (6 params), s = e + R_i xi_i
        e0, s0 = 12 * (i - 1) + 6, 12 * i
        add([(e0, np.eye(6)), (s0, np.eye(6))], 6)
        if rel[i].shape[1]:
            add([(s0, rel[i])], rel[i].shape[1])
    # connection n: ground - e_n = R_n xi_n  (sign irrelevant for a basis)
    if rel[n].shape[1]:
        add([(12 * (n - 1) + 6, -rel[n])], rel[n].shape[1])
    N = np.hstack(cols) if cols else np.zeros((nint, 0))

    fac = []
    for b, bar in enumerate(bars):
        p0, p1, E, G, props, y_hint = _bar_data(bar, materials, unit, lc, f"{where}.bars[{b}]")
        fac.append(_bar_factor(p0, p1, E, G, props, y_hint))
    F = sla.block_diag(*fac)  # (6n x 12n), K_int = F^T F

    W = F @ P
    if N.shape[1]:
        V = F @ N
        norms = np.linalg.norm(V, axis=0)
        keep = norms > 0
        Vn = V[:, keep] / norms[keep]
        if Vn.shape[1]:
            u, s, _ = np.linalg.svd(Vn, full_matrices=False)
            r = int(np.sum(s > RANK_TOL * s[0]))
            Q = u[:, :r]
            for _ in range(2):  # project twice (re-orthogonalization)
                W = W - Q @ (Q.T @ W)
    K = W.T @ W
    return 0.5 * (K + K.T)


# ----------------------------------------------------------------------------- body
def mass_matrix(body: dict) -> np.ndarray:
    """6x6 rigid-body mass matrix at O in FE ordering, from the kinetic energy.

    ``v_c = v_O + omega x c``:  ``M = [[m I, -m S], [m S, J_c - m S^2]]``, ``S = skew(c)``.
    """
    m = float(body["mass"])
    inertia = np.asarray(body["inertia"], dtype=float)
    if inertia.shape == (3,):
        jc = np.diag(inertia)
    elif inertia.shape == (3, 3):
        jc = 0.5 * (inertia + inertia.T)
    else:
        raise ValueError("body.inertia: 3 principal moments or a 3x3 list")
    c = _vec(body.get("centre", [0.0, 0.0, 0.0]), "body.centre")
    s = skew(c)
    M = np.zeros((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * s
    M[3:, :3] = m * s
    M[3:, 3:] = jc - m * s @ s
    return M


# ----------------------------------------------------------------------------- platform
def length_scale(doc: dict) -> float:
    """Characteristic length of the platform: the largest point distance or bar length."""
    lc = 0.0
    for ch in doc.get("chains", []):
        for b in ch.get("bars", []):
            f, t = np.asarray(b["from"], float), np.asarray(b["to"], float)
            lc = max(lc, np.linalg.norm(f), np.linalg.norm(t), np.linalg.norm(t - f))
    return lc if lc > 0 else 1.0


def motion_space(rigid_stiffnesses: list[np.ndarray], lc: float) -> np.ndarray:
    """Basis (6xk, FE ordering) of the platform motions costing no strain energy in
    every given chain (intersection of their null spaces), from their 6x6 stiffnesses.

    Rotations are scaled by ``lc`` so the rank decision is unit independent.
    """
    if not rigid_stiffnesses:
        return np.eye(6)
    d = np.diag([1.0, 1.0, 1.0, 1.0 / lc, 1.0 / lc, 1.0 / lc])
    ks = sum(d @ k @ d for k in rigid_stiffnesses)
    w, v = np.linalg.eigh(0.5 * (ks + ks.T))
    wmax = max(float(np.max(np.abs(w))), np.finfo(float).tiny)
    basis = v[:, w <= RANK_TOL * wmax]
    return d @ basis


def platform_stiffness(doc: dict) -> dict[str, Any]:
    """Stiffness of each chain, of their sum, and the mass matrix, at O (FE ordering).

    Returns a dict:

    - ``"chains"``: list of ``{"name", "rigid", "K"}``; ``K`` is the 6x6 condensed
      stiffness (N/m, N, N m/rad blocks).  For a rigid chain ``K`` is computed with the
      fictitious unit properties (E = G = 1, A = 1, I = lc^2) and only its null space
      is meaningful;
    - ``"K"``: sum of the elastic chains' stiffnesses (6x6);
    - ``"M"``: 6x6 mass matrix at O (kg, kg m, kg m^2 blocks);
    - ``"P"``: 6xk basis of the admissible motions (identity when no chain is rigid;
      shape (6, 0) when the rigid chains lock the platform);
    - ``"ordering"``: ``("ux", "uy", "uz", "rx", "ry", "rz")``; ``"length_scale"``.
    """
    materials = doc.get("materials") or {}
    lc = length_scale(doc)
    out_chains = []
    K = np.zeros((6, 6))
    rigid_k = []
    for c, ch in enumerate(doc.get("chains") or []):
        rigid = bool(ch.get("rigid", False))
        k = chain_stiffness(ch, materials, unit=rigid, lc=lc, where=f"chains[{c}]")
        out_chains.append({"name": ch.get("name", f"chain{c}"), "rigid": rigid, "K": k})
        if rigid:
            rigid_k.append(k)
        else:
            K = K + k
    return {
        "chains": out_chains,
        "K": K,
        "M": mass_matrix(doc["body"]),
        "P": motion_space(rigid_k, lc),
        "ordering": ORDERING,
        "length_scale": lc,
    }


def eigenpulsations_from(stiff: dict) -> np.ndarray:
    """Eigenpulsations (1/s, descending) from a :func:`platform_stiffness`-like dict:
    ``P^T K P phi = p^2 P^T M P phi``; mechanism motions give 0."""
    P, K, M = stiff["P"], stiff["K"], stiff["M"]
    if P.shape[1] == 0:
        return np.zeros(0)
    kr = P.T @ K @ P
    mr = P.T @ M @ P
    lam = sla.eigh(0.5 * (kr + kr.T), 0.5 * (mr + mr.T), eigvals_only=True)
    lmax = float(np.max(np.abs(lam)))
    lam = np.where(lam <= ZERO_EIG_TOL * lmax, 0.0, lam)
    return np.sort(np.sqrt(lam))[::-1]


def eigenpulsations(doc: dict) -> np.ndarray:
    """Eigenpulsations (1/s, descending, zeros for mechanisms) of the platform."""
    return eigenpulsations_from(platform_stiffness(doc))


# ----------------------------------------------------------------------------- paper
def paper_doc(l: float, d=(0.01, 0.01, 0.01), rigid_chain: int | None = None,
              m: float = 10.0, E: float = 2.1e11, G: float = 8e10) -> dict:
    """The paper's worked example (docs/method.md section 6), consistent reading, as a
    ``vibmodel/1`` dict.  ``rigid_chain``: 1, 2, 3 or None."""
    s30, c30 = 0.5, math.sqrt(3.0) / 2.0
    chains = []
    for i, phi in enumerate((0.0, 2 * math.pi / 3, -2 * math.pi / 3)):
        rz = np.array([[math.cos(phi), -math.sin(phi), 0.0],
                       [math.sin(phi), math.cos(phi), 0.0], [0.0, 0.0, 1.0]])
        a1 = np.array([l / 2, 0.0, 0.0])
        b1 = a1 + 2 * l * np.array([s30, 0.0, -c30])
        c1 = b1 + l * np.array([-s30, 0.0, -c30])
        A, B, C = (rz @ p for p in (a1, b1, c1))
        axis = (C - B) / l
        chains.append({
            "name": f"A{i + 1}B{i + 1}C{i + 1}",
            "rigid": rigid_chain == i + 1,
            "joints": [
                {"type": "spherical", "at": A.tolist()},
                {"type": "prismatic", "at": B.tolist(), "axis": axis.tolist()},
                {"type": "clamped", "at": C.tolist()},
            ],
            "bars": [
                {"from": A.tolist(), "to": B.tolist(), "material": "steel",
                 "section": {"circle": float(d[i])}},
                {"from": B.tolist(), "to": C.tolist(), "material": "steel",
                 "section": {"circle": float(d[i])}},
            ],
        })
    return {
        "schema": "vibmodel/1",
        "name": f"paper, l={l}, d={tuple(d)}, consistent reading",
        "body": {"mass": float(m),
                 "inertia": [m * l**2 / 32, m * l**2 / 32, m * l**2 / 16],
                 "centre": [0.0, 0.0, 0.0]},
        "materials": {"steel": {"E": float(E), "G": float(G)}},
        "chains": chains,
    }
