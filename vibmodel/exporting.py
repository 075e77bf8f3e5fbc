"""A platform as an FMU, and an FMU under harmonic loads: the bridge between vibmodel and :mod:`fmu`.

:func:`build_platform_fmu` builds the state space of a platform, exports it with :func:`fmu.export`
(units and descriptions of the signals travel into the model description) and validates the result
with fmpy; :func:`simulate_fmu_loads` co-simulates any FMU in fmpy under :class:`vibmodel.system.Loads`.
The command line (``vibmodel fmu``, ``vibmodel simulate``), the examples and the tests use these.
"""
from __future__ import annotations

import contextlib
import io
import os
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any
from xml.sax.saxutils import quoteattr

import fmpy
import numpy as np
from fmpy.validation import validate_fmu

import fmu

from .errors import InputError
from .io import atomic_write_bytes
from .mechanics.platform import Model, Platform
from .mechanics.screws import WRENCH_LABELS
from .system import Loads, PointLoad, statespace
from .system.parametric import ParametricBuild, parametric_model

if TYPE_CHECKING:
    import control


def build_platform_fmu(platform: Platform, path: str | os.PathLike, fmi_version: int = 2, damping: Any = None,
                       inputs: str | Sequence[PointLoad] = "wrench",
                       outputs: Sequence[str] = ("displacement", "rate"),
                       parameters: Sequence[str] | None = None, model: Model | None = None) -> tuple[Path, control.StateSpace]:
    """Platform → state space → FMU at ``path``, validated by fmpy.

    Parameters
    ----------
    platform : Platform
    path : path-like
        Destination ``.fmu`` (written atomically; removed again if fmpy's validation fails).
    fmi_version : {2, 3}
    damping, inputs, outputs
        As :func:`vibmodel.system.statespace` takes them (``inputs``: ``"wrench"`` or point loads).
    parameters : sequence of str, optional
        Parameter paths (``body.mass``, ``chains[0].bars[*].section.circle``, ``damping.zeta``, …;
        :mod:`vibmodel.system.parametric`) to expose as tunable FMI parameters: the FMU then rebuilds
        its model from them (docs/fmu.md "Parametric FMUs"). ``None``: a plain FMU of fixed matrices.
    model : Model, optional
        ``platform.model()`` when the caller has it (the CLI, which consulted its verdict first).

    Returns
    -------
    (Path, control.StateSpace)
        The FMU's path and the state space it holds (units and descriptions travel into the FMU).
    """
    model = platform.model() if model is None else model
    sys_ = statespace(model, inputs=inputs, outputs=outputs, damping=damping)
    parametric = None if not parameters else fmu_parametric_model(
        parametric_model(platform, list(parameters), inputs=inputs, outputs=outputs, damping=damping))
    # units and descriptions travel with the system (sys_.signal_units / sys_.signal_descriptions)
    path = fmu.export(sys_, path, fmi_version=fmi_version, model_name=f"vibmodel {platform.name}",
                      description=f"{platform.name}; {model.situation}; {platform.reading} reading",
                      parametric=parametric)
    problems = validate_fmu(str(path))
    if problems:
        Path(path).unlink(missing_ok=True)
        raise InputError("fmu", "fmpy validation failed: " + "; ".join(problems))
    return Path(path), sys_


def platform_parameter_file(platform: Platform, parameters: Sequence[str], inputs: Any = "wrench",
                            outputs: Sequence[str] = ("displacement",), damping: Any = None
                            ) -> tuple[bytes, ParametricBuild, control.StateSpace]:
    """The parametric FMU's tape ``lti_param.bin`` of ``platform`` without an FMU around it.

    Parameters as :func:`build_platform_fmu` takes them. Returns ``(bytes, build, sys)``: the file the
    runtime (or its WebAssembly build, :func:`fmu.wasm_module`) loads, the CasADi build and the nominal
    state space it reproduces.
    """
    sys_ = statespace(platform.model(), inputs=inputs, outputs=outputs, damping=damping)
    build = parametric_model(platform, list(parameters), inputs=inputs, outputs=outputs, damping=damping)
    return fmu.parameter_file(sys_, fmu_parametric_model(build)), build, sys_


