r"""Forced responses: exact closed form by modal superposition, and time simulation through python-control.

:func:`closed_form` evaluates the exact modal response (:mod:`.modal_plan`: the loads' exponentials,
the modes' roots and the cancellation-free φ-function terms near resonance) on the modes of
:mod:`.modal`; :func:`simulate` runs ``control.forced_response`` on the same state space, the
reference. Both give a :class:`Response`.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from ..system import signal_units, statespace
from .modal import ModalSystem, forcing_phasors, input_phasors, modal_system, signal_index
from .modal_plan import (
    CHUNK,
    NEAR_RESONANCE,
    ModalPlan,
    Term,
    checked_times,
    evaluate_plan,
    modal_plan,
    modal_response,
    phi1,
    phi2,
)

if TYPE_CHECKING:
    from ..mechanics.platform import Model
    from ..system import Loads

#: the names importers take from here (the modal data and the plan live in their own modules)
__all__ = ["CHUNK", "NEAR_RESONANCE", "ModalPlan", "ModalSystem", "Response", "Term", "closed_form", "evaluate_plan",
           "forcing_phasors", "input_phasors", "modal_plan", "modal_response", "modal_system", "phi1", "phi2", "signal_index",
           "simulate"]


@dataclass(frozen=True)
class Response:
    """Time histories of a system's outputs.

    Attributes
    ----------
    t : ndarray (nt,)
        Times, s.
    outputs : ndarray (n_out, nt)
        Output values (units in ``units``).
    output_names : tuple of str
    units : dict
        Unit of every output.
    states : ndarray (2n, nt) or None
        ``[q; q̇]``.
    method : str
        ``"closed form"`` or ``"forced_response"``.
    loads : Loads or None
    situation, reading : str
    """

    t: np.ndarray
    outputs: np.ndarray
    output_names: tuple
    units: dict = field(default_factory=dict)
    states: np.ndarray | None = None
    method: str = "closed form"
    loads: Any = None
    situation: str = ""
    reading: str = ""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.outputs[signal_index(name, self.output_names, "outputs")[0]]

    def to_dict(self, max_points: int | None = None) -> dict:
        """JSON-ready dictionary (optionally decimated to at most ``max_points`` samples)."""
        step = 1 if not max_points or self.t.size <= max_points else int(np.ceil(self.t.size / max_points))
        return {
            "method": self.method, "situation": self.situation, "reading": self.reading,
            "t": self.t[::step].tolist(),
            "outputs": {nm: self.outputs[i, ::step].tolist() for i, nm in enumerate(self.output_names)},
            "units": dict(self.units),
            "loads": self.loads.to_dict() if self.loads is not None else None,
        }

    def plot(self, signals: Sequence[str] | None = None, axes: Any = None, title: str | None = None) -> list:
        """Time histories grouped by unit (one Axes per unit); returns the list of Axes."""
        import matplotlib.pyplot as plt
        names = list(self.output_names) if signals is None else list(signals)
        idx = signal_index(names, self.output_names, "signals")
        groups: dict[str, list] = {}
        for nm, i in zip(names, idx, strict=True):
            groups.setdefault(self.units.get(nm, ""), []).append((nm, i))
        if axes is None:
            fig, axes = plt.subplots(len(groups), 1, sharex=True, figsize=(8, 2.6 * len(groups)), squeeze=False)
            axes = list(axes[:, 0])
        for ax, (unit, members) in zip(axes, groups.items(), strict=False):
            for nm, i in members:
                ax.plot(self.t, self.outputs[i], label=nm, lw=0.8)
            ax.set_ylabel(unit)
            ax.legend(loc="upper right", fontsize="small", ncol=3)
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("t (s)")
        axes[0].set_title(title or f"{self.situation} ({self.reading} reading, {self.method})")
        return axes


def _initial_modal(ms: ModalSystem, x0: Any) -> tuple[np.ndarray | None, np.ndarray | None]:
    if x0 is None:
        return None, None
    x0 = np.asarray(x0, dtype=float).ravel()
    if x0.size != 2 * ms.n:
        raise InputError("x0", f"needs {2 * ms.n} values (q then q_dot), got {x0.size}")
    PM = ms.shapes.T @ ms.mass
    return PM @ x0[:ms.n], PM @ x0[ms.n:]


def closed_form(model: Model, loads: Loads, t: Any, outputs: Sequence[str] = ("displacement",), damping: Any = None,
                x0: Any = None, points: Sequence = (), inputs: Any = None,
                modal: ModalSystem | None = None) -> Response:
    r"""Exact forced response by modal superposition (undamped or classically damped).

    Parameters
    ----------
    model : Model
    loads : vibmodel.system.Loads
        Constants and sinusoids per input (eq. 29).
    t : array_like
        Times ≥ 0 (s); any grid.
    outputs, damping, points : see :func:`vibmodel.system.statespace`
    x0 : array_like, optional
        Initial state ``[q; q̇]`` at ``t = 0`` (default: rest).
    inputs : "wrench" or sequence of PointLoad, optional
        Default: ``loads.system_inputs()``.
    modal : ModalSystem, optional
        Precomputed modal form (skips building the state space).

    Returns
    -------
    Response
    """
    ms = modal if modal is not None else modal_system(
        model, inputs=loads.system_inputs() if inputs is None else inputs, outputs=outputs,
        damping=damping, points=points)
    t = checked_times(t)
    e0, de0 = _initial_modal(ms, x0)
    rates = bool(np.any(ms.Cv))
    plan = modal_plan(ms, loads, float(t.max()), e0, de0)
    n, n_out = ms.n, ms.Cq.shape[0]
    # one row per output, then (with rates) the states q, q̇: all evaluated in the same pass
    Ceta, Cdeta = ms.Cq @ ms.shapes, ms.Cv @ ms.shapes
    if rates:
        zero = np.zeros_like(ms.shapes)
        Ceta, Cdeta = np.vstack([Ceta, ms.shapes, zero]), np.vstack([Cdeta, zero, ms.shapes])
    Y = Ceta @ plan.A + Cdeta @ plan.Ad
    if np.any(ms.D):
        _, V = input_phasors(ms, loads)
        Y[:n_out, :plan.n_forcing] += ms.D @ V
    out = evaluate_plan(plan.s, Y, t, [(Ceta[:, k], Cdeta[:, k] if rates else None, f) for k, f in plan.special])
    states = out[n_out:n_out + 2 * n] if rates else None
    return Response(t, out[:n_out], ms.output_names, signal_units(model, ms.sys), states, "closed form", loads,
                    ms.situation, ms.reading)


def simulate(model: Model, loads: Loads, t: Any, outputs: Sequence[str] = ("displacement",), damping: Any = None,
             x0: Any = None, points: Sequence = (), inputs: Any = None) -> Response:
    """Time simulation with ``control.forced_response`` (inputs linearly interpolated between samples).

    ``t`` must be an equally spaced grid starting at 0; the error with respect to the exact response
    is that of the piecewise-linear interpolation of the inputs, ``O(ω² h²)``.
    """
    import control  # deliberately lazy: python-control takes ~1 s to import (docs/architecture.md)
    sys = statespace(model, inputs=loads.system_inputs() if inputs is None else inputs, outputs=outputs,
                     damping=damping, points=points)
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 2:
        raise InputError("t", "needs at least two equally spaced times")
    X0 = np.zeros(sys.nstates) if x0 is None else np.asarray(x0, dtype=float)
    u = loads.evaluate(t, sys.input_labels)
    res = control.forced_response(sys, T=t, U=u, X0=X0)
    return Response(np.asarray(res.time), np.asarray(res.outputs).reshape(sys.noutputs, -1),
                    tuple(sys.output_labels), signal_units(model, sys), np.asarray(res.states), "forced_response",
                    loads, model.situation, model.platform.reading)
