"""Validated, immutable description of an LTI model to export (no FMI details)."""
from __future__ import annotations

import hashlib
import uuid
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ._param import ParamSpec
from ._units import derivative_unit, parse_unit


@dataclass(frozen=True)
class Variable:
    """One FMI variable of the exported model.

    ``kind`` is one of ``time``, ``input``, ``output``, ``state``, ``derivative``,
    ``start``; ``index`` is the position within its kind; ``vr`` the value reference.
    """

    name: str
    kind: str
    index: int
    vr: int
    unit: str | None
    description: str | None
    start: float | None = None


@dataclass(frozen=True)
class ModelSpec:
    """Everything the exporter needs, validated.

    Matrices are read-only float64 arrays; names are unique.
    """

    model_name: str
    model_identifier: str
    description: str | None
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    x0: np.ndarray
    variables: tuple[Variable, ...]
    token: bytes
    version: str = "1.0"
    param: ParamSpec | None = None   # tunable parameters (a parametric FMU), see fmu._param

    @property
    def nx(self) -> int:
        return self.A.shape[0]

    @property
    def nu(self) -> int:
        return self.B.shape[1]

    @property
    def ny(self) -> int:
        return self.C.shape[0]

    @property
    def guid(self) -> str:
        """The FMI 2 GUID / FMI 3 instantiation token, ``{8-4-4-4-12}``."""
        return "{" + str(uuid.UUID(bytes=self.token)) + "}"

    def of_kind(self, kind: str) -> tuple[Variable, ...]:
        return tuple(v for v in self.variables if v.kind == kind)

    def units(self) -> tuple[str, ...]:
        """Distinct units in order of first use (parameters and ``omega`` last)."""
        seen: dict[str, None] = {}
        units = [v.unit for v in self.variables] + [v.unit for v in (self.param.variables if self.param else ())]
        for u in units:
            if u is not None:
                seen.setdefault(u, None)
        return tuple(seen)


def _check_text(field: str, value: object) -> str:
    if not isinstance(value, str):
        raise ValueError(f"{field}: expected a string, got {type(value).__name__}")
    for ch in value:
        if (ord(ch) < 0x20 and ch not in "\t\n\r") or ch in "\ufffe\uffff":
            raise ValueError(f"{field}: contains the control character {ch!r}, which XML cannot carry")
    return value


def model_identifier_from(name: str) -> str:
    """A C identifier derived from a model name (used for binary file names)."""
    ident = "".join(ch if (ch.isascii() and (ch.isalnum() or ch == "_")) else "_" for ch in name)
    ident = ident.strip("_") or "LTI"
    if ident[0].isdigit():
        ident = "m_" + ident
    return ident[:64]


def _matrix(field: str, value: object, shape: tuple[int, int]) -> np.ndarray:
    arr = np.array(value, dtype=float, copy=True).reshape(shape)
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i, j = bad[0]
        raise ValueError(f"{field}: entry ({i}, {j}) is {arr[i, j]!r}; all entries must be finite")
    arr.setflags(write=False)
    return arr


def signal_info(sys: object) -> tuple[dict[str, str], dict[str, str]]:
    """Units and descriptions a system carries itself (the metadata protocol of :func:`fmu.export`).

    Any object may offer the optional attributes ``signal_units`` and ``signal_descriptions``:
    mappings from signal name (input, output or state label) to a unit string / a description.
    Missing attributes mean no metadata.
    """
    out: list[dict[str, str]] = []
    for attr in ("signal_units", "signal_descriptions"):
        value = getattr(sys, attr, None)
        if value is None:
            out.append({})
        elif isinstance(value, Mapping):
            out.append({str(k): v for k, v in value.items()})
        else:
            raise ValueError(f"sys.{attr}: expected a mapping of signal names, got {type(value).__name__}")
    return out[0], out[1]


def _system(sys: object) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    import control

    if not isinstance(sys, control.StateSpace):
        raise ValueError(f"sys: expected a control.StateSpace, got {type(sys).__name__}")
    if sys.dt not in (0, None):
        raise ValueError(f"sys.dt: only continuous-time systems can be exported (dt = {sys.dt!r})")
    nx, nu, ny = sys.nstates, sys.ninputs, sys.noutputs
    return (_matrix("sys.A", sys.A, (nx, nx)), _matrix("sys.B", sys.B, (nx, nu)),
            _matrix("sys.C", sys.C, (ny, nx)), _matrix("sys.D", sys.D, (ny, nu)))


def _labels(sys: object) -> tuple[list[str], list[str], list[str]]:
    return tuple(  # type: ignore[return-value]
        [_check_text(f"sys.{kind}_labels[{i}]", s) for i, s in enumerate(getattr(sys, f"{kind}_labels"))]
        for kind in ("input", "output", "state"))