def fmu_parametric_model(build: ParametricBuild) -> fmu.ParametricModel:
    """The :class:`fmu.ParametricModel` of a :func:`vibmodel.system.parametric.parametric_model` build
    (the fmu package knows nothing of vibmodel: its parameters are copied field by field)."""
    params = tuple(fmu.Parameter(name=p.name, shape=p.shape, start=p.start, unit=p.unit, description=p.description,
                                 rule=p.rule) for p in build.parameters)
    return fmu.ParametricModel(function=build.function, parameters=params, check_labels=build.check_labels)


def gain_name(output: str, inp: str) -> str:
    """Name of the gain from the measurement ``inp`` to the force ``output``: ``D_c[<output>,<inp>]``
    (the .ssv parameter and the controller FMU's tunable parameter share it)."""
    return f"D_c[{output},{inp}]"


def _unit_tokens(unit: str | None) -> tuple[list[str], list[str]]:
    """Numerator and denominator tokens of an FMI unit string (``"m/s2"`` → ``(["m"], ["s2"])``)."""
    if not unit or unit == "1":
        return [], []
    num, _, den = unit.partition("/")
    return [t for t in num.split(".") if t != "1"], [t for t in den.split(".") if t] if den else []


def quotient_unit(unit: str | None, per: str | None) -> str:
    """The FMI unit string of ``unit / per`` (``"N"``, ``"m/s"`` → ``"N.s/m"``); ``"1"`` if dimensionless."""
    a_num, a_den = _unit_tokens(unit)
    b_num, b_den = _unit_tokens(per)
    num, den = a_num + b_den, a_den + b_num
    text = ".".join(num) or "1"
    return f"{text}/{'.'.join(den)}" if den else text


def static_gain_parametric(D: np.ndarray, inputs: Sequence[str], outputs: Sequence[str],
                           units: Mapping[str, str]) -> fmu.ParametricModel:
    """The static gain ``u = D y`` as a :class:`fmu.ParametricModel` with no modes (n = 0): one tunable
    scalar per entry, ``D_c[<output>,<input>]`` (:func:`gain_name`), unit output unit / input unit, rule
    ``finite``; the build's feedthrough ``D0`` is those parameters, row-major.

    ``D`` is ``len(outputs) x len(inputs)`` (SI: force per sensor unit); ``units`` maps signals to units.
    """
    import casadi

    D = np.asarray(D, dtype=float).reshape(len(outputs), len(inputs))
    nu, ny = len(inputs), len(outputs)     # of the FMU: inputs are the measurements, outputs the forces
    params = tuple(fmu.Parameter(name=gain_name(u, y), shape=(), start=(float(D[i, j]),),
                                 unit=quotient_unit(units.get(u) or None, units.get(y) or None),
                                 description=f"feedthrough gain from {y} to {u}", rule="finite")
                   for i, u in enumerate(outputs) for j, y in enumerate(inputs))
    p = casadi.SX.sym("p", ny * nu)
    zero = casadi.SX.zeros(1, 1)
    # casadi.reshape is column-major: its transpose puts p[i * nu + j] at (i, j)
    outs = {"M": casadi.SX(0, 0), "F": casadi.SX(0, 0), "G": casadi.SX(0, nu), "Cq": casadi.SX(ny, 0),
            "Cv": casadi.SX(ny, 0), "Ca": casadi.SX(ny, 0), "zeta": zero, "alpha": zero, "beta": zero,
            "checks": casadi.SX(0, 1), "D0": casadi.reshape(p, nu, ny).T}
    f = casadi.Function("static_gain", [p], list(outs.values()), ["p"], list(outs))
    return fmu.ParametricModel(function=f, parameters=params)


def fmu_parameters(fmu_path: str | os.PathLike) -> dict[str, Any]:
    """The FMU's tunable parameters, FMI variable name → model variable (empty for a plain FMU)."""
    md = fmpy.read_model_description(str(fmu_path))
    return {v.name: v for v in md.modelVariables if v.causality == "parameter"}


