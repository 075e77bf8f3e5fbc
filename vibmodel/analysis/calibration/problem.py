r"""The weighted least-squares problem of model updating: channels, weights, residuals and their Jacobian.

Residuals (docs/calibration.md, "Weighting"):

* FRF: ``r = (H_model − H_measured) / s_c(ω)`` at every frequency and channel, its real and imaginary
  parts stacked; ``s_c(ω) = max(|H_measured(ω)|, floor · P_u)``, ``P_u`` the largest measured magnitude of
  the channels of the same unit (``m/N``, ``rad/N.m``, …): a relative error, so each point of each channel
  counts alike whatever its unit and level (homoscedastic for noise proportional to the response), the
  floor keeping near-zero points (anti-resonances, channels decoupled by symmetry) from dominating.
* Natural frequencies: ``r = w_m (ω_model − ω_measured) / ω_measured`` for each measured mode, paired with
  a model mode by MAC of the given shape components (Hungarian assignment), or by frequency when no shape
  is given.

Parameters are scaled: ``u = p / s`` with ``s`` the start value's magnitude (1 where it is 0).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from ...errors import InputError, quote
from ...mechanics.screws import DELTA_LABELS, WRENCH_LABELS
from ...system.parametric import parametric_model
from ..transfer import frf as numeric_frf
from .data import MeasuredFRF, MeasuredModes, channel_unit
from .model import ModalState, derivative_function, frequencies_and_jacobian, frf_and_jacobian, modal_state

#: the output groups tried first (motions), then all (joint motions, chain wrenches)
_MOTIONS = ("displacement", "rate", "acceleration")
_ALL = _MOTIONS + ("joints", "chain_wrenches")
#: the floor of the FRF weights, relative to each channel's largest measured magnitude
DEFAULT_FLOOR = 1e-3


def scalar_names(build: Any) -> list[str]:
    """One name per scalar of ``p``: the path, with ``[k]`` (vectors) or ``[i,j]`` (3×3) for entries."""
    names = []
    for info in build.parameters:
        if not info.shape:
            names.append(info.name)
        elif len(info.shape) == 1:
            names += [f"{info.name}[{k}]" for k in range(info.shape[0])]
        else:
            names += [f"{info.name}[{i},{j}]" for i in range(info.shape[0]) for j in range(info.shape[1])]
    return names


def build_for(platform: Any, paths: Sequence[str], channels: Sequence[tuple[str, str]], damping: Any) -> Any:
    """The parametric build holding every output of ``channels`` (motions, else every group)."""
    for i, (_, inp) in enumerate(channels):
        if inp not in WRENCH_LABELS:
            raise InputError("measured", f"channel {channels[i][0]}/{inp}: unknown input {inp!r}; the calibration "
                                         f"takes the wrench inputs {list(WRENCH_LABELS)}")
    build = parametric_model(platform, paths, outputs=_MOTIONS, damping=damping)
    if any(o not in build.output_names for o, _ in channels):
        build = parametric_model(platform, paths, outputs=_ALL, damping=damping)
    for o, name in channels:
        if o not in build.output_names:
            raise InputError("measured", f"channel {o}/{name}: unknown output {o!r}; expected a model signal such as "
                                         f"{list(build.output_names[:18])}")
    return build


def _pair(omega_model: np.ndarray, shapes_model: np.ndarray | None, modes: MeasuredModes) -> np.ndarray:
    """Model mode index of each measured mode: MAC with the shape components, else nearest in log frequency."""
    if shapes_model is not None and modes.shapes.size:
        psi = modes.shapes                                                      # (m, s)
        num = (psi @ shapes_model) ** 2                                         # (m, n)
        den = np.sum(psi**2, axis=1)[:, None] * np.sum(shapes_model**2, axis=0)[None, :]
        cost = -num / np.where(den > 0, den, 1.0)
    else:
        cost = np.abs(np.log(modes.omega[:, None] / omega_model[None, :]))
    rows, cols = linear_sum_assignment(cost)
    out = np.empty(modes.omega.size, dtype=int)
    out[rows] = cols
    return out


@dataclass
class Problem:
    """The least-squares problem: ``residual(u)`` and ``jacobian(u)`` in scaled parameters ``u = p / scale``.

    Build with :func:`make_problem`; one model evaluation is cached per ``u`` (the solver asks for the
    residual and the Jacobian at the same point). Not frozen for that cache and the evaluation count;
    :meth:`with_data` gives a new problem rather than changing this one's data.
    """

    build: Any
    function: Any
    names: list[str]
    scale: np.ndarray
    frf: MeasuredFRF | None
    out_idx: np.ndarray
    in_idx: np.ndarray
    weight: np.ndarray            # (f, c) 1 / s_c(ω)
    modes: MeasuredModes | None
    mode_weight: float
    shape_rows: np.ndarray        # rows of the displacement outputs of the modes' shape components
    evaluations: int = 0
    _cache: tuple | None = None

    @property
    def n_residuals(self) -> int:
        """Number of real residuals."""
        n = 0 if self.frf is None else 2 * self.frf.H.size
        return n + (0 if self.modes is None else self.modes.omega.size)

    def state(self, u: np.ndarray) -> tuple[ModalState, np.ndarray | None, np.ndarray | None]:
        """The modal state, model FRF and its Jacobian (w.r.t. ``p``) at ``u``."""
        key = np.asarray(u, dtype=float).tobytes()
        if self._cache is None or self._cache[0] != key:
            st = modal_state(self.function, self.scale * np.asarray(u, dtype=float), self.build.check_labels)
            H = dH = None
            if self.frf is not None:
                H, dH = frf_and_jacobian(st, self.frf.omega, self.out_idx, self.in_idx)
            self.evaluations += 1
            self._cache = (key, st, H, dH)
        return self._cache[1], self._cache[2], self._cache[3]

    def with_data(self, frf: MeasuredFRF, floor: float = DEFAULT_FLOOR) -> Problem:
        """The same model and parameters against other measured FRFs on the same channels (a new problem;
        the CasADi build is shared, not redone)."""
        if self.frf is None or tuple(frf.channels) != tuple(self.frf.channels):
            raise InputError("measured", "with_data needs the channels of the original data, in order")
        return replace(self, frf=frf, weight=_weights(frf.H, floor, frf.channels), evaluations=0, _cache=None)

    def model_frf(self, p: np.ndarray) -> np.ndarray:
        """The model's FRF on the measured channels at the physical parameters ``p`` (no derivative)."""
        assert self.frf is not None
        st = modal_state(self.function, np.asarray(p, dtype=float), self.build.check_labels)
        return frf_and_jacobian(st, self.frf.omega, self.out_idx, self.in_idx, jacobian=False)[0]

    def _mode_parts(self, st: ModalState) -> tuple[np.ndarray, np.ndarray]:
        assert self.modes is not None
        w, dw = frequencies_and_jacobian(st)
        shapes = None
        if self.shape_rows.size:
            shapes = st.values["Cq"][self.shape_rows] @ st.phi
        k = _pair(w, shapes, self.modes)
        wm = self.modes.omega
        return self.mode_weight * (w[k] - wm) / wm, self.mode_weight * dw[k] / wm[:, None]

    def residual(self, u: np.ndarray) -> np.ndarray:
        """The stacked real residuals at ``u`` (module documentation)."""
        st, H, _ = self.state(u)
        parts = []
        if self.frf is not None:
            assert H is not None
            e = (H - self.frf.H) * self.weight
            parts += [e.real.ravel(), e.imag.ravel()]
        if self.modes is not None:
            parts.append(self._mode_parts(st)[0])
        return np.concatenate(parts)

    def jacobian(self, u: np.ndarray) -> np.ndarray:
        """``∂r/∂u`` (n_residuals × n_p): CasADi derivatives of the build, closed-form ones after."""
        st, _, dH = self.state(u)
        parts = []
        if self.frf is not None:
            assert dH is not None
            e = dH * self.weight[:, :, None]
            parts += [e.real.reshape(-1, e.shape[2]), e.imag.reshape(-1, e.shape[2])]
        if self.modes is not None:
            parts.append(self._mode_parts(st)[1])
        return np.vstack(parts) * self.scale[None, :]


