"""Files of a strut design (SI units): the root-locus PNG, ``controller.npz``, the python-control closed loop.

The command that writes them with the report, the FMUs and the SSP archive is
``vibmodel damp FILE --structure iff|iff-hpf|dvf|inertial`` (:mod:`vibmodel.commands.damp_struts`).
"""
from __future__ import annotations

import io
from collections.abc import Sequence

import control
import numpy as np

from .iff import StrutDesign
from .struts import StrutPlant


def locus_png(d: StrutDesign, title: str) -> bytes:
    """The root locus of ``d`` as PNG bytes (chosen gain marked)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(6.4, 4.8))
    d.root_locus.plot(fig.gca(), title=title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def matrices(K: control.StateSpace) -> dict:
    """``A B C D`` of ``K`` as 2-D arrays (empty ones shaped)."""
    nx, ny, nu = K.nstates, K.ninputs, K.noutputs
    return dict(A=np.asarray(K.A, dtype=float).reshape(nx, nx), B=np.asarray(K.B, dtype=float).reshape(nx, ny),
                C=np.asarray(K.C, dtype=float).reshape(nu, nx), D=np.asarray(K.D, dtype=float).reshape(nu, ny))


def npz_bytes(K: control.StateSpace) -> bytes:
    """``controller.npz``: ``A B C D inputs outputs`` (and ``states`` for a closed loop)."""
    buf = io.BytesIO()
    arrays: dict[str, np.ndarray] = dict(matrices(K), inputs=np.array(K.input_labels), outputs=np.array(K.output_labels))
    if K.nstates:
        arrays["states"] = np.array(K.state_labels)
    np.savez(buf, **arrays)  # type: ignore[arg-type]
    return buf.getvalue()


def strut_closed_loop(plant: StrutPlant, controller: control.StateSpace,
                      inputs: Sequence[str] | None = None) -> control.StateSpace:
    """The closed loop by python-control's ``interconnect`` (signals joined by name): inputs ``inputs``
    (default the plant's disturbances), outputs the platform motion ``theta_X … delta_Z``, the forces
    ``u_*`` and the controller's measurements."""
    ins = list(plant.disturbances if inputs is None else inputs)
    P = plant.sys[list(controller.input_labels) + list(plant.performance), ins + list(plant.controls)]
    return control.interconnect([P, controller], inputs=ins,
                                outputs=list(plant.performance) + list(plant.controls) + list(controller.input_labels),
                                name="closed_loop")