def parse_set_values(fmu_path: str | os.PathLike, assignments: Sequence[str]) -> dict[str, Any]:
    """``["NAME=VALUE", …]`` → fmpy ``start_values`` for the FMU's parameters.

    FMI 2 parameters are scalars (``body.inertia[1,2]=0.001``); an FMI 3 array parameter takes all its
    entries, row-major, separated by commas or spaces (``body.centre=0,0,0.01``). Raises
    :class:`InputError` naming ``--set`` for a malformed assignment, and naming the parameter when the
    FMU has no parameter of that name or the value is not a number (or not the right count of them).
    """
    known = fmu_parameters(fmu_path)
    out: dict[str, Any] = {}
    for text in assignments:
        name, sep, value = str(text).partition("=")
        name = name.strip()
        if not sep or not name:
            raise InputError("--set", f"expected NAME=VALUE, got {text!r}")
        if name not in known:
            tunable = sorted(k for k, v in known.items() if v.variability == "tunable")
            listed = ", ".join(tunable[:20]) or "none (a plain FMU: export it with vibmodel fmu --parameters)"
            raise InputError(name, f"the FMU has no parameter of that name; its tunable parameters: {listed}")
        shape = tuple(getattr(known[name], "shape", None) or ())
        try:
            numbers = [float(v) for v in value.replace(",", " ").split()]
        except ValueError:
            raise InputError(name, f"value must be a number, got {value!r}") from None
        size = int(np.prod(shape)) if shape else 1
        if len(numbers) != size:
            raise InputError(name, f"needs {size} number{'s' if size > 1 else ''}, got {value!r}")
        out[name] = numbers if shape else numbers[0]
    return out


def fmu_input_table(fmu_inputs: Sequence[str], loads: Loads, t: np.ndarray) -> np.ndarray:
    """Input values for an FMU whose inputs are point loads (``F1 F2 F3``) or the wrench (``F_X … M_Z``)."""
    names = list(fmu_inputs)
    if set(loads.input_names) <= set(names):
        return loads.evaluate(t, names)
    if set(names) <= set(WRENCH_LABELS) and loads.point_loads:
        u = loads.evaluate(t, [p.name for p in loads.point_loads])
        Bw = np.column_stack([p.wrench() for p in loads.point_loads])
        w = Bw @ u
        return np.array([w[WRENCH_LABELS.index(n)] for n in names])
    raise InputError("--loads", f"the loads act on {list(loads.input_names)}, the FMU's inputs are {names}")


def simulate_fmu_loads(fmu_path: str | os.PathLike, loads: Loads, t_end: float, step: float,
                       start_values: Mapping[str, Any] | None = None) -> np.ndarray:
    """Co-simulate the FMU in fmpy from rest under ``loads`` with communication step ``step`` (s).

    Inputs are sampled at the step starts and held over each step (fmpy's behaviour; the FMU's
    step is exact for such inputs). ``start_values`` sets parameters of a parametric FMU (FMI names,
    see :func:`parse_set_values`); the FMU's refusal of a value (an Error status) is raised as
    :class:`InputError` naming the parameters set, with the FMU's log message. Returns fmpy's
    structured result array.
    """
    if not (np.isfinite(t_end) and t_end > 0):
        raise InputError("--t-end", f"must be > 0, got {t_end}")
    if not (np.isfinite(step) and 0 < step <= t_end):
        raise InputError("--step", f"must be in (0, t-end], got {step}")
    md = fmpy.read_model_description(str(fmu_path))
    ins = [v.name for v in md.modelVariables if v.causality == "input"]
    outs = [v.name for v in md.modelVariables if v.causality == "output"]
    t = np.arange(int(round(t_end / step)) + 1) * step
    table = _input_array(ins, loads, t)
    # the FMU's log lines, caught from fmpy's default logger (it prints them): passing fmpy a
    # ``logger=`` would re-point its process-wide native logging proxy at a callback freed when the
    # call returns, and the next FMU that logs in this process would crash
    printed = io.StringIO()
    try:
        with contextlib.redirect_stdout(printed):
            return fmpy.simulate_fmu(str(fmu_path), start_time=0.0, stop_time=float(t[-1]), output_interval=step,
                                     input=table, output=outs, fmi_type="CoSimulation",
                                     start_values=dict(start_values or {}))
    except Exception as e:             # fmpy's FMICallException: the FMU answered Error
        if not start_values:
            raise
        raise _refusal(start_values, printed.getvalue(), e) from None