def check_build(platform: Any, prob: Problem, damping: Any, points: int = 16) -> None:
    """Refuse a platform whose FRF the parametric build does not reproduce (at the file's values, on up to
    ``points`` measured frequencies, to 1e-3 of each channel's peak) — e.g. joint dampers, which make the
    damping non-classical and are not in the build's contract."""
    if prob.frf is None:
        return
    w = prob.frf.omega[np.unique(np.linspace(0, prob.frf.omega.size - 1, points).astype(int))]
    w = w[w > 0]
    groups = _ALL if len(prob.build.output_names) > 3 * len(DELTA_LABELS) else _MOTIONS
    ref, outs, ins = numeric_frf(platform.model(), w, outputs=groups, damping=damping)
    what = ("the differentiable build does not reproduce this platform's FRF (joint springs and dampers are not "
            "in it yet)")
    try:
        st = modal_state(prob.function, prob.build.start(), prob.build.check_labels)
    except InputError:
        raise InputError("FILE", what) from None
    mine, _ = frf_and_jacobian(st, w, prob.out_idx, prob.in_idx, jacobian=False)
    peak = np.abs(ref).max(axis=0)                   # (outputs, inputs)
    family: dict = {}                                # a channel's unit → the largest peak of that unit
    for a, o in enumerate(outs):
        for b, i in enumerate(ins):
            u = channel_unit(o, i) or f"{o}/{i}"
            family[u] = max(family.get(u, 0.0), float(peak[a, b]))
    for c, (o, i) in enumerate(prob.frf.channels):
        r = ref[:, outs.index(o), ins.index(i)]
        # a channel decoupled by symmetry is rounding noise on both sides: judged against its unit's largest
        scale = max(float(np.max(np.abs(r))), 1e-6 * family[channel_unit(o, i) or f"{o}/{i}"], 1e-300)
        if np.max(np.abs(mine[:, c] - r)) > 1e-3 * scale:
            raise InputError("FILE", f"channel {o}/{i}: {what}")


