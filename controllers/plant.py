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

from dataclasses import dataclass, field
from typing import Sequence

import control
import numpy as np
import scipy.linalg as sla

from vibmodel.errors import InputError
from vibmodel.mechanics.chains import scaling, span_basis
from vibmodel.mechanics.platform import DELTA_LABELS, Model
from vibmodel.mechanics.screws import ETA, skew
from vibmodel.system import PointLoad, PointOutput, damping_matrix, input_matrix
from vibmodel.presets.paper import paper_point_loads

from .actuators import JointActuator, PointActuator, joint_column, paper_point_actuators, prismatic_actuators

SENSOR_KINDS = ("joint", "joint_rate", "force", "point", "point_rate", "point_acceleration",
                "platform_point", "platform_point_rate")
PERFORMANCE_KINDS = ("displacement", "rate", "points")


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
    """

    sys: control.StateSpace
    disturbances: tuple
    controls: tuple
    measurements: tuple
    performance: tuple
    actuators: tuple
    actuator_stiffness: np.ndarray
    model: Model = field(repr=False)

    def subsystem(self, inputs, outputs) -> control.StateSpace:
        """The sub-system from the named ``inputs`` to the named ``outputs``."""
        return self.sys[list(outputs), list(inputs)]

    @property
    def nd(self) -> int:
        """Number of disturbance inputs."""
        return len(self.disturbances)

    def matrices(self):
        """``(A, B_d, B_u, C_y, C_z, D_yd, D_yu, D_zd, D_zu)`` as numpy arrays."""
        s = self.sys
        nd, nu, ny = len(self.disturbances), len(self.controls), len(self.measurements)
        B, C, D = s.B, s.C, s.D
        return (s.A, B[:, :nd], B[:, nd:nd + nu], C[:ny], C[ny:], D[:ny, :nd], D[:ny, nd:nd + nu],
                D[ny:, :nd], D[ny:, nd:nd + nu])

    def to_dict(self) -> dict:
        return dict(states=list(self.sys.state_labels), disturbances=list(self.disturbances),
                    controls=list(self.controls), measurements=list(self.measurements),
                    performance=list(self.performance))


def locked_stiffness(chain, locked_columns) -> np.ndarray:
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


def _parse_actuators(model: Model, actuators):
    if isinstance(actuators, str):
        if actuators == "joints":
            return prismatic_actuators(model.platform)
        if actuators == "points":
            from vibmodel.presets.paper import paper_points
            A1 = paper_points(1.0)[0][0]
            l = float(np.linalg.norm(model.platform.chains[0].joints[0].at)) / float(np.linalg.norm(A1))
            return paper_point_actuators(l)
        raise InputError("actuators", f"must be 'joints', 'points' or a list of actuators, got {actuators!r}")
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


def _disturbances(model: Model, disturbances):
    if isinstance(disturbances, str) and disturbances == "paper-points":
        from vibmodel.presets.paper import paper_points
        l = 2 * float(model.platform.chains[0].joints[0].at[0]) if model.platform.chains else 0.2
        return input_matrix(model, paper_point_loads(l))
    return input_matrix(model, disturbances)


def plant(model: Model, actuators="joints", sensors=("joint_rate",), disturbances="paper-points",
          performance=("displacement",), damping=None, points: Sequence[PointOutput] = ()) -> Plant:
    r"""Build the controlled plant (see the module docstring for the equations).

    Parameters
    ----------
    model : Model
        From ``Platform.model()``. Actuated chains must be elastic.
    actuators : "joints", "points" or sequence of JointActuator / PointActuator
        ``"joints"``: a free force actuator in every prismatic joint of the elastic chains;
        ``"points"``: the six point forces of :func:`paper_point_actuators`.
    sensors : sequence of str
        Among :data:`SENSOR_KINDS`; each gives one measured output per actuator of matching kind.
    disturbances : "paper-points", "wrench" or sequence of PointLoad
        ``"paper-points"``: the paper's ``F1 F2 F3`` (eq. 27), N.
    performance : sequence of str
        Among :data:`PERFORMANCE_KINDS`; ``"points"`` uses ``points``.
    damping : None, float, …
        Structural damping of the open loop (as in :func:`vibmodel.statespace.statespace`; modal
        damping refers to the modes with every actuator force zero).

    Returns
    -------
    Plant
    """
    if not isinstance(model, Model):
        raise InputError("model", f"must be a vibmodel Model, got {type(model).__name__}")
    acts = _parse_actuators(model, actuators)
    sensors = [sensors] if isinstance(sensors, str) else list(sensors)
    for i, s in enumerate(sensors):
        if s not in SENSOR_KINDS:
            raise InputError(f"sensors[{i}]", f"unknown sensor {s!r}; expected one of {list(SENSOR_KINDS)}")
    performance = [performance] if isinstance(performance, str) else list(performance)
    for i, s in enumerate(performance):
        if s not in PERFORMANCE_KINDS:
            raise InputError(f"performance[{i}]", f"unknown performance output {s!r}; expected one of {list(PERFORMANCE_KINDS)}")
    plat = model.platform
    n = model.dof
    Ur = np.asarray(model.U)
    M = model.mass
    Cs = damping_matrix(model, damping)
    Bw, dnames, _ = _disturbances(model, disturbances)
    nd = Bw.shape[1]

    # --- joint actuators, grouped by chain --------------------------------------------------
    jacts = [(i, a) for i, a in enumerate(acts) if isinstance(a, JointActuator)]
    pacts = [(i, a) for i, a in enumerate(acts) if isinstance(a, PointActuator)]
    nu = len(acts)
    cols = {}
    for i, a in jacts:
        for name, v in (("stiffness", a.stiffness), ("damping", a.damping)):
            if not np.isfinite(v) or v < 0:
                raise InputError(f"actuators.{a.label}.{name}", f"must be finite and >= 0, got {v}")
        ci, col = joint_column(plat, a)
        if plat.chains[ci].rigid:
            raise InputError(f"actuators.{a.label}.chain", f"chain {plat.chains[ci].name!r} is rigid: an actuator needs an elastic chain")
        if (ci, col) in cols.values():
            raise InputError(f"actuators.{a.label}", "another actuator already drives this joint coordinate")
        cols[i] = (ci, col)
    na = len(jacts)
    # global index of each joint actuator among ξ_a
    K_total = np.zeros((6, 6))
    P = np.zeros((na, 6))          # rows U_aᵀ K_f
    Hm = np.zeros((na, na))        # U_aᵀ K_f U_a + diag(k_a), block diagonal per chain
    Fk = np.zeros((6, na))         # columns K_f U_a (wrench w per unit ξ_a, with sign −)
    kdiag = np.zeros(na)
    cdiag = np.zeros(na)
    by_chain = {}
    for k, (i, a) in enumerate(jacts):
        by_chain.setdefault(cols[i][0], []).append((k, cols[i][1]))
        kdiag[k], cdiag[k] = a.stiffness, a.damping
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
    Hm = 0.5 * (Hm + Hm.T)

    # --- descriptor form  E ż = A z + B [d; u],  z = [q, v, ξ_a] ----------------------------
    Kq = Ur.T @ K_total @ Ur
    Kq = 0.5 * (Kq + Kq.T)
    Bd_q = Ur.T @ ETA @ Bw
    Bu_q = np.zeros((n, nu))
    Bu_xi = np.zeros((na, nu))
    for k, (i, a) in enumerate(jacts):
        Bu_xi[k, i] = 1.0
    for i, a in pacts:
        Bu_q[:, i] = Ur.T @ ETA @ a.wrench()
    Z = np.zeros
    Az = np.block([[Z((n, n)), np.eye(n), Z((n, na))],
                   [-Kq, -Cs, Ur.T @ Fk],
                   [P @ Ur, Z((na, n)), -Hm]])
    Bz = np.block([[Z((n, nd)), Z((n, nu))], [Bd_q, Bu_q], [Z((na, nd)), Bu_xi]])
    dyn = [2 * n + k for k in range(na) if cdiag[k] > 0]
    sta = [2 * n + k for k in range(na) if cdiag[k] == 0]
    di = list(range(2 * n)) + dyn
    Edyn = sla.block_diag(np.eye(n), M, np.diag(cdiag[[k - 2 * n for k in dyn]]))
    # eliminate the static coordinates: ξ_s = X z_d + Y w  (w = [d; u])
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
        X, Y = np.zeros((0, len(di))), np.zeros((0, nd + nu))
    Ared = Az[np.ix_(di, di)] + Az[np.ix_(di, sta)] @ X
    Bred = Bz[di] + Az[np.ix_(di, sta)] @ Y
    cho_rows = np.linalg.solve(Edyn, np.hstack([Ared, Bred]))
    A = cho_rows[:, :len(di)]
    B = cho_rows[:, len(di):]
    nx = len(di)
    # helpers: each quantity as (C row on x, D row on [d; u])
    def z_rows(idx):
        """Rows of z (state or static ξ) as affine maps of (x, w)."""
        Cr, Dr = [], []
        for j in idx:
            if j in di:
                e = np.zeros(nx); e[di.index(j)] = 1.0
                Cr.append(e); Dr.append(np.zeros(nd + nu))
            else:
                s = sta.index(j)
                Cr.append(X[s]); Dr.append(Y[s])
        return np.array(Cr).reshape(-1, nx), np.array(Dr).reshape(-1, nd + nu)

    def zdot_rows(idx):
        """Time derivative of z rows at frozen inputs (ż_d = A x + B w; ξ̇_s = X ż_d)."""
        Cr, Dr = [], []
        for j in idx:
            if j in di:
                r = di.index(j)
                Cr.append(A[r]); Dr.append(B[r])
            else:
                s = sta.index(j)
                Cr.append(X[s] @ A); Dr.append(X[s] @ B)
        return np.array(Cr).reshape(-1, nx), np.array(Dr).reshape(-1, nd + nu)

    Cq, Dq = z_rows(range(n))
    Cv, Dv = z_rows(range(n, 2 * n))
    Ca, Da = zdot_rows(range(n, 2 * n))
    rows_C, rows_D, names = [], [], []

    def add(Cm, Dm, labels):
        rows_C.append(np.atleast_2d(Cm)); rows_D.append(np.atleast_2d(Dm)); names.extend(labels)

    meas = []
    for s in sensors:
        for k, (i, a) in enumerate(jacts):
            j = 2 * n + k
            if s == "joint":
                c, d = z_rows([j]); add(c, d, [f"xi_{a.label}"])
            elif s == "joint_rate":
                c, d = zdot_rows([j]); add(c, d, [f"xi_{a.label}_dot"])
            elif s == "force":
                # f = U_aᵀ w = P Δ − (H − k) ξ_a   (from w = K_f (Δ − U_a ξ_a))
                Hk = Hm[k] - np.eye(na)[k] * kdiag[k]
                cx = P[k] @ Ur @ Cq - Hk @ z_rows(range(2 * n, 2 * n + na))[0]
                dx = P[k] @ Ur @ Dq - Hk @ z_rows(range(2 * n, 2 * n + na))[1]
                add(cx, dx, [f"f_{a.label}"])
        for i, a in pacts:
            r = a.point_map() @ Ur
            if s == "point":
                add(r @ Cq, r @ Dq, [f"x_{a.label}"])
            elif s == "point_rate":
                add(r @ Cv, r @ Dv, [f"v_{a.label}"])
            elif s == "point_acceleration":
                add(r @ Ca, r @ Da, [f"a_{a.label}"])
            elif s == "force":
                e = np.zeros(nd + nu); e[nd + i] = 1.0
                add(np.zeros(nx), e, [f"f_{a.label}"])
    for s in sensors:
        if s in ("platform_point", "platform_point_rate"):
            if not points:
                raise InputError("points", f"sensor {s!r} needs at least one PointOutput in points")
            for p in points:
                T = np.hstack([-skew(np.asarray(p.point, dtype=float)), np.eye(3)]) @ Ur
                if s == "platform_point":
                    add(T @ Cq, T @ Dq, [f"s_{p.name}_d{ax}" for ax in "XYZ"])
                else:
                    add(T @ Cv, T @ Dv, [f"s_{p.name}_v{ax}" for ax in "XYZ"])
    meas = list(names)
    if not meas:
        raise InputError("sensors", "the sensors give no measured output for these actuators")
    for s in performance:
        if s == "displacement":
            add(Ur @ Cq, Ur @ Dq, list(DELTA_LABELS))
        elif s == "rate":
            add(Ur @ Cv, Ur @ Dv, [f"{x}_dot" for x in DELTA_LABELS])
        elif s == "points":
            if not points:
                raise InputError("points", "performance 'points' needs at least one PointOutput")
            for p in points:
                T = np.hstack([-skew(np.asarray(p.point, dtype=float)), np.eye(3)]) @ Ur
                add(T @ Cq, T @ Dq, [f"{p.name}_d{ax}" for ax in "XYZ"])
    perf = names[len(meas):]
    if len(set(names)) != len(names):
        raise InputError("sensors", f"duplicate output names {names}")
    states = list(model.coordinates) + [f"{c}_dot" for c in model.coordinates] + \
        [f"xi_{jacts[k - 2 * n][1].label}" for k in dyn]
    controls = [f"u_{a.label}" for a in acts]
    sys = control.ss(A, B, np.vstack(rows_C), np.vstack(rows_D), inputs=list(dnames) + controls,
                     outputs=names, states=states, name="plant")
    Hout = np.zeros((nu, nu))
    for k, (i, a) in enumerate(jacts):
        for k2, (i2, a2) in enumerate(jacts):
            if cdiag[k] == 0 and cdiag[k2] == 0:
                Hout[i, i2] = Hm[k, k2]
    return Plant(sys, tuple(dnames), tuple(controls), tuple(meas), tuple(perf), acts, Hout, model)


def paper_performance_points(l: float) -> tuple:
    """``PointOutput`` at the three attachment points ``A1 A2 A3`` (m) — platform motion in metres."""
    from vibmodel.presets.paper import paper_points
    return tuple(PointOutput(f"A{i + 1}", tuple(p[0])) for i, p in enumerate(paper_points(l)))