def _input_array(ins: Sequence[str], loads: Loads, t: np.ndarray) -> np.ndarray:
    """fmpy's structured input array: ``time`` and every input of the FMU sampled at ``t``."""
    u = fmu_input_table(ins, loads, t)
    table = np.zeros(t.size, dtype=[("time", np.float64)] + [(name, np.float64) for name in ins])
    table["time"] = t
    for name, row in zip(ins, u, strict=True):
        table[name] = row
    return table


def _refusal(start_values: Mapping[str, Any], log: str, error: Exception) -> InputError:
    """The :class:`InputError` of an FMU refusing parameter values: the values and its log messages."""
    names = ", ".join(f"{k} = {v!r}" for k, v in start_values.items())
    messages = [line.split("] ", 1)[-1] for line in log.splitlines() if line.startswith("[")]
    detail = "; ".join(m for m in messages if m) or str(error)
    return InputError("--set", f"the FMU refused the parameter values ({names}): {detail}")


# ------------------------------------------------------------------------------------ SSP
SSP_NAMESPACES = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
                  "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
                  "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
                  "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
SSV_NAME = "resources/design.ssv"


@dataclass(frozen=True)
class SSPParameter:
    """A number of the design, written into the SSP's parameter set (``.ssv``).

    Attributes
    ----------
    name : str
        Parameter name (a parameter connector of the SSP's system).
    value : float
    unit, per : str or None
        Its unit as ``unit`` divided by ``per``, both unit names the FMUs of the archive define
        (e.g. ``unit="N", per="m/s"`` for a damping gain in N·s/m); None: dimensionless.
    description : str
    """

    name: str
    value: float
    unit: str | None = None
    per: str | None = None
    description: str = ""


@dataclass(frozen=True)
class SSPArchive:
    """What :func:`write_ssp` wrote: the archive and the connections it made, by name."""

    path: Path
    connections: tuple[tuple[str, str, str, str], ...]
    unconnected_inputs: tuple[tuple[str, str], ...]


def _fmu_signals(fmu_path: Path) -> tuple[Any, list, list]:
    """Model description, Real inputs and Real outputs of an FMI 2 FMU."""
    md = fmpy.read_model_description(str(fmu_path))
    if not md.fmiVersion.startswith("2"):
        raise InputError("fmu", f"SSP components must be FMI 2 co-simulation FMUs (libcosim), "
                         f"{fmu_path.name} is FMI {md.fmiVersion}")
    real = [v for v in md.modelVariables if v.type == "Real"]
    return md, [v for v in real if v.causality == "input"], [v for v in real if v.causality == "output"]


def _unit_of(v: Any) -> str | None:
    return v.unit or (v.declaredType.unit if v.declaredType is not None else None)


def _unit_xml(name: str, exps: dict[str, float]) -> str:
    attrs = "".join(f' {k}="{int(e) if k in BASE_UNITS else repr(float(e))}"' for k, e in exps.items()
                    if (e != 0 if k in BASE_UNITS or k == "offset" else e != 1))
    return f'<ssc:Unit name={quoteattr(name)}><ssc:BaseUnit{attrs}/></ssc:Unit>'


def _base_exponents(md_list: Sequence[Any]) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for md in md_list:
        for u in md.unitDefinitions:
            b = u.baseUnit
            exps = {k: float(getattr(b, k, 0) or 0) for k in BASE_UNITS} if b is not None else {}
            exps["factor"] = float(getattr(b, "factor", 1.0) or 1.0) if b is not None else 1.0
            exps["offset"] = float(getattr(b, "offset", 0.0) or 0.0) if b is not None else 0.0
            out[u.name] = exps
    return out