def _weights(H: np.ndarray, floor: float, channels: Sequence[tuple[str, str]]) -> np.ndarray:
    """``1 / max(|H|, floor · peak)``, ``peak`` the largest measured magnitude among the channels of the same
    unit (a channel decoupled by symmetry, all noise, then weighs like an absolute error at that level)."""
    mag = np.abs(H)
    top = mag.max(axis=0)
    for c in np.flatnonzero(~(top > 0)):
        o, i = channels[int(c)]
        raise InputError("measured", f"channel {o}/{i}: every value is zero")
    units = [channel_unit(o, i) or f"{o}/{i}" for o, i in channels]
    family = {u: max(t for v, t in zip(units, top, strict=True) if v == u) for u in units}
    ref = np.array([family[u] for u in units])
    return 1.0 / np.maximum(mag, floor * ref[None, :])


def _check_modes(modes: MeasuredModes, n: int) -> None:
    if modes.omega.size > n:
        raise InputError("modes", f"{modes.omega.size} measured modes, the model has {n}")
    if any(s not in DELTA_LABELS for s in modes.shape_signals):
        raise InputError("modes", "shape components must be displacement signals")


def start_values(build: Any, start: Mapping[str, Any] | None) -> np.ndarray:
    """The build's start values (the platform's), with the parameters of ``start`` (path → value(s)) replaced."""
    p0 = build.start()
    names = [i.name for i in build.parameters]
    for key, val in (start or {}).items():
        if key not in names:
            raise InputError("start", f"{quote(key)} is not one of the parameters {names}")
        k = names.index(key)
        lo, size = sum(i.size for i in build.parameters[:k]), build.parameters[k].size
        v = np.atleast_1d(np.asarray(val, dtype=float)).ravel()
        if v.size != size or not np.all(np.isfinite(v)):
            raise InputError(f"start.{key}", f"needs {size} finite number(s), got {val!r}")
        p0[lo: lo + size] = v
    return p0


def make_problem(platform: Any, frf: MeasuredFRF | None, paths: Sequence[str], damping: Any,
                 modes: MeasuredModes | None = None, mode_weight: float = 1.0, floor: float = DEFAULT_FLOOR,
                 start: Mapping[str, Any] | None = None) -> tuple[Problem, np.ndarray]:
    """The :class:`Problem` and the start ``u0`` (scaled; the platform's values, or ``start`` overriding)."""
    if frf is None and modes is None:
        raise InputError("measured", "no data: give measured FRFs, natural frequencies, or both")
    channels = list(frf.channels) if frf is not None else []
    build = build_for(platform, paths, channels, damping)
    p0 = start_values(build, start)
    scale = np.where(np.abs(p0) > 0, np.abs(p0), 1.0)
    out_names = list(build.output_names)
    out_idx = np.array([out_names.index(o) for o, _ in channels], dtype=int)
    in_idx = np.array([WRENCH_LABELS.index(i) for _, i in channels], dtype=int)
    weight = _weights(frf.H, floor, frf.channels) if frf is not None else np.zeros((0, 0))
    if modes is not None:
        _check_modes(modes, len(build.coordinates))
    rows = np.array([out_names.index(s) for s in (modes.shape_signals if modes else ())], dtype=int)
    prob = Problem(build, derivative_function(build), scalar_names(build), scale, frf, out_idx, in_idx, weight,
                   modes, float(mode_weight), rows)
    check_build(platform, prob, damping)
    return prob, p0 / scale