def _start_vector(start_state: object, states: list[str]) -> np.ndarray:
    nx = len(states)
    if start_state is None:
        x0 = np.zeros(nx)
    elif isinstance(start_state, Mapping):
        unknown = sorted(set(start_state) - set(states))
        if unknown:
            raise ValueError(f"start_state: unknown state {unknown[0]!r}; states are {states}")
        x0 = np.array([float(start_state.get(s, 0.0)) for s in states])
    else:
        x0 = np.asarray(start_state, dtype=float).ravel()
        if x0.shape != (nx,):
            raise ValueError(f"start_state: expected {nx} values, got {x0.size}")
    if not np.all(np.isfinite(x0)):
        raise ValueError("start_state: all values must be finite")
    x0.setflags(write=False)
    return x0


def _metadata(sys: object, signals: list[str], units: Mapping[str, str] | None,
              descriptions: Mapping[str, str] | None) -> tuple[dict[str, str], dict[str, str]]:
    own_units, own_descriptions = signal_info(sys)
    known = set(signals)
    all_units = {k: v for k, v in own_units.items() if k in known} | dict(units or {})
    all_desc = {k: v for k, v in own_descriptions.items() if k in known} | dict(descriptions or {})
    for field, mapping in (("units", all_units), ("descriptions", all_desc)):
        unknown = sorted(set(mapping) - known, key=str)
        if unknown:
            raise ValueError(f"{field}: unknown signal {unknown[0]!r}; signals are {signals}")
    for name, u in all_units.items():
        try:
            parse_unit(u)
        except ValueError as exc:
            raise ValueError(f"units[{name!r}]: {exc}") from None
    for name, d in all_desc.items():
        _check_text(f"descriptions[{name!r}]", d)
    return all_units, all_desc


def _variables(inputs: list[str], outputs: list[str], states: list[str], units: dict[str, str],
               descriptions: dict[str, str], x0: np.ndarray) -> list[Variable]:
    variables: list[Variable] = [Variable("time", "time", 0, 0, "s", "Simulation time")]
    vr = 1
    # a state labelled like an input or output (y = x is common) is exposed as "x.<label>"
    io_names = set(inputs) | set(outputs)
    state_names = [f"x.{s}" if s in io_names else s for s in states]
    for kind, names, labels in (("input", inputs, inputs), ("output", outputs, outputs),
                                ("state", state_names, states)):
        for i, (name, label) in enumerate(zip(names, labels, strict=True)):
            start = 0.0 if kind == "input" else None
            text = descriptions.get(label) or (f"state {label}" if kind == "state" else f"{kind} {label}")
            variables.append(Variable(name, kind, i, vr, units.get(label), text, start))
            vr += 1
    for i, name in enumerate(states):
        u = units.get(name)
        variables.append(Variable(f"der({name})", "derivative", i, vr,
                                  derivative_unit(u) if u else None, f"time derivative of {name}"))
        vr += 1
    for i, name in enumerate(states):
        variables.append(Variable(f"x0_{name}", "start", i, vr, units.get(name),
                                  f"start value of {name}", float(x0[i])))
        vr += 1
    seen: dict[str, str] = {}
    for v in variables:
        if v.name in seen:
            raise ValueError(f"signal names: {v.name!r} is used twice ({seen[v.name]} and {v.kind}); "
                             "names of inputs, outputs, states (and der(...), x0_... derived from them) "
                             "must be unique")
        seen[v.name] = v.kind
    return variables


def build_spec(sys: object, fmi_version: int, model_name: str, start_state: object,
               units: Mapping[str, str] | None, descriptions: Mapping[str, str] | None,
               description: str | None, version: str = "1.0", salt: bytes = b"") -> ModelSpec:
    """Validate the public arguments of :func:`fmu.export` into a :class:`ModelSpec`.

    Units and descriptions come from ``sys`` (see :func:`signal_info`), overridden per signal by
    ``units`` and ``descriptions``.  Signals without a description get a generic one.  ``salt`` (the
    parametric model's file body) enters the token, so that the model files of two FMUs never mix.

    Raises
    ------
    ValueError
        Naming the offending argument or field.
    """
    A, B, C, D = _system(sys)
    inputs, outputs, states = _labels(sys)
    model_name = _check_text("model_name", model_name)
    if not model_name.strip():
        raise ValueError("model_name: must not be empty")
    if description is not None:
        _check_text("description", description)
    version = _check_text("version", version)
    x0 = _start_vector(start_state, states)
    signals = inputs + outputs + states
    all_units, all_desc = _metadata(sys, signals, units, descriptions)
    variables = _variables(inputs, outputs, states, all_units, all_desc, x0)
    digest = hashlib.sha256()
    parts = (str(fmi_version), model_name, description or "", version, repr(signals),
             repr(sorted(all_units.items())), repr(sorted(all_desc.items())))
    for part in parts:
        digest.update(part.encode("utf-8") + b"\0")
    for arr in (A, B, C, D, x0):
        digest.update(np.ascontiguousarray(arr).tobytes() + repr(arr.shape).encode())
    if salt:
        digest.update(b"parametric\0" + salt)
    token = uuid.UUID(bytes=digest.digest()[:16], version=4).bytes

    return ModelSpec(model_name=model_name, model_identifier=model_identifier_from(model_name),
                     description=description, A=A, B=B, C=C, D=D, x0=x0,
                     variables=tuple(variables), token=token, version=version)
