r"""Closed-loop assembly (numpy) of a :class:`~controllers.plant.Plant` and a controller.

With the plant ``ẋ = A x + B_d d + B_u u``, ``y = C_y x + D_yd d`` (measured, no feedthrough from
``u``), ``z = C_z x + D_zd d + D_zu u`` and the controller ``ẋ_c = A_c x_c + B_c y``,
``u = C_c x_c + D_c y``:

    A_cl = [[A + B_u D_c C_y, B_u C_c], [B_c C_y, A_c]],   B_cl = [[B_d + B_u D_c D_yd], [B_c D_yd]].
"""
from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np

from vibmodel.errors import InputError

from .plant import Plant


def split(plant: Plant, measurements: Sequence[str] | None = None) -> dict:
    """Plant matrices for the chosen ``measurements`` (default all): returns a dict of arrays."""
    s = plant.sys
    outs = list(s.output_labels)
    ins = list(s.input_labels)
    meas = list(plant.measurements if measurements is None else measurements)
    for m in meas:
        if m not in plant.measurements:
            raise InputError("measurements", f"unknown measurement {m!r}; the plant has {list(plant.measurements)}")
    iy = [outs.index(m) for m in meas]
    iz = [outs.index(m) for m in plant.performance]
    idd = [ins.index(d) for d in plant.disturbances]
    iu = [ins.index(u) for u in plant.controls]
    A, B, C, D = (np.asarray(x, dtype=float) for x in (s.A, s.B, s.C, s.D))
    out = dict(A=A, Bd=B[:, idd], Bu=B[:, iu], Cy=C[iy], Cz=C[iz], Dyd=D[np.ix_(iy, idd)],
               Dyu=D[np.ix_(iy, iu)], Dzd=D[np.ix_(iz, idd)], Dzu=D[np.ix_(iz, iu)], measurements=meas)
    if np.any(out["Dyu"] != 0):
        raise InputError("measurements", "a measured output has feedthrough from the actuator force; "
                         "use rates or point motions (e.g. 'joint_rate') for feedback")
    return out


def closed_loop_matrices(P: dict, Ac: np.ndarray, Bc: np.ndarray, Cc: np.ndarray, Dc: np.ndarray) -> tuple:
    """``(A_cl, B_cl, C_zcl, D_zcl, C_ucl, D_ucl)`` for plant dict ``P`` (see :func:`split`)."""
    A, Bd, Bu, Cy, Cz = P["A"], P["Bd"], P["Bu"], P["Cy"], P["Cz"]
    Dyd, Dzd, Dzu = P["Dyd"], P["Dzd"], P["Dzu"]
    Acl = np.block([[A + Bu @ Dc @ Cy, Bu @ Cc], [Bc @ Cy, Ac]])
    Bcl = np.vstack([Bd + Bu @ Dc @ Dyd, Bc @ Dyd])
    Cu = np.hstack([Dc @ Cy, Cc])
    Du = Dc @ Dyd
    Czcl = np.hstack([Cz, np.zeros((Cz.shape[0], Ac.shape[0]))]) + Dzu @ Cu
    Dzcl = Dzd + Dzu @ Du
    return Acl, Bcl, Czcl, Dzcl, Cu, Du


def closed_loop(plant: Plant, controller: control.StateSpace) -> control.StateSpace:
    """Named closed loop: inputs the disturbances, outputs the performance outputs, then the
    actuator forces ``u_*`` and the measurements; states the plant's then ``xc_*``."""
    meas = list(controller.input_labels)
    P = split(plant, meas)
    if list(controller.output_labels) != list(plant.controls):
        raise InputError("controller", f"outputs must be {list(plant.controls)}, got {list(controller.output_labels)}")
    Ac, Bc, Cc, Dc = (np.asarray(x, dtype=float).reshape(s) for x, s in (
        (controller.A, (controller.nstates, controller.nstates)), (controller.B, (controller.nstates, len(meas))),
        (controller.C, (len(plant.controls), controller.nstates)), (controller.D, (len(plant.controls), len(meas)))))
    Acl, Bcl, Czcl, Dzcl, Cu, Du = closed_loop_matrices(P, Ac, Bc, Cc, Dc)
    nx = P["A"].shape[0]
    Cy = np.hstack([P["Cy"], np.zeros((len(meas), Ac.shape[0]))])
    C = np.vstack([Czcl, Cu, Cy])
    D = np.vstack([Dzcl, Du, P["Dyd"]])
    states = list(plant.sys.state_labels) + [f"xc_{i}" for i in range(Ac.shape[0])]
    return control.ss(Acl, Bcl, C, D, inputs=list(plant.disturbances),
                      outputs=list(plant.performance) + list(plant.controls) + meas, states=states[:nx + Ac.shape[0]],
                      name="closed_loop")
