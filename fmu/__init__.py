"""Export any continuous-time ``control.StateSpace`` as a standalone FMU.

The FMU (FMI 2.0 or 3.0) offers both co-simulation and model exchange. Its
binary is a generic C runtime (``fmu/runtime``) plus a generated data file
holding only numbers; no Python runs inside.  Co-simulation steps are exact
(matrix exponential of the augmented system) for inputs held constant over the
step, and for inputs varying linearly when the importer supplies input
derivatives (FMI 2 ``fmi2SetRealInputDerivatives``).

Main entry point: :func:`export`.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

from ._build import FMUBuildError, fmi_headers_dir, find_compiler, package
from ._spec import ModelSpec, Variable, build_spec

__all__ = ["export", "FMUBuildError", "ModelSpec", "Variable", "value_references"]


def _version(fmi_version: object) -> int:
    table = {2: 2, 3: 3, "2": 2, "3": 3, "2.0": 2, "3.0": 3}
    if isinstance(fmi_version, bool) or fmi_version not in table:
        raise ValueError(f"fmi_version: expected 2 or 3, got {fmi_version!r}")
    return table[fmi_version]


def export(sys, path, fmi_version=2, model_name=None, start_state=None, units=None,
           descriptions=None, description=None) -> Path:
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
        ``"N.m"``, ``"rad"``, ``"m/s2"``, ``"1"``.
    descriptions : mapping, optional
        Signal name to description text.
    description : str, optional
        Description of the model.

    Returns
    -------
    pathlib.Path
        The written FMU.

    Raises
    ------
    ValueError
        For invalid arguments (the message names the field).
    FMUBuildError
        If no C compiler is found or the compilation fails; nothing is written.
    """
    version = _version(fmi_version)
    path = Path(path)
    if model_name is None:
        model_name = path.stem or "LTI"
    spec = build_spec(sys, version, model_name, start_state, units, descriptions, description)
    return package(spec, version, path)


def value_references(sys) -> dict[str, int]:
    """Value references that :func:`export` assigns to the variables of ``sys``.

    Layout: 0 time, then inputs, outputs, states, ``der(<state>)``, ``x0_<state>``.
    """
    spec = build_spec(sys, 2, "LTI", None, None, None, None)
    return {v.name: v.vr for v in spec.variables}
