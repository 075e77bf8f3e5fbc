r"""The controlled plant: platform + actuators + sensors → ``control.StateSpace`` (issue 5).

Joint actuators (derivation). For a chain with compliance ``C`` (``Δ = C w`` with joints locked,
``w = ηF``), free released screws ``U_f`` and actuated screws ``U_a`` (coordinates ``ξ_a``):

    Δ = C w + U_f ξ_f + U_a ξ_a,     U_fᵀ w = 0,     U_aᵀ w = f = k_a ξ_a + c_a ξ̇_a − u.

Eliminating ``ξ_f`` exactly as in eq. (12) gives ``w = K_f (Δ − U_a ξ_a)`` with
``K_f = N_f (N_fᵀ C N_f)⁻¹ N_fᵀ`` the chain's symmetric stiffness with the actuated coordinates
locked. The actuated coordinates then obey the first-order law

    c_a ξ̇_a = U_aᵀ K_f Δ − H ξ_a + u,     H = U_aᵀ K_f U_a + diag(k_a),

so an actuator with damping ``c_a > 0`` adds one first-order state (a massless internal coordinate,
no fictitious mass) and one with ``c_a = 0`` is condensed statically:
``ξ_a = H⁻¹ (U_aᵀ K_f Δ + u)``. For a free joint (``k_a = 0``) that gives

    w = K_chain Δ − K_f U_a (U_aᵀ K_f U_a)⁻¹ u,

the issue's ``F_chain = K_chain Δ + K̃ U (Uᵀ η K̃ U)⁻¹ τ`` in symmetric form, with ``τ = −u`` on the
actuated coordinate. The solid's equations (eqs. 15, 25) become

    M q̈ + C_s q̇ + U_rᵀ (K_other + Σ K_f) U_r q − Σ U_rᵀ K_f U_a ξ_a = U_rᵀ η (B_d d + B_p u_p),

with ``K_other`` the stiffness of the chains without actuator and ``B_p`` the point actuators' wrenches.
The algebraic (``c_a = 0``) coordinates are eliminated by a solve, so the result is an ordinary
state space with states ``q, q̇`` and the ``ξ_a`` of damped actuators.

Sensors: ``xi_<a>`` joint motion (eq. 24 extended by the actuator term, m), ``xi_<a>_dot`` its rate
(for a statically condensed actuator the rate *at frozen actuator force*, i.e. the rate of eq. 24's
``ξ`` — the true rate also contains ``H⁻¹ u̇``), ``f_<a>`` the joint force ``U_aᵀ w`` (N),
``x_<p>``/``v_<p>``/``a_<p>`` displacement/velocity/acceleration of a point actuator's point along
its direction, ``s_<P>_dX … s_<P>_vZ`` the displacement (m) / velocity (m/s) of the named platform
points ``points`` (kinds ``platform_point`` / ``platform_point_rate``; three non-collinear points give
``Δ`` and ``Δ̇`` exactly, so a static gain on them is a full state feedback); performance outputs are the platform displacement ``theta_X … delta_Z`` (rad, m),
optionally its rate, and displacements ``<P>_dX …`` of named points.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np
import scipy.linalg as sla

from vibmodel.errors import InputError
from vibmodel.mechanics.chains import scaling, span_basis
from vibmodel.mechanics.platform import DELTA_LABELS, Model
from vibmodel.mechanics.screws import ETA, skew
from vibmodel.system import PointOutput, damping_matrix, input_matrix

from .actuators import JointActuator, PointActuator, joint_column, prismatic_actuators

SENSOR_KINDS = ("joint", "joint_rate", "force", "point", "point_rate", "point_acceleration",
                "platform_point", "platform_point_rate")
PERFORMANCE_KINDS = ("displacement", "rate", "points")
DELTA_UNITS = ("rad", "rad", "rad", "m", "m", "m")


@dataclass(frozen=True)
class Plant:
    """A plant with its signals grouped (all names are signals of :attr:`sys`).

    Attributes
    ----------
    sys : control.StateSpace
        Inputs ``disturbances + controls``; outputs ``measurements + performance``.
    disturbances, controls, measurements, performance : tuple of str
    actuators : tuple
        The :class:`JointActuator` / :class:`PointActuator` objects, in the order of ``controls``.
    actuator_stiffness : ndarray
        For joint actuators without damping, the matrix ``H`` (per chain blocks, N/m) seen by the
        actuators with the solid fixed; ``ξ_a = H⁻¹(U_aᵀ K_f Δ + u)``. Zero rows/cols otherwise.
    model : Model
    units : dict
        SI unit of every input and output signal (``"m"``, ``"m/s"``, ``"N"``, ``"rad"`` …).
    collocated : tuple of str
        The measurement collocated with each control, when not the actuators' own rates (the strut
        plants of :mod:`controllers.strut_casadi`); empty: ``xi_<a>_dot`` / ``v_<a>``.
    """

    sys: control.StateSpace
    disturbances: tuple
    controls: tuple
    measurements: tuple
    performance: tuple
    actuators: tuple
    actuator_stiffness: np.ndarray
    model: Model = field(repr=False)
    units: dict = field(default_factory=dict, repr=False)
    collocated: tuple = ()

    @property
    def nd(self) -> int:
        """Number of disturbance inputs."""
        return len(self.disturbances)

    def matrices(self) -> tuple:
        """``(A, B_d, B_u, C_y, C_z, D_yd, D_yu, D_zd, D_zu)`` as numpy arrays."""
        s = self.sys
        nd, nu, ny = len(self.disturbances), len(self.controls), len(self.measurements)
        B, C, D = s.B, s.C, s.D
        return (s.A, B[:, :nd], B[:, nd:nd + nu], C[:ny], C[ny:], D[:ny, :nd], D[:ny, nd:nd + nu],
                D[ny:, :nd], D[ny:, nd:nd + nu])

    def to_dict(self) -> dict:
        """Signal names (JSON-ready)."""
        return dict(states=list(self.sys.state_labels), disturbances=list(self.disturbances),
                    controls=list(self.controls), measurements=list(self.measurements),
                    performance=list(self.performance))


def locked_stiffness(chain: Any, locked_columns: Sequence[int]) -> np.ndarray:
    """Symmetric stiffness ``K_f`` of ``chain`` with the columns ``locked_columns`` of its ``U`` locked.

    Same congruent form as eq. (12) in :meth:`Chain.stiffness`: ``K_f = N_f (N_fᵀ C N_f)⁻¹ N_fᵀ``
    with ``N_f`` an orthonormal (scaled) complement of the *free* screws.
    """
    U = chain.joint_screws()
    keep = [i for i in range(U.shape[1]) if i not in set(locked_columns)]
    D = scaling(chain.characteristic_length())
    _, N = span_basis(D[:, None] * U[:, keep])
    if N.shape[1] == 0:
        return np.zeros((6, 6))
    B = D[:, None] * N
    Cr = B.T @ chain.compliance() @ B
    K = B @ sla.cho_solve(sla.cho_factor(Cr), B.T)
    return 0.5 * (K + K.T)


# ------------------------------------------------------------------------------- input builder
def parse_actuators(model: Model, actuators: Any) -> tuple:
    """``"joints"`` (a free force actuator in every prismatic joint of the elastic chains) or a
    sequence of :class:`JointActuator` / :class:`PointActuator` with unique names."""
    if isinstance(actuators, str):
        if actuators == "joints":
            return prismatic_actuators(model.platform)
        raise InputError("actuators", f"must be 'joints' or a list of actuators, got {actuators!r}")
    acts = tuple(actuators)
    if not acts:
        raise InputError("actuators", "must not be empty")
    for i, a in enumerate(acts):
        if not isinstance(a, (JointActuator, PointActuator)):
            raise InputError(f"actuators[{i}]", f"must be a JointActuator or PointActuator, got {type(a).__name__}")
    labels = [a.label for a in acts]
    if len(set(labels)) != len(labels):
        raise InputError("actuators", f"actuator names must be unique, got {labels}")
    return acts


def _kinds(values: Any, allowed: tuple, path: str) -> list:
    out = [values] if isinstance(values, str) else list(values)
    for i, s in enumerate(out):
        if s not in allowed:
            raise InputError(f"{path}[{i}]", f"unknown {path[:-1] if path.endswith('s') else path} {s!r}; "
                             f"expected one of {list(allowed)}")
    return out


# ---------------------------------------------------------------------------- actuator builder
@dataclass(frozen=True)
class JointTerms:
    """Joint actuators' terms in the solid's equations (see the module docstring).

    Attributes
    ----------
    index : tuple of int
        Position of each joint actuator in the plant's ``controls``.
    K_total : ndarray
        ``K_other + Σ K_f`` (6×6, N/m …).
    P : ndarray
        Rows ``U_aᵀ K_f`` (na × 6).
    H : ndarray
        ``U_aᵀ K_f U_a + diag(k_a)`` (na × na), block diagonal per chain.
    Fk : ndarray
        Columns ``K_f U_a`` (6 × na).
    stiffness, damping : ndarray
        ``k_a``, ``c_a`` per joint actuator.
    units : tuple of str
        Unit of each actuated coordinate (``"m"`` or ``"rad"``).
    """

    index: tuple
    K_total: np.ndarray
    P: np.ndarray
    H: np.ndarray
    Fk: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    units: tuple


def _joint_columns(plat: Any, jacts: Sequence[tuple[int, JointActuator]]) -> dict:
    cols: dict[int, tuple[int, int]] = {}
    for i, a in jacts:
        for name, v in (("stiffness", a.stiffness), ("damping", a.damping)):
            if not np.isfinite(v) or v < 0:
                raise InputError(f"actuators.{a.label}.{name}", f"must be finite and >= 0, got {v}")
        ci, col = joint_column(plat, a)
        if plat.chains[ci].rigid:
            raise InputError(f"actuators.{a.label}.chain",
                             f"chain {plat.chains[ci].name!r} is rigid: an actuator needs an elastic chain")
        if (ci, col) in cols.values():
            raise InputError(f"actuators.{a.label}", "another actuator already drives this joint coordinate")
        cols[i] = (ci, col)
    return cols


def joint_terms(model: Model, acts: Sequence[Any]) -> JointTerms:
    """Condense each chain with joint actuators to ``K_f`` and its actuator couplings (module docstring)."""
    plat = model.platform
    jacts = [(i, a) for i, a in enumerate(acts) if isinstance(a, JointActuator)]
    cols = _joint_columns(plat, jacts)
    na = len(jacts)
    K_total, P, Hm, Fk = np.zeros((6, 6)), np.zeros((na, 6)), np.zeros((na, na)), np.zeros((6, na))
    kdiag = np.array([a.stiffness for _, a in jacts], dtype=float)
    cdiag = np.array([a.damping for _, a in jacts], dtype=float)
    by_chain: dict[int, list[tuple[int, int]]] = {}
    for k, (i, _) in enumerate(jacts):
        by_chain.setdefault(cols[i][0], []).append((k, cols[i][1]))
    units = [""] * na
    for ci, chain in enumerate(plat.chains):
        if chain.rigid:
            continue
        if ci not in by_chain:
            K_total += model.chain_stiffness[ci]
            continue
        ks = [k for k, _ in by_chain[ci]]
        Ua = chain.joint_screws()[:, [c for _, c in by_chain[ci]]]
        Kf = locked_stiffness(chain, [c for _, c in by_chain[ci]])
        K_total += Kf
        P[ks] = Ua.T @ Kf
        Fk[:, ks] = Kf @ Ua
        Hm[np.ix_(ks, ks)] = Ua.T @ Kf @ Ua + np.diag(kdiag[ks])
        for k, col in zip(ks, range(Ua.shape[1]), strict=True):
            units[k] = "rad" if np.any(Ua[:3, col]) else "m"
    return JointTerms(tuple(i for i, _ in jacts), K_total, P, 0.5 * (Hm + Hm.T), Fk, kdiag, cdiag, tuple(units))


# ---------------------------------------------------------------------- state-space assembly
@dataclass(frozen=True)
class Reduced:
    """``ẋ = A x + B w`` (``w = [d; u]``, ``x = [q, v, ξ_dyn]``) and the static coordinates
    ``ξ_s = X x + Y w`` eliminated from the descriptor form."""

    A: np.ndarray
    B: np.ndarray
    X: np.ndarray
    Y: np.ndarray
    dyn: tuple           # descriptor indices of the states
    sta: tuple           # descriptor indices of the static (undamped) actuator coordinates


def _descriptor(model: Model, jt: JointTerms, Bw: np.ndarray, acts: Sequence[Any], Cs: np.ndarray) -> tuple:
    n, na, nd, nu = model.dof, jt.P.shape[0], Bw.shape[1], len(acts)
    Ur = np.asarray(model.U)
    Kq = Ur.T @ jt.K_total @ Ur
    Kq = 0.5 * (Kq + Kq.T)
    Bu_q, Bu_xi = np.zeros((n, nu)), np.zeros((na, nu))
    for k, i in enumerate(jt.index):
        Bu_xi[k, i] = 1.0
    for i, a in enumerate(acts):
        if isinstance(a, PointActuator):
            Bu_q[:, i] = Ur.T @ ETA @ a.wrench()
    Z = np.zeros
    Az = np.block([[Z((n, n)), np.eye(n), Z((n, na))],
                   [-Kq, -Cs, Ur.T @ jt.Fk],
                   [jt.P @ Ur, Z((na, n)), -jt.H]])
    Bz = np.block([[Z((n, nd)), Z((n, nu))], [Ur.T @ ETA @ Bw, Bu_q], [Z((na, nd)), Bu_xi]])
    return Az, Bz


def reduce_descriptor(model: Model, jt: JointTerms, Az: np.ndarray, Bz: np.ndarray) -> Reduced:
    """Eliminate the undamped actuator coordinates (a solve) and the descriptor matrix ``E``."""
    n, na = model.dof, jt.P.shape[0]
    dyn = [2 * n + k for k in range(na) if jt.damping[k] > 0]
    sta = [2 * n + k for k in range(na) if jt.damping[k] == 0]
    di = list(range(2 * n)) + dyn
    Edyn = sla.block_diag(np.eye(n), model.mass, np.diag(jt.damping[[k - 2 * n for k in dyn]]))
    if sta:
        Ass = Az[np.ix_(sta, sta)]
        try:
            lu = sla.lu_factor(-Ass)
            if np.linalg.cond(Ass) > 1e12:
                raise np.linalg.LinAlgError
        except (np.linalg.LinAlgError, ValueError):
            raise InputError("actuators", "an undamped actuator drives a coordinate that the rest of its chain "
                             "does not restrain (H is singular): give it stiffness or damping") from None
        X = sla.lu_solve(lu, Az[np.ix_(sta, di)])
        Y = sla.lu_solve(lu, Bz[sta])
    else:
        X, Y = np.zeros((0, len(di))), np.zeros((0, Bz.shape[1]))
    Ared = Az[np.ix_(di, di)] + Az[np.ix_(di, sta)] @ X
    Bred = Bz[di] + Az[np.ix_(di, sta)] @ Y
    rows = np.linalg.solve(Edyn, np.hstack([Ared, Bred]))
    return Reduced(rows[:, :len(di)], rows[:, len(di):], X, Y, tuple(di), tuple(sta))


def z_rows(red: Reduced, idx: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """Descriptor coordinates ``idx`` (states or static ξ) as ``(C, D)`` rows on ``(x, w)``."""
    nx, nw = red.A.shape[0], red.B.shape[1]
    Cr, Dr = [], []
    for j in idx:
        if j in red.dyn:
            e = np.zeros(nx)
            e[red.dyn.index(j)] = 1.0
            Cr.append(e)
            Dr.append(np.zeros(nw))
        else:
            s = red.sta.index(j)
            Cr.append(red.X[s])
            Dr.append(red.Y[s])
    return np.array(Cr).reshape(-1, nx), np.array(Dr).reshape(-1, nw)


def zdot_rows(red: Reduced, idx: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """Time derivative of descriptor coordinates at frozen inputs (``ż = A x + B w``; ``ξ̇_s = X ż``)."""
    nx, nw = red.A.shape[0], red.B.shape[1]
    Cr, Dr = [], []
    for j in idx:
        if j in red.dyn:
            r = red.dyn.index(j)
            Cr.append(red.A[r])
            Dr.append(red.B[r])
        else:
            s = red.sta.index(j)
            Cr.append(red.X[s] @ red.A)
            Dr.append(red.X[s] @ red.B)
    return np.array(Cr).reshape(-1, nx), np.array(Dr).reshape(-1, nw)


# --------------------------------------------------------------------- sensor / performance rows
@dataclass
class Rows:
    """Output rows being collected: ``C``, ``D`` blocks, names and units."""

    C: list = field(default_factory=list)
    D: list = field(default_factory=list)
    names: list = field(default_factory=list)
    units: list = field(default_factory=list)

    def add(self, Cm: np.ndarray, Dm: np.ndarray, labels: Sequence[str], unit: str) -> None:
        """Append rows ``Cm``, ``Dm`` named ``labels``, all in ``unit``."""
        self.C.append(np.atleast_2d(Cm))
        self.D.append(np.atleast_2d(Dm))
        self.names.extend(labels)
        self.units.extend([unit] * len(labels))


@dataclass(frozen=True)
class Motion:
    """Generalised displacement, velocity and acceleration ``(C, D)`` rows, and ``U_r``."""

    q: tuple
    v: tuple
    a: tuple
    Ur: np.ndarray
    nd: int


def _motion(model: Model, red: Reduced, nd: int) -> Motion:
    n = model.dof
    return Motion(z_rows(red, range(n)), z_rows(red, range(n, 2 * n)), zdot_rows(red, range(n, 2 * n)),
                  np.asarray(model.U), nd)


def _point_transform(p: PointOutput, Ur: np.ndarray) -> np.ndarray:
    return np.hstack([-skew(np.asarray(p.point, dtype=float)), np.eye(3)]) @ Ur


def joint_sensor_rows(rows: Rows, kind: str, acts: Sequence[Any], jt: JointTerms, red: Reduced, mo: Motion,
                      n: int) -> None:
    """Rows of a joint sensor kind (``joint``, ``joint_rate``, ``force``) for every joint actuator."""
    na = jt.P.shape[0]
    for k, i in enumerate(jt.index):
        a, u, j = acts[i], jt.units[k], 2 * n + k
        if kind == "joint":
            rows.add(*z_rows(red, [j]), [f"xi_{a.label}"], u)
        elif kind == "joint_rate":
            rows.add(*zdot_rows(red, [j]), [f"xi_{a.label}_dot"], f"{u}/s")
        elif kind == "force":
            # f = U_aᵀ w = P Δ − (H − k) ξ_a   (from w = K_f (Δ − U_a ξ_a))
            Hk = jt.H[k] - np.eye(na)[k] * jt.stiffness[k]
            cxi, dxi = z_rows(red, range(2 * n, 2 * n + na))
            rows.add(jt.P[k] @ mo.Ur @ mo.q[0] - Hk @ cxi, jt.P[k] @ mo.Ur @ mo.q[1] - Hk @ dxi,
                     [f"f_{a.label}"], "N" if u == "m" else "N.m")


def point_sensor_rows(rows: Rows, kind: str, acts: Sequence[Any], mo: Motion) -> None:
    """Rows of a point-actuator sensor kind (motion along the force, or the force itself)."""
    nw = mo.q[1].shape[1]
    for i, a in enumerate(acts):
        if not isinstance(a, PointActuator):
            continue
        r = a.point_map() @ mo.Ur
        if kind == "point":
            rows.add(r @ mo.q[0], r @ mo.q[1], [f"x_{a.label}"], "m")
        elif kind == "point_rate":
            rows.add(r @ mo.v[0], r @ mo.v[1], [f"v_{a.label}"], "m/s")
        elif kind == "point_acceleration":
            rows.add(r @ mo.a[0], r @ mo.a[1], [f"a_{a.label}"], "m/s^2")
        elif kind == "force":
            e = np.zeros(nw)
            e[mo.nd + i] = 1.0
            rows.add(np.zeros(mo.q[0].shape[1]), e, [f"f_{a.label}"], "N")


def platform_point_rows(rows: Rows, kind: str, points: Sequence[PointOutput], mo: Motion) -> None:
    """Rows ``s_<P>_dX … s_<P>_vZ``: displacement (m) or velocity (m/s) of the named platform points."""
    if not points:
        raise InputError("points", f"sensor {kind!r} needs at least one PointOutput in points")
    for p in points:
        T = _point_transform(p, mo.Ur)
        if kind == "platform_point":
            rows.add(T @ mo.q[0], T @ mo.q[1], [f"s_{p.name}_d{ax}" for ax in "XYZ"], "m")
        else:
            rows.add(T @ mo.v[0], T @ mo.v[1], [f"s_{p.name}_v{ax}" for ax in "XYZ"], "m/s")


def sensor_rows(rows: Rows, sensors: Sequence[str], acts: Sequence[Any], jt: JointTerms, red: Reduced, mo: Motion,
                points: Sequence[PointOutput], n: int) -> None:
    """Every measured output, sensor kind by kind (joint and point-actuator kinds, then platform points)."""
    for s in sensors:
        joint_sensor_rows(rows, s, acts, jt, red, mo, n)
        point_sensor_rows(rows, s, acts, mo)
    for s in sensors:
        if s in ("platform_point", "platform_point_rate"):
            platform_point_rows(rows, s, points, mo)
    if not rows.names:
        raise InputError("sensors", "the sensors give no measured output for these actuators")


def performance_rows(rows: Rows, performance: Sequence[str], points: Sequence[PointOutput], mo: Motion) -> None:
    """Performance outputs: platform displacement ``theta_X … delta_Z``, its rate, or point displacements."""
    for s in performance:
        if s == "displacement":
            rows.add(mo.Ur @ mo.q[0], mo.Ur @ mo.q[1], list(DELTA_LABELS), "")
            rows.units[-6:] = list(DELTA_UNITS)
        elif s == "rate":
            rows.add(mo.Ur @ mo.v[0], mo.Ur @ mo.v[1], [f"{x}_dot" for x in DELTA_LABELS], "")
            rows.units[-6:] = [f"{u}/s" for u in DELTA_UNITS]
        elif s == "points":
            if not points:
                raise InputError("points", "performance 'points' needs at least one PointOutput")
            for p in points:
                T = _point_transform(p, mo.Ur)
                rows.add(T @ mo.q[0], T @ mo.q[1], [f"{p.name}_d{ax}" for ax in "XYZ"], "m")


def _actuator_h(acts: Sequence[Any], jt: JointTerms) -> np.ndarray:
    nu = len(acts)
    Hout = np.zeros((nu, nu))
    for k, i in enumerate(jt.index):
        for k2, i2 in enumerate(jt.index):
            if jt.damping[k] == 0 and jt.damping[k2] == 0:
                Hout[i, i2] = jt.H[k, k2]
    return Hout


def plant(model: Model, actuators: Any = "joints", sensors: Any = ("joint_rate",), disturbances: Any = "wrench",
          performance: Any = ("displacement",), damping: Any = None, points: Sequence[PointOutput] = ()) -> Plant:
    r"""Build the controlled plant (see the module docstring for the equations).

    Parameters
    ----------
    model : Model
        From ``Platform.model()``. Actuated chains must be elastic.
    actuators : "joints" or sequence of JointActuator / PointActuator
        ``"joints"``: a free force actuator in every prismatic joint of the elastic chains.
    sensors : sequence of str
        Among :data:`SENSOR_KINDS`; each gives one measured output per actuator of matching kind.
    disturbances : "wrench" or sequence of PointLoad
        The disturbance inputs (as ``inputs`` of :func:`vibmodel.statespace`): the wrench at O
        (N, N·m) or point loads (eq. 27, N).
    performance : sequence of str
        Among :data:`PERFORMANCE_KINDS`; ``"points"`` uses ``points``.
    damping : None, float, …
        Structural damping of the open loop (as in :func:`vibmodel.statespace`; modal
        damping refers to the modes with every actuator force zero).
    points : sequence of PointOutput
        Platform points (m) of the ``platform_point*`` sensors and the ``"points"`` performance.

    Returns
    -------
    Plant
    """
    if not isinstance(model, Model):
        raise InputError("model", f"must be a vibmodel Model, got {type(model).__name__}")
    acts = parse_actuators(model, actuators)
    sensors = _kinds(sensors, SENSOR_KINDS, "sensors")
    performance = _kinds(performance, PERFORMANCE_KINDS, "performance")
    Bw, dnames, dunits = input_matrix(model, disturbances)
    jt = joint_terms(model, acts)
    Az, Bz = _descriptor(model, jt, Bw, acts, damping_matrix(model, damping))
    red = reduce_descriptor(model, jt, Az, Bz)
    mo = _motion(model, red, Bw.shape[1])
    rows = Rows()
    sensor_rows(rows, sensors, acts, jt, red, mo, points, model.dof)
    meas = list(rows.names)
    performance_rows(rows, performance, points, mo)
    if len(set(rows.names)) != len(rows.names):
        raise InputError("sensors", f"duplicate output names {rows.names}")
    n = model.dof
    states = list(model.coordinates) + [f"{c}_dot" for c in model.coordinates] + \
        [f"xi_{acts[jt.index[k - 2 * n]].label}" for k in red.dyn[2 * n:]]
    controls = [f"u_{a.label}" for a in acts]
    sys = control.ss(red.A, red.B, np.vstack(rows.C), np.vstack(rows.D), inputs=list(dnames) + controls,
                     outputs=rows.names, states=states, name="plant")
    cunits = ["N" if not isinstance(a, JointActuator) or
              jt.units[jt.index.index(i)] == "m" else "N.m" for i, a in enumerate(acts)]
    units = dict(zip(list(dnames) + controls + rows.names, list(dunits) + cunits + rows.units, strict=True))
    return Plant(sys, tuple(dnames), tuple(controls), tuple(meas), tuple(rows.names[len(meas):]), acts,
                 _actuator_h(acts, jt), model, units)
