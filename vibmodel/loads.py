r"""Load descriptions: per input, a constant plus a sum of sinusoids (eq. 29).

An input ``u_i(t) = c_i + Σ_j A_ij sin(ω_ij t + φ_ij)`` (N or N·m; ω in 1/s, φ in rad). The inputs
are named like the inputs of :func:`vibmodel.statespace.statespace`: the wrench components
``F_X … M_Z`` or point loads (the paper's ``F1``, ``F2``, ``F3`` at ``A1``, ``A2``, ``A3``, eq. 27),
whose definitions a :class:`Loads` may carry in :attr:`Loads.point_loads`.

The paper's seven load cases (Section 6.9, method.md §9) are available as :func:`paper_loads`; the
choice of geometry for the cases method.md does not spell out is documented in docs/responses.md.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .errors import InputError
from .mechanics.platform import WRENCH_LABELS

#: eq. 29 default data: amplitudes (N) and pulsations (1/s)
PAPER_F0 = (1.0, 2.0, 3.0)
PAPER_OMEGA = (20 * np.pi, 30 * np.pi, 40 * np.pi, 50 * np.pi)

#: geometry of the seven load cases: (l in m, (d1, d2, d3) in m, ω1..ω4 in 1/s).
#: Cases 1–4 are the paper's Section 6 cases (i)–(iv); 6 is case (i) with ω1 = … = ω4 = 20π; 7 is
#: l = 0.5, d = (0.03, 0.01, 0.02) (method.md §9). Case 5 is not given by method.md: we take
#: l = 0.2, d = (0.03, 0.02, 0.02), a diameter family of the paper's parameter studies (§10).
PAPER_LOAD_CASES = {
    1: dict(l=0.2, d=(0.01, 0.01, 0.01), omega=PAPER_OMEGA, source="Section 6 case (i)"),
    2: dict(l=0.5, d=(0.01, 0.01, 0.01), omega=PAPER_OMEGA, source="Section 6 case (ii)"),
    3: dict(l=0.2, d=(0.03, 0.01, 0.01), omega=PAPER_OMEGA, source="Section 6 case (iii)"),
    4: dict(l=0.2, d=(0.03, 0.01, 0.02), omega=PAPER_OMEGA, source="Section 6 case (iv)"),
    5: dict(l=0.2, d=(0.03, 0.02, 0.02), omega=PAPER_OMEGA,
            source="decision: d family (0.03, 0.02, 0.02) of Sections 6.6-6.8, l = 0.2"),
    6: dict(l=0.2, d=(0.01, 0.01, 0.01), omega=(20 * np.pi,) * 4, source="case (i), all ω = 20π"),
    7: dict(l=0.5, d=(0.03, 0.01, 0.02), omega=PAPER_OMEGA, source="l = 0.5, d = (0.03, 0.01, 0.02)"),
}


def _finite(value, path: str) -> float:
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

    def validated(self, path: str) -> "Sinusoid":
        """A copy with floats; raises :class:`InputError` naming ``path`` on a bad field."""
        a = _finite(self.amplitude, f"{path}.amplitude")
        w = _finite(self.omega, f"{path}.omega")
        if w <= 0:
            raise InputError(f"{path}.omega", f"must be > 0 (use the constant term for ω = 0), got {w}")
        return Sinusoid(a, w, _finite(self.phase, f"{path}.phase"))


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
    sinusoids: tuple = ()


@dataclass(frozen=True)
class Loads:
    """Loads on the inputs of a system: per input a constant plus sinusoids (eq. 29).

    Attributes
    ----------
    inputs : tuple of InputLoad
    name : str
    point_loads : tuple of vibmodel.statespace.PointLoad, optional
        Definitions of the point-load inputs (empty when every input is a wrench component).
    """

    inputs: tuple
    name: str = ""
    point_loads: tuple = ()

    def __post_init__(self):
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
            clean.append(InputLoad(ld.name, _finite(ld.constant, f"{path}.constant"), sins))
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

    def system_inputs(self):
        """The ``inputs`` argument of :func:`vibmodel.statespace.statespace` for these loads."""
        if self.point_loads:
            return list(self.point_loads)
        return "wrench"

    def matrix(self, input_names) -> tuple:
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
        terms = []
        for i, ld in enumerate(self.inputs):
            if ld.name not in names:
                raise InputError(f"loads.inputs[{i}].name", f"unknown signal {ld.name!r}; the system's inputs are {names}")
            j = names.index(ld.name)
            c[j] += ld.constant
            terms.extend((j, s.amplitude, s.omega, s.phase) for s in ld.sinusoids)
        return c, terms

    def evaluate(self, t, input_names=None) -> np.ndarray:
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

    def plot(self, t, ax=None):
        """Plot the input time histories on ``t`` (s); returns the matplotlib Axes."""
        import matplotlib.pyplot as plt
        if ax is None:
            _, ax = plt.subplots()
        u = self.evaluate(t)
        for name, row in zip(self.input_names, u):
            ax.plot(t, row, label=name)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("input (N, N·m)")
        ax.legend()
        ax.set_title(self.name)
        return ax


def eq29_loads(l: float, F0=PAPER_F0, omega=PAPER_OMEGA, name: str = "eq. 29") -> Loads:
    r"""The paper's loads (eq. 29) as point loads ``F1, F2, F3`` at ``A1, A2, A3`` (eq. 27).

    ``F1 = F01 sin ω1 t`` (X at A1), ``F2 = F02 (1 + sin ω2 t)`` (Y at A2),
    ``F3 = F03 (1 + sin ω3 t + sin ω4 t)`` (Z at A3).

    Parameters
    ----------
    l : float
        Characteristic length of the paper's platform, m (places A1, A2, A3).
    F0 : 3 floats
        ``F01, F02, F03`` in N.
    omega : 4 floats
        ``ω1 … ω4`` in 1/s.
    """
    from .statespace import paper_point_loads
    F0 = tuple(_finite(v, f"F0[{i}]") for i, v in enumerate(F0))
    if len(F0) != 3:
        raise InputError("F0", f"needs 3 values, got {len(F0)}")
    w = tuple(_finite(v, f"omega[{i}]") for i, v in enumerate(omega))
    if len(w) != 4:
        raise InputError("omega", f"needs 4 values, got {len(w)}")
    ins = (
        InputLoad("F1", 0.0, (Sinusoid(F0[0], w[0]),)),
        InputLoad("F2", F0[1], (Sinusoid(F0[1], w[1]),)),
        InputLoad("F3", F0[2], (Sinusoid(F0[2], w[2]), Sinusoid(F0[2], w[3]))),
    )
    return Loads(ins, name=name, point_loads=paper_point_loads(l))


@dataclass(frozen=True)
class PaperLoadCase:
    """One of the paper's seven forced-vibration cases (Section 6.9).

    Attributes
    ----------
    case : int
        1 … 7.
    l : float
        m.
    d : tuple
        Bar diameters of chains 1–3, m.
    loads : Loads
    source : str
        Where the geometry comes from (method.md or our documented decision).
    """

    case: int
    l: float
    d: tuple
    loads: Loads
    source: str = ""

    def platform(self, rigid_chain=None, reading: str = "consistent"):
        """The paper's platform of this case (``rigid_chain=1`` for situation (b))."""
        from .presets.paper import paper_platform
        return paper_platform(self.l, self.d, rigid_chain=rigid_chain, reading=reading)

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        return {"case": self.case, "l": self.l, "d": list(self.d), "source": self.source,
                "loads": self.loads.to_dict()}


def paper_case(case) -> PaperLoadCase:
    """The paper's load case ``case`` (1 … 7) with its geometry; see :data:`PAPER_LOAD_CASES`."""
    try:
        k = int(case)
    except (TypeError, ValueError):
        raise InputError("loads.case", f"must be an integer 1..7, got {case!r}") from None
    if k not in PAPER_LOAD_CASES or str(case).strip() != str(k):
        raise InputError("loads.case", f"unknown paper load case {case!r}; expected one of 1..7")
    spec = PAPER_LOAD_CASES[k]
    loads = eq29_loads(spec["l"], omega=spec["omega"], name=f"paper load case {k}")
    return PaperLoadCase(k, spec["l"], spec["d"], loads, spec["source"])


def paper_loads(case) -> Loads:
    """The loads (eq. 29) of the paper's load case ``case`` (1 … 7), as point loads F1, F2, F3."""
    return paper_case(case).loads


def parse_loads_spec(spec: str) -> PaperLoadCase:
    """Parse a CLI ``--loads`` value ``paper:N``."""
    if not isinstance(spec, str) or not spec.startswith("paper:"):
        raise InputError("--loads", f"expected 'paper:N' with N in 1..7, got {spec!r}")
    return paper_case(spec.split(":", 1)[1])
