"""Export any continuous-time ``control.StateSpace`` as a standalone FMU.

The FMU (FMI 2.0 or 3.0) offers both co-simulation and model exchange and carries prebuilt binaries
of one generic C runtime for Linux (x86_64, aarch64), Windows (x86_64) and macOS (x86_64, arm64);
each model's numbers live in ``resources/lti_model.bin``, read at instantiation, so no C compiler
is needed.  Co-simulation steps are exact for inputs held constant over the step (and varying
linearly with FMI 2 input derivatives), for any step size: a real block-diagonal realisation
``A = V T W`` computed at export is stepped in closed form per 1×1 / 2×2 block with double-double
eigenvalues and phases (dense blocks for defective eigenvalues; Taylor sums for runs of tiny steps).

With ``parametric=`` (a :class:`ParametricModel`: a CasADi SX Function of the model build and its
:class:`Parameter` list) the FMU gets tunable parameters and rebuilds its model inside the runtime
(Cholesky, Jacobi SVD, modal damping), exposing the eigenpulsations as calculated parameters ``omega``.

Main entry point: :func:`export`.
"""
from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path

from ._build import package
from ._param import Parameter, ParametricModel, check_parametric
from ._runtime import FMUBuildError, fmi_headers_dir
from ._spec import ModelSpec, Variable, build_spec, signal_info
from ._wasm import wasm_module

__all__ = ["export", "FMUBuildError", "ModelSpec", "Variable", "value_references", "signal_info",
           "fmi_headers_dir", "Parameter", "ParametricModel", "parameter_file", "wasm_module"]


def _version(fmi_version: object) -> int:
    table = {2: 2, 3: 3, "2": 2, "3": 3, "2.0": 2, "3.0": 3}
    if isinstance(fmi_version, bool) or fmi_version not in table:
        raise ValueError(f"fmi_version: expected 2 or 3, got {fmi_version!r}")
    return table[fmi_version]


def export(sys: object, path: str | os.PathLike[str], fmi_version: int | str = 2, model_name: str | None = None,
           start_state: object = None, units: Mapping[str, str] | None = None,
           descriptions: Mapping[str, str] | None = None, description: str | None = None,
           version: str = "1.0", parametric: ParametricModel | None = None) -> Path:
    """Write ``sys`` as an FMU (co-simulation and model exchange).

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time LTI system ``dx/dt = A x + B u, y = C x + D u``. Its
        ``input_labels``, ``output_labels`` and ``state_labels`` name the FMU
        variables.
    path : str or os.PathLike
        Destination ``.fmu`` file; written atomically (temporary file in the same
        directory, then ``os.replace``).
    fmi_version : {2, 3}
        FMI version of the FMU.
    model_name : str, optional
        ``modelName`` (any text); the C ``modelIdentifier`` is derived from it.
        Default: the stem of ``path``.
    start_state : sequence of float or mapping, optional
        Start values of the states (default zero); they become the parameters
        ``x0_<state>``, settable before initialisation ends.
    units : mapping, optional
        Signal name (input, output or state label) to unit string, e.g. ``"N"``,
        ``"N.m"``, ``"rad"``, ``"m/s2"``, ``"1"``.  Added to (and overriding) the
        units ``sys`` carries itself in an optional ``signal_units`` attribute.
    descriptions : mapping, optional
        Signal name to description text; likewise added to ``sys.signal_descriptions``.
    description : str, optional
        Description of the model.
    version : str, optional
        The model's ``version`` attribute (default ``"1.0"``).
    parametric : fmu.ParametricModel, optional
        Tunable parameters whose model build (a CasADi SX Function, interpreted by the runtime) runs
        inside the FMU: each :class:`Parameter` becomes a tunable FMI parameter and the eigenpulsations
        calculated parameters ``omega``.  At its start values the Function must give ``sys`` (A, B, C, D
        within 1e-8 relative); see docs/fmu.md, "Parametric FMUs (runtime)".

    Returns
    -------
    pathlib.Path
        The written FMU.

    Raises
    ------
    ValueError
        For invalid arguments (the message names the field).
    FMUBuildError
        If the runtime binaries are missing and cannot be built, or the file cannot be
        written; nothing is written then.

    Examples
    --------
    A damped oscillator ``ẍ + 2 ẋ + 4 x = F`` (ζ = 0.5), co-simulated in fmpy under a unit step
    of ``F``: it settles at the static deflection ``F/k = 0.25``.

    >>> import control, fmpy, numpy as np, pathlib, tempfile, fmu
    >>> sys = control.ss([[0, 1], [-4, -2]], [[0], [1]], [[1, 0]], [[0]], inputs=["F"], outputs=["x"],
    ...                  states=["x", "v"])
    >>> path = fmu.export(sys, pathlib.Path(tempfile.mkdtemp()) / "oscillator.fmu", units={"F": "N", "x": "m"})
    >>> path.name, [v.name for v in fmpy.read_model_description(str(path)).modelVariables][:3]
    ('oscillator.fmu', ['time', 'F', 'x'])
    >>> u = np.array([(0.0, 1.0), (30.0, 1.0)], dtype=[("time", float), ("F", float)])
    >>> r = fmpy.simulate_fmu(str(path), stop_time=30.0, output_interval=0.01, input=u, fmi_type="CoSimulation")
    >>> round(float(r["x"][-1]), 6)
    0.25
    """
    fmi = _version(fmi_version)
    target = Path(path)
    if model_name is None:
        model_name = target.stem or "LTI"
    spec = _with_parameters(build_spec(sys, fmi, model_name, start_state, units, descriptions, description,
                                       version), parametric, fmi,
                            lambda salt: build_spec(sys, fmi, model_name, start_state, units, descriptions,
                                                    description, version, salt))
    return package(spec, fmi, target)


