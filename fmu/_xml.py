"""modelDescription.xml (FMI 2.0 and 3.0) and buildDescription.xml generation.

Every string is escaped; numbers are written with ``repr`` (round-trip exact).
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from importlib import metadata

import numpy as np

from ._param import ParamSpec
from ._realize import KIND_DENSE, KIND_PAIR, Realisation
from ._runtime import source_files
from ._spec import ModelSpec, Variable
from ._units import QUANTITIES, parse_unit

LOG_CATEGORIES = (
    ("logStatusWarning", "Warnings (discarded steps, ignored input derivatives)"),
    ("logStatusError", "Errors (misuse of the FMI interface)"),
    ("logCalls", "Every FMI call"),
)


def generation_tool(runtime: str) -> str:
    """``generationTool``: the exporter, its distribution version and the runtime's source hash."""
    try:
        version = metadata.version("vibmodel")
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a source tree only
        version = "unknown"
    return f"vibmodel fmu exporter {version} (runtime {runtime})"


def _round2(x: float) -> float:
    """``x`` rounded to two significant digits (readable experiment settings)."""
    if x <= 0 or not math.isfinite(x):
        return x
    e = math.floor(math.log10(x)) - 1
    return float(round(x / 10.0 ** e) * 10.0 ** e)


def default_experiment(real: Realisation) -> tuple[float, float]:
    """``(stopTime, stepSize)`` in s from the model's time scales.

    Each eigenvalue λ ≠ 0 has the time scale ``2π/|λ|`` (a period for oscillatory modes); the stop
    time is five of the slowest, the step a twentieth of the fastest.  Without dynamics: 1 s, 1 ms.
    """
    rates = []
    for b in real.blocks:
        if b.kind == KIND_DENSE:
            lam = np.linalg.eigvals(np.reshape(b.params, (b.size, b.size)))
            rates += [abs(complex(v)) for v in lam]
        elif b.kind == KIND_PAIR:
            rates.append(math.hypot(b.params[0], b.params[2]))
        else:
            rates.append(abs(b.params[0]))
    rates = [r for r in rates if r > 0 and math.isfinite(r)]
    if not rates:
        return 1.0, 1e-3
    return _round2(5 * 2 * math.pi / min(rates)), _round2(2 * math.pi / max(rates) / 20)


def _default_experiment_line(real: Realisation) -> str:
    stop, step = default_experiment(real)
    return _element("DefaultExperiment", [("startTime", 0.0), ("stopTime", stop), ("stepSize", step)], 2)


def escape(text: str) -> str:
    """Escape a string for use inside a double-quoted XML attribute."""
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;").replace("'", "&apos;").replace("\n", "&#10;")
            .replace("\r", "&#13;").replace("\t", "&#9;"))


def _attrs(pairs: Iterable[tuple[str, object]]) -> str:
    out = []
    for key, value in pairs:
        if value is None:
            continue
        if isinstance(value, bool):
            value = "true" if value else "false"
        elif isinstance(value, float):
            value = repr(value)
        out.append(f'{key}="{escape(str(value))}"')
    return " ".join(out)


def _element(tag: str, pairs: Iterable[tuple[str, object]], indent: int, close: bool = True) -> str:
    text = _attrs(pairs)
    return " " * indent + f"<{tag}{' ' + text if text else ''}{'/' if close else ''}>"


def type_name(unit: str) -> str:
    """Name of the declared type used for variables in ``unit``."""
    return QUANTITIES.get(unit, unit)


def _dependencies(spec: ModelSpec, var: Variable, initial: bool) -> list[Variable]:
    """True structural dependencies of an unknown (from the sparsity of A, B, C, D)."""
    states = spec.of_kind("start" if initial else "state")
    inputs = spec.of_kind("input")
    if var.kind == "output":
        row_x, row_u = spec.C[var.index], spec.D[var.index]
    elif var.kind == "derivative":
        row_x, row_u = spec.A[var.index], spec.B[var.index]
    elif var.kind == "state":
        return [spec.of_kind("start")[var.index]]
    else:
        raise AssertionError(var.kind)
    deps = [states[j] for j in np.flatnonzero(row_x)] + [inputs[k] for k in np.flatnonzero(row_u)]
    return sorted(deps, key=lambda v: v.vr)