def _parameter_unit(p: SSPParameter, units: dict[str, dict[str, float]]) -> tuple[str, dict[str, float]] | None:
    if p.unit is None and p.per is None:
        return None
    for u in (p.unit, p.per):
        if u is not None and u not in units:
            raise InputError(f"parameters.{p.name}", f"unit {u!r} is not defined by the FMUs ({sorted(units)})")
    num = units[p.unit] if p.unit else {k: 0.0 for k in BASE_UNITS} | {"factor": 1.0, "offset": 0.0}
    if p.per is None:
        return str(p.unit), num
    den = units[p.per]
    exps = {k: num[k] - den[k] for k in BASE_UNITS} | {"factor": num["factor"] / den["factor"], "offset": 0.0}
    per = f"({p.per})" if any(c in p.per for c in "./") else p.per
    return f"{p.unit or '1'}/{per}", exps


def _connections(signals: dict[str, tuple[list, list]]) -> tuple[list, list]:
    """Every input fed by the one output of another component with its name; the other inputs."""
    producers: dict[str, list[str]] = {}
    for comp, (_, outs) in signals.items():
        for v in outs:
            producers.setdefault(v.name, []).append(comp)
    conns, free = [], []
    for comp, (ins, _) in signals.items():
        for v in ins:
            src = [c for c in producers.get(v.name, []) if c != comp]
            if len(src) > 1:
                raise InputError("components", f"input {comp}.{v.name} has several sources: {src}")
            if src:
                conns.append((src[0], v.name, comp, v.name))
            else:
                free.append((comp, v.name))
    return conns, free


def ssd_text(name: str, signals: dict[str, tuple[list, list]], connections: Sequence[tuple[str, str, str, str]],
             units: dict[str, dict[str, float]], parameters: Sequence[SSPParameter], step: float | None,
             stop_time: float | None, description: str,
             bound: Mapping[str, Sequence[SSPParameter]] | None = None) -> str:
    """``SystemStructure.ssd`` (SSP 1.0): the components with their Real connectors, the connections by
    name, the system's parameter connectors bound to :data:`SSV_NAME`, units, default experiment.

    ``bound`` maps a component to the parameters that name one of its FMU's parameters: they become
    parameter connectors of the component, and the component binds :func:`component_ssv_name` (a parameter
    set of exactly those), so an SSP importer (libcosim) sets them before the FMU's initialisation."""
    ns = " ".join(f'xmlns:{k}="{v}"' for k, v in SSP_NAMESPACES.items())
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<ssd:SystemStructureDescription {ns} version="1.0" name={quoteattr(name)} '
             f'generationTool="vibmodel {_version()}" description={quoteattr(description)}>',
             f'  <ssd:System name={quoteattr(name)} description={quoteattr(description)}>']
    used: set = set()
    if parameters:
        lines.append("    <ssd:Connectors>")
        lines += [_parameter_connector(p, units, 6) for p in parameters]
        lines += ["    </ssd:Connectors>", "    <ssd:ParameterBindings>",
                  f'      <ssd:ParameterBinding source="{SSV_NAME}"/>', "    </ssd:ParameterBindings>"]
    lines.append("    <ssd:Elements>")
    for comp, (ins, outs) in signals.items():
        lines += _component_xml(comp, ins, outs, (bound or {}).get(comp, ()), units, used)
    lines.append("    </ssd:Elements>")
    if connections:
        lines.append("    <ssd:Connections>")
        lines += [f'      <ssd:Connection startElement={quoteattr(a)} startConnector={quoteattr(b)} '
                  f'endElement={quoteattr(c)} endConnector={quoteattr(d)}/>' for a, b, c, d in connections]
        lines.append("    </ssd:Connections>")
    lines.append("  </ssd:System>")
    lines += _units_xml(used, parameters, units)
    lines += _experiment_xml(step, stop_time)
    lines.append("</ssd:SystemStructureDescription>")
    return "\n".join(lines) + "\n"