def _with_parameters(spec: ModelSpec, parametric: object, fmi: int, rebuild: object) -> ModelSpec:
    """``spec`` with the validated parametric model (its file body salted into the token)."""
    if parametric is None:
        return spec
    base = 1 + spec.nu + spec.ny + 3 * spec.nx
    param = check_parametric(parametric, (spec.A, spec.B, spec.C, spec.D), fmi, base, {v.name for v in spec.variables})
    salted = rebuild(param.body)  # type: ignore[operator]
    return dataclasses.replace(salted, param=param)


def value_references(sys: object, parametric: ParametricModel | None = None, fmi_version: int | str = 2) -> dict[str, int]:
    """Value references that :func:`export` assigns to the variables of ``sys``.

    Layout: 0 time, then inputs, outputs, states, ``der(<state>)``, ``x0_<state>``; with ``parametric``
    then the parameters (FMI 2: one per scalar, ``name[i,j]``; FMI 3: one per parameter) and ``omega``
    (FMI 2: ``omega[1]`` … ``omega[n]``; FMI 3: one array).
    """
    fmi = _version(fmi_version)
    spec = build_spec(sys, fmi, "LTI", None, None, None, None)
    spec = _with_parameters(spec, parametric, fmi, lambda salt: spec)
    out = {v.name: v.vr for v in spec.variables}
    out.update({v.name: v.vr for v in (spec.param.variables if spec.param is not None else ())})
    return out


def parameter_file(sys: object, parametric: ParametricModel) -> bytes:
    """The ``lti_param.bin`` that :func:`export` would write for ``sys`` and ``parametric`` (FMI 2 layout).

    Validated as at export (``parametric`` must reproduce ``sys`` at its start values); the WebAssembly
    build of the runtime (:func:`wasm_module`) loads these bytes.

    Raises
    ------
    ValueError
        For invalid arguments (the message names the field).
    """
    spec = build_spec(sys, 2, "LTI", None, None, None, None)
    spec = _with_parameters(spec, parametric, 2, lambda salt: build_spec(sys, 2, "LTI", None, None, None, None,
                                                                         "1.0", salt))
    if spec.param is None:   # pragma: no cover - _with_parameters always sets it for a model
        raise ValueError("parametric: expected a fmu.ParametricModel, got None")
    return spec.param.file_bytes(spec.token, (spec.nu, spec.ny))