def _param_dependencies(spec: ModelSpec, var: Variable, initial: bool) -> list[int]:
    """Value references an unknown of a parametric FMU depends on: the structural sparsity of the
    Function's outputs (M⁻¹ is dense), and at initialisation every tunable parameter too."""
    ps = spec.param
    assert ps is not None
    n = ps.n
    states = spec.of_kind("start" if initial else "state")
    inputs = spec.of_kind("input")
    if var.kind == "state":
        return [spec.of_kind("start")[var.index].vr]
    kinematic = var.kind == "derivative" and var.index < n
    if kinematic:                                        # dq/dt = q_dot exactly
        deps = [states[n + var.index]]
    elif var.kind == "derivative":
        deps = list(states) + [u for u, g in zip(inputs, ps.g_cols, strict=True) if g]
    elif var.kind == "output":
        deps = _param_output_dependencies(ps, states, inputs, var.index)
    else:
        raise AssertionError(var.kind)
    vrs = sorted(d.vr for d in deps)
    if initial and not kinematic:
        vrs += [v.vr for v in ps.variables if v.kind == "parameter"]
    return vrs


def _param_output_dependencies(ps: ParamSpec, states: Sequence[Variable], inputs: Sequence[Variable],
                               i: int) -> list[Variable]:
    """States and inputs output ``i`` of a parametric FMU depends on: the structural non-zeros of its
    rows of ``Cq``, ``Cv``, ``D0``, and of ``G`` too when its ``Ca`` row is not zero (all states then)."""
    n = ps.n
    full = ps.ca_rows[i]
    deps = [states[j] for j in range(n) if full or ps.cq[i, j]]
    deps += [states[n + j] for j in range(n) if full or ps.cv[i, j]]
    deps += [u for k, (u, g) in enumerate(zip(inputs, ps.g_cols, strict=True)) if (g and full) or ps.d0[i, k]]
    return deps


def _dependency_vrs(spec: ModelSpec, var: Variable, initial: bool) -> list[int]:
    if spec.param is not None:
        return _param_dependencies(spec, var, initial)
    return [d.vr for d in _dependencies(spec, var, initial)]


def _parameter_vrs(spec: ModelSpec) -> list[int]:
    return [v.vr for v in spec.param.variables if v.kind == "parameter"] if spec.param is not None else []


def _param_causality(kind: str) -> list[tuple[str, object]]:
    if kind == "parameter":
        return [("causality", "parameter"), ("variability", "tunable"), ("initial", "exact")]
    return [("causality", "calculatedParameter"), ("variability", "tunable"), ("initial", "calculated")]


def _starts(values: tuple[float, ...] | None) -> str | float | None:
    if values is None:
        return None
    return values[0] if len(values) == 1 else " ".join(repr(float(v)) for v in values)


def _unit_definitions(spec: ModelSpec, indent: int) -> list[str]:
    units = spec.units()
    if not units:
        return []
    lines = [" " * indent + "<UnitDefinitions>"]
    for u in units:
        base = parse_unit(u).base_unit_attributes()
        lines.append(_element("Unit", [("name", u)], indent + 2, close=False))
        if base:
            lines.append(_element("BaseUnit", base.items(), indent + 4))
        lines.append(" " * (indent + 2) + "</Unit>")
    lines.append(" " * indent + "</UnitDefinitions>")
    return lines


def _causality(var: Variable) -> dict[str, object]:
    if var.kind == "time":
        return {"causality": "independent", "variability": "continuous"}
    if var.kind == "input":
        return {"causality": "input", "variability": "continuous"}
    if var.kind == "output":
        return {"causality": "output", "variability": "continuous", "initial": "calculated"}
    if var.kind in ("state", "derivative"):
        return {"causality": "local", "variability": "continuous", "initial": "calculated"}
    return {"causality": "parameter", "variability": "fixed", "initial": "exact"}


def model_description_fmi2(spec: ModelSpec, real: Realisation, runtime: str) -> str:
    """The FMI 2.0 modelDescription.xml of ``spec`` (ME and CS in one FMU)."""
    index = {v.vr: v.vr + 1 for v in spec.variables}   # 1-based position in ModelVariables
    common = [("modelIdentifier", spec.model_identifier), ("needsExecutionTool", False),
              ("canBeInstantiatedOnlyOncePerProcess", False), ("canNotUseMemoryManagementFunctions", False),
              ("canGetAndSetFMUstate", True), ("canSerializeFMUstate", True),
              ("providesDirectionalDerivative", True)]
    files = [_element("File", [("name", f)], 6) for f in source_files(2)]
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             _element("fmiModelDescription", [
                 ("fmiVersion", "2.0"), ("modelName", spec.model_name), ("guid", spec.guid),
                 ("description", spec.description), ("version", spec.version),
                 ("generationTool", generation_tool(runtime)),
                 ("variableNamingConvention", "flat"), ("numberOfEventIndicators", 0)], 0, close=False),
             _element("ModelExchange", common + [("completedIntegratorStepNotNeeded", True)], 2, close=False),
             "    <SourceFiles>", *files, "    </SourceFiles>", "  </ModelExchange>",
             _element("CoSimulation", common + [
                 ("canHandleVariableCommunicationStepSize", True), ("canInterpolateInputs", True),
                 ("maxOutputDerivativeOrder", 0), ("canRunAsynchronuously", False)], 2, close=False),
             "    <SourceFiles>", *files, "    </SourceFiles>", "  </CoSimulation>"]
    lines += _unit_definitions(spec, 2)
    lines += _type_definitions_fmi2(spec.units())
    lines += _log_categories()
    lines.append(_default_experiment_line(real))
    lines += _model_variables_fmi2(spec, index)
    lines += _model_structure_fmi2(spec, index)
    lines += ["</fmiModelDescription>", ""]
    return "\n".join(lines)