def _parameter_connector(p: SSPParameter, units: dict[str, dict[str, float]], indent: int) -> str:
    pu = _parameter_unit(p, units)
    unit = f" unit={quoteattr(pu[0])}" if pu else ""
    return (" " * indent + f'<ssd:Connector name={quoteattr(p.name)} kind="parameter" '
            f'description={quoteattr(p.description)}><ssc:Real{unit}/></ssd:Connector>')


def _component_xml(comp: str, ins: list, outs: list, mine: Sequence[SSPParameter], units: dict[str, dict[str, float]],
                   used: set) -> list[str]:
    """One ``<ssd:Component>``: its Real connectors (their units added to ``used``), and the parameter
    connectors and binding of the parameters ``mine`` of its FMU."""
    lines = [f'      <ssd:Component name={quoteattr(comp)} source="resources/{comp}.fmu" '
             'implementation="CoSimulation">', "        <ssd:Connectors>"]
    for kind, vs in (("input", ins), ("output", outs)):
        for v in vs:
            u = _unit_of(v)
            used.add(u)
            unit = f" unit={quoteattr(u)}" if u else ""
            lines.append(f'          <ssd:Connector name={quoteattr(v.name)} kind="{kind}"><ssc:Real{unit}/>'
                         "</ssd:Connector>")
    lines += [_parameter_connector(p, units, 10) for p in mine]
    lines.append("        </ssd:Connectors>")
    if mine:
        lines += ["        <ssd:ParameterBindings>",
                  f'          <ssd:ParameterBinding source={quoteattr(component_ssv_name(comp))}/>',
                  "        </ssd:ParameterBindings>"]
    return lines + ["      </ssd:Component>"]


def _units_xml(used: set, parameters: Sequence[SSPParameter], units: dict[str, dict[str, float]]) -> list[str]:
    """``<ssd:Units>``: the connectors' units, then the parameters' units not among them."""
    defs = [_unit_xml(u, units[u]) for u in sorted(x for x in used if x and x in units)]
    extra = {}
    for p in parameters:
        pu = _parameter_unit(p, units)
        if pu and pu[0] not in used:
            extra[pu[0]] = pu
    defs += [_unit_xml(*pu) for pu in extra.values()]
    return ["  <ssd:Units>"] + [f"    {d}" for d in defs] + ["  </ssd:Units>"] if defs else []


def _experiment_xml(step: float | None, stop_time: float | None) -> list[str]:
    if step is None and stop_time is None:
        return []
    stop = f" stopTime={quoteattr(repr(float(stop_time)))}" if stop_time is not None else ""
    lines = [f'  <ssd:DefaultExperiment startTime="0.0"{stop}>']
    if step is not None:   # libcosim reads its fixed step from this annotation
        lines += ['    <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm>'
                  f'<osp:FixedStepAlgorithm baseStepSize={quoteattr(repr(float(step)))}/></osp:Algorithm>'
                  "</ssc:Annotation></ssd:Annotations>"]
    return lines + ["  </ssd:DefaultExperiment>"]


def ssv_text(name: str, parameters: Sequence[SSPParameter], units: dict[str, dict[str, float]]) -> str:
    """The parameter set (``.ssv``, SSP 1.0) of ``parameters``, with its unit definitions."""
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<ssv:ParameterSet xmlns:ssv="{SSP_NAMESPACES["ssv"]}" xmlns:ssc="{SSP_NAMESPACES["ssc"]}" '
             f'version="1.0" name={quoteattr(name)} generationTool="vibmodel {_version()}">', "  <ssv:Parameters>"]
    defs = {}
    for p in parameters:
        if not np.isfinite(p.value):
            raise InputError(f"parameters.{p.name}", f"must be finite, got {p.value!r}")
        pu = _parameter_unit(p, units)
        unit = ""
        if pu:
            defs[pu[0]] = pu
            unit = f" unit={quoteattr(pu[0])}"
        lines.append(f'    <ssv:Parameter name={quoteattr(p.name)} description={quoteattr(p.description)}>'
                     f'<ssv:Real value="{float(p.value)!r}"{unit}/></ssv:Parameter>')
    lines.append("  </ssv:Parameters>")
    if defs:
        lines += ["  <ssv:Units>"] + [f"    {_unit_xml(*d)}" for d in defs.values()] + ["  </ssv:Units>"]
    lines.append("</ssv:ParameterSet>")
    return "\n".join(lines) + "\n"


