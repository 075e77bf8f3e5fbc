r"""Harmonic loads: per input, a constant plus a sum of sinusoids (the form of eq. 29).

An input ``u_i(t) = c_i + Σ_j A_ij sin(ω_ij t + φ_ij)`` (N or N·m; ω in 1/s, φ in rad). The inputs
are named like the inputs of :func:`vibmodel.system.statespace`: the wrench components
``F_X … M_Z`` or point loads (:class:`vibmodel.system.PointLoad`, eq. 27), whose definitions a
:class:`Loads` may carry in :attr:`Loads.point_loads`.

The paper's loads (eq. 29) and its seven load cases live with the rest of the paper's data in
:mod:`vibmodel.presets.paper` (``paper_loads``, ``paper_case``).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..mechanics.screws import WRENCH_LABELS
from .state_space import PointLoad

if TYPE_CHECKING:
    from matplotlib.axes import Axes


def finite_number(value: Any, path: str) -> float:
    """``value`` as a finite float; otherwise an :class:`InputError` naming ``path`` and the value."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(path, f"must be a number, got {value!r}") from None
    if not np.isfinite(v):
        raise InputError(path, f"must be finite, got {v}")
    return v


@dataclass(frozen=True)
class Sinusoid:
    """``A sin(ω t + φ)``.

    Attributes
    ----------
    amplitude : float
        ``A`` in the input's unit (N or N·m).
    omega : float
        Pulsation ``ω > 0``, 1/s.
    phase : float
        ``φ``, rad.
    """

    amplitude: float
    omega: float
    phase: float = 0.0

    def validated(self, path: str) -> Sinusoid:
        """A copy with floats; raises :class:`InputError` naming ``path`` on a bad field."""
        a = finite_number(self.amplitude, f"{path}.amplitude")
        w = finite_number(self.omega, f"{path}.omega")
        if w <= 0:
            raise InputError(f"{path}.omega", f"must be > 0 (use the constant term for ω = 0), got {w}")
        return Sinusoid(a, w, finite_number(self.phase, f"{path}.phase"))


@dataclass(frozen=True)
class InputLoad:
    """The load on one input: ``u(t) = constant + Σ sinusoids``.

    Attributes
    ----------
    name : str
        Input name (``F_X`` … ``M_Z`` or a point-load name such as ``F1``).
    constant : float
        Constant part (N or N·m).
    sinusoids : tuple of Sinusoid
    """

    name: str
    constant: float = 0.0
    sinusoids: tuple[Sinusoid, ...] = ()


@dataclass(frozen=True)
class Loads:
    """Loads on the inputs of a system: per input a constant plus sinusoids (eq. 29).

    Attributes
    ----------
    inputs : tuple of InputLoad
    name : str
    point_loads : tuple of PointLoad, optional
        Definitions of the point-load inputs (empty when every input is a wrench component).
    """

    inputs: tuple[InputLoad, ...]
    name: str = ""
    point_loads: tuple[PointLoad, ...] = ()

    def __post_init__(self) -> None:
        ins = tuple(self.inputs)
        if not ins:
            raise InputError("loads.inputs", "must name at least one input")
        clean, names = [], []
        for i, ld in enumerate(ins):
            path = f"loads.inputs[{i}]"
            if not isinstance(ld, InputLoad):
                raise InputError(path, f"must be an InputLoad, got {type(ld).__name__}")
            if not isinstance(ld.name, str) or not ld.name:
                raise InputError(f"{path}.name", f"must be a non-empty string, got {ld.name!r}")
            sins = tuple(
                (s if isinstance(s, Sinusoid) else Sinusoid(*s)).validated(f"{path}.sinusoids[{j}]")
                for j, s in enumerate(ld.sinusoids))
            clean.append(InputLoad(ld.name, finite_number(ld.constant, f"{path}.constant"), sins))
            names.append(ld.name)
        if len(set(names)) != len(names):
            raise InputError("loads.inputs", f"input names must be unique, got {names}")
        object.__setattr__(self, "inputs", tuple(clean))
        object.__setattr__(self, "point_loads", tuple(self.point_loads))
        known = {p.name for p in self.point_loads}
        for i, n in enumerate(names):
            if n not in known and n not in WRENCH_LABELS:
                raise InputError(f"loads.inputs[{i}].name",
                                 f"unknown signal {n!r}: not a wrench component {list(WRENCH_LABELS)} "
                                 f"nor a point load {sorted(known)}")

    @property
    def input_names(self) -> tuple:
        """Names of the loaded inputs."""
        return tuple(ld.name for ld in self.inputs)

    @property
    def frequencies(self) -> np.ndarray:
        """Distinct forcing pulsations (1/s), ascending."""
        return np.unique([s.omega for ld in self.inputs for s in ld.sinusoids])

    def system_inputs(self) -> str | list[PointLoad]:
        """The ``inputs`` argument of :func:`vibmodel.system.statespace` for these loads."""
        if self.point_loads:
            return list(self.point_loads)
        return "wrench"

    def matrix(self, input_names: Sequence[str]) -> tuple[np.ndarray, list[tuple[int, float, float, float]]]:
        """Loads aligned with a system's inputs.

        Parameters
        ----------
        input_names : sequence of str
            The system's input labels.

        Returns
        -------
        constants : ndarray (n_in,)
        terms : list of (input index, amplitude, omega, phase)

        Raises
        ------
        InputError
            If a loaded input is not an input of the system.
        """
        names = list(input_names)
        c = np.zeros(len(names))
        terms: list[tuple[int, float, float, float]] = []
        for i, ld in enumerate(self.inputs):
            if ld.name not in names:
                raise InputError(f"loads.inputs[{i}].name", f"unknown signal {ld.name!r}; the system's inputs are {names}")
            j = names.index(ld.name)
            c[j] += ld.constant
            terms.extend((j, s.amplitude, s.omega, s.phase) for s in ld.sinusoids)
        return c, terms

    def evaluate(self, t: ArrayLike, input_names: Sequence[str] | None = None) -> np.ndarray:
        """Input values ``u(t)``, shape (n_in, len(t)), rows in ``input_names`` order (default: own order)."""
        t = np.asarray(t, dtype=float)
        names = list(input_names) if input_names is not None else list(self.input_names)
        c, terms = self.matrix(names)
        u = np.repeat(c[:, None], t.size, axis=1)
        for j, a, w, ph in terms:
            u[j] += a * np.sin(w * t + ph)
        return u

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        return {
            "name": self.name,
            "inputs": [{"name": ld.name, "constant": ld.constant,
                        "sinusoids": [{"amplitude": s.amplitude, "omega": s.omega, "phase": s.phase}
                                      for s in ld.sinusoids]} for ld in self.inputs],
            "point_loads": [{"name": p.name, "point": list(map(float, p.point)),
                             "direction": list(map(float, p.direction))} for p in self.point_loads],
        }

    def plot(self, t: ArrayLike, ax: Axes | None = None) -> Axes:
        """Plot the input time histories on ``t`` (s); returns the matplotlib Axes."""
        import matplotlib.pyplot as plt
        if ax is None:
            _, ax = plt.subplots()
        u = self.evaluate(t)
        for name, row in zip(self.input_names, u, strict=True):
            ax.plot(t, row, label=name)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("input (N, N·m)")
        ax.legend()
        ax.set_title(self.name)
        return ax