def _type_definitions_fmi2(units: Sequence[str]) -> list[str]:
    if not units:
        return []
    lines = ["  <TypeDefinitions>"]
    for u in units:
        lines.append(_element("SimpleType", [("name", type_name(u))], 4, close=False))
        lines.append(_element("Real", [("quantity", QUANTITIES.get(u)), ("unit", u)], 6))
        lines.append("    </SimpleType>")
    return lines + ["  </TypeDefinitions>"]


def _log_categories() -> list[str]:
    return ["  <LogCategories>", *[_element("Category", [("name", n), ("description", d)], 4) for n, d in LOG_CATEGORIES],
            "  </LogCategories>"]


def _model_variables_fmi2(spec: ModelSpec, index: dict[int, int]) -> list[str]:
    """``<ModelVariables>`` of FMI 2: the signals, states and derivatives, then the tunable parameters."""
    lines = ["  <ModelVariables>"]
    for v in spec.variables:
        lines.append(f"    <!-- index {index[v.vr]} -->")
        lines.append(_element("ScalarVariable", [("name", v.name), ("valueReference", v.vr),
                                                 ("description", v.description), *_causality(v).items()],
                              4, close=False))
        attrs = [("declaredType", type_name(v.unit) if v.unit else None), ("unit", v.unit),
                 ("start", v.start)]
        if v.kind == "derivative":
            attrs.append(("derivative", index[spec.of_kind("state")[v.index].vr]))
        lines.append(_element("Real", attrs, 6))
        lines.append("    </ScalarVariable>")
    for pv in spec.param.variables if spec.param is not None else ():
        lines.append(f"    <!-- index {pv.vr + 1} -->")
        lines.append(_element("ScalarVariable", [("name", pv.name), ("valueReference", pv.vr),
                                                 ("description", pv.description), *_param_causality(pv.kind)],
                              4, close=False))
        lines.append(_element("Real", [("declaredType", type_name(pv.unit) if pv.unit else None), ("unit", pv.unit),
                                       ("start", _starts(pv.start))], 6))
        lines.append("    </ScalarVariable>")
    lines.append("  </ModelVariables>")
    return lines


def _model_structure_fmi2(spec: ModelSpec, index: dict[int, int]) -> list[str]:
    """``<ModelStructure>`` of FMI 2: outputs, derivatives and initial unknowns with their dependencies."""
    lines = ["  <ModelStructure>"]

    def unknown(v: Variable, initial: bool) -> str:
        deps = " ".join(str(vr + 1) for vr in _dependency_vrs(spec, v, initial))
        return _element("Unknown", [("index", index[v.vr]), ("dependencies", deps)], 6)

    for tag, kinds, initial in (("Outputs", ("output",), False), ("Derivatives", ("derivative",), False),
                                ("InitialUnknowns", ("output", "state", "derivative"), True)):
        members = [v for v in spec.variables if v.kind in kinds]
        omegas = [v for v in spec.param.variables if v.kind == "omega"] if initial and spec.param is not None else []
        if members or omegas:
            lines.append(f"    <{tag}>")
            lines += [unknown(v, initial) for v in members]
            # calculated parameters are initial unknowns (FMI 2.0.4, 2.2.8), depending on the parameters
            lines += [_element("Unknown", [("index", o.vr + 1),
                                           ("dependencies", " ".join(str(vr + 1) for vr in _parameter_vrs(spec)))], 6)
                      for o in omegas]
            lines.append(f"    </{tag}>")
    return lines + ["  </ModelStructure>"]