def component_ssv_name(component: str) -> str:
    """Archive member of the parameter set a component binds: ``resources/<component>.ssv``."""
    return f"resources/{component}.ssv"


def _bound_parameters(mds: Mapping[str, Any], parameters: Sequence[SSPParameter]) -> dict[str, list[SSPParameter]]:
    """Component → the parameters whose name is a parameter of its FMU (FMI causality ``parameter``)."""
    out = {}
    for comp, md in mds.items():
        names = {v.name for v in md.modelVariables if v.causality == "parameter"}
        mine = [p for p in parameters if p.name in names]
        if mine:
            out[comp] = mine
    return out


def _version() -> str:
    try:
        return metadata.version("vibmodel")
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a bare source tree
        return "unknown"


def write_ssp(path: str | os.PathLike, components: Mapping[str, str | os.PathLike],
              parameters: Sequence[SSPParameter] = (), name: str = "closed_loop", step: float | None = None,
              stop_time: float | None = None, description: str = "") -> SSPArchive:
    """Package FMI 2 co-simulation FMUs as an SSP 1.0 archive (``.ssp``), connected by signal name.

    Every input of a component is connected to the output of the same name of another component
    (plant sensor outputs → controller inputs, controller forces → plant actuator inputs); inputs
    without such an output (the disturbances) stay unconnected component inputs, for the importer
    to drive. ``parameters`` become parameter connectors of the system, bound to the parameter set
    ``resources/design.ssv``. A parameter whose name is a parameter of a component's FMU (the tunable
    gains ``D_c[u,y]`` of a static controller FMU) is also a parameter connector of that component,
    which binds the parameter set ``resources/<component>.ssv`` of those values: an SSP importer sets
    them at initialisation, so changing them changes the FMU. The others only document the design.

    Parameters
    ----------
    path : path-like
        Destination ``.ssp`` (a zip: ``SystemStructure.ssd``, ``resources/<name>.fmu``,
        ``resources/design.ssv``); written atomically.
    components : mapping
        Component name → FMU file (FMI 2).
    parameters : sequence of SSPParameter
    name : str
        Name of the system.
    step, stop_time : float, optional
        Communication step and stop time of the default experiment (s); the step is also written
        as libcosim's fixed-step annotation, so ``CosimExecution.from_ssp_file`` needs no step.
    description : str

    Returns
    -------
    SSPArchive
    """
    path = Path(path)
    if path.suffix != ".ssp":
        raise InputError("--output", f"an SSP archive must end in .ssp (libcosim unpacks only those), got {path.name}")
    if step is not None and not (np.isfinite(step) and step > 0):
        raise InputError("--step", f"must be > 0, got {step}")
    paths = {c: Path(p) for c, p in components.items()}
    if "design" in paths:
        raise InputError("components", "a component must not be named 'design' (its parameter set would be "
                         f"{SSV_NAME}, the design's)")
    mds, signals = {}, {}
    for comp, p in paths.items():
        md, ins, outs = _fmu_signals(p)
        mds[comp] = md
        signals[comp] = (ins, outs)
    conns, free = _connections(signals)
    units = _base_exponents(list(mds.values()))
    bound = _bound_parameters(mds, parameters)
    members = {"SystemStructure.ssd": ssd_text(name, signals, conns, units, parameters, step, stop_time,
                                               description, bound).encode("utf-8")}
    if parameters:
        members[SSV_NAME] = ssv_text("design", parameters, units).encode("utf-8")
    for comp, mine in bound.items():
        members[component_ssv_name(comp)] = ssv_text(comp, mine, units).encode("utf-8")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for member, data in members.items():
            zf.writestr(member, data)
        for comp, p in paths.items():
            zf.write(p, f"resources/{comp}.fmu", compress_type=zipfile.ZIP_STORED)
    atomic_write_bytes(path, buf.getvalue())
    return SSPArchive(path, tuple(conns), tuple(free))