def model_description_fmi3(spec: ModelSpec, real: Realisation, runtime: str) -> str:
    """The FMI 3.0 modelDescription.xml of ``spec`` (ME and CS in one FMU)."""
    common = [("modelIdentifier", spec.model_identifier), ("needsExecutionTool", False),
              ("canBeInstantiatedOnlyOncePerProcess", False), ("canGetAndSetFMUState", True),
              ("canSerializeFMUState", True), ("providesDirectionalDerivatives", True)]
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             _element("fmiModelDescription", [
                 ("fmiVersion", "3.0"), ("modelName", spec.model_name), ("instantiationToken", spec.guid),
                 ("description", spec.description), ("version", spec.version),
                 ("generationTool", generation_tool(runtime)),
                 ("variableNamingConvention", "flat")], 0, close=False),
             _element("ModelExchange", common + [("needsCompletedIntegratorStep", False)], 2),
             _element("CoSimulation", common + [
                 ("canHandleVariableCommunicationStepSize", True), ("maxOutputDerivativeOrder", 0),
                 ("hasEventMode", False)], 2)]
    lines += _unit_definitions(spec, 2)
    units = spec.units()
    if units:
        lines.append("  <TypeDefinitions>")
        lines += [_element("Float64Type", [("name", type_name(u)), ("quantity", QUANTITIES.get(u)),
                                           ("unit", u)], 4) for u in units]
        lines.append("  </TypeDefinitions>")
    lines += _log_categories()
    lines.append(_default_experiment_line(real))
    lines += _model_variables_fmi3(spec)
    lines += _model_structure_fmi3(spec)
    lines += ["</fmiModelDescription>", ""]
    return "\n".join(lines)


def _model_variables_fmi3(spec: ModelSpec) -> list[str]:
    """``<ModelVariables>`` of FMI 3: the signals, states and derivatives, then the (array) parameters."""
    lines = ["  <ModelVariables>"]
    states = spec.of_kind("state")
    for v in spec.variables:
        attrs = [("name", v.name), ("valueReference", v.vr), ("description", v.description),
                 *_causality(v).items(), ("declaredType", type_name(v.unit) if v.unit else None),
                 ("unit", v.unit), ("start", v.start)]
        if v.kind == "derivative":
            attrs.append(("derivative", states[v.index].vr))
        lines.append(_element("Float64", attrs, 4))
    for pv in spec.param.variables if spec.param is not None else ():
        attrs = [("name", pv.name), ("valueReference", pv.vr), ("description", pv.description),
                 *_param_causality(pv.kind), ("declaredType", type_name(pv.unit) if pv.unit else None),
                 ("unit", pv.unit), ("start", _starts(pv.start))]
        if not pv.shape:
            lines.append(_element("Float64", attrs, 4))
            continue
        lines.append(_element("Float64", attrs, 4, close=False))
        lines += [_element("Dimension", [("start", d)], 6) for d in pv.shape]
        lines.append("    </Float64>")
    return lines + ["  </ModelVariables>"]


def _model_structure_fmi3(spec: ModelSpec) -> list[str]:
    """``<ModelStructure>`` of FMI 3: outputs, derivatives and initial unknowns with their dependencies."""
    lines = ["  <ModelStructure>"]
    for tag, kinds, initial in (("Output", ("output",), False),
                                ("ContinuousStateDerivative", ("derivative",), False),
                                ("InitialUnknown", ("output", "state", "derivative"), True)):
        for v in spec.variables:
            if v.kind in kinds:
                deps = " ".join(str(vr) for vr in _dependency_vrs(spec, v, initial))
                lines.append(_element(tag, [("valueReference", v.vr), ("dependencies", deps)], 4))
    for o in spec.param.variables if spec.param is not None else ():
        if o.kind == "omega":   # calculated parameters are initial unknowns (FMI 3.0, 2.4.8)
            deps = " ".join(str(vr) for vr in _parameter_vrs(spec))
            lines.append(_element("InitialUnknown", [("valueReference", o.vr), ("dependencies", deps)], 4))
    return lines + ["  </ModelStructure>"]


def build_description_fmi3(spec: ModelSpec) -> str:
    """sources/buildDescription.xml for an FMI 3.0 source FMU."""
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<fmiBuildDescription fmiVersion="3.0">',
             _element("BuildConfiguration", [("modelIdentifier", spec.model_identifier)], 2, close=False),
             '    <SourceFileSet language="C99">']
    lines += [_element("SourceFile", [("name", f)], 6) for f in source_files(3)]
    lines += ["    </SourceFileSet>", "  </BuildConfiguration>", "</fmiBuildDescription>", ""]
    return "\n".join(lines)
