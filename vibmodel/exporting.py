"""A platform as an FMU, and an FMU under harmonic loads: the bridge between vibmodel and :mod:`fmu`.

:func:`build_platform_fmu` builds the state space of a platform, exports it with :func:`fmu.export`
(units and descriptions of the signals travel into the model description) and validates the result
with fmpy; :func:`simulate_fmu_loads` co-simulates any FMU in fmpy under :class:`vibmodel.system.Loads`.
The command line (``vibmodel fmu``, ``vibmodel simulate``), the examples and the tests use these.
"""
from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import fmpy
import numpy as np
from fmpy.validation import validate_fmu

import fmu

from .errors import InputError
from .mechanics.platform import Platform
from .mechanics.screws import WRENCH_LABELS
from .system import Loads, PointLoad, statespace

if TYPE_CHECKING:
    import control


def build_platform_fmu(platform: Platform, path: str | os.PathLike, fmi_version: int = 2, damping: Any = None,
                       inputs: str | Sequence[PointLoad] = "wrench",
                       outputs: Sequence[str] = ("displacement", "rate")) -> tuple[Path, control.StateSpace]:
    """Platform → state space → FMU at ``path``, validated by fmpy.

    Parameters
    ----------
    platform : Platform
    path : path-like
        Destination ``.fmu`` (written atomically; removed again if fmpy's validation fails).
    fmi_version : {2, 3}
    damping, inputs, outputs
        As :func:`vibmodel.system.statespace` takes them (``inputs``: ``"wrench"`` or point loads).

    Returns
    -------
    (Path, control.StateSpace)
        The FMU's path and the state space it holds (units and descriptions travel into the FMU).
    """
    model = platform.model()
    sys_ = statespace(model, inputs=inputs, outputs=outputs, damping=damping)
    # units and descriptions travel with the system (sys_.signal_units / sys_.signal_descriptions)
    path = fmu.export(sys_, path, fmi_version=fmi_version, model_name=f"vibmodel {platform.name}",
                      description=f"{platform.name}; {model.situation}; {platform.reading} reading")
    problems = validate_fmu(str(path))
    if problems:
        Path(path).unlink(missing_ok=True)
        raise InputError("fmu", "fmpy validation failed: " + "; ".join(problems))
    return Path(path), sys_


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


def simulate_fmu_loads(fmu_path: str | os.PathLike, loads: Loads, t_end: float, step: float) -> np.ndarray:
    """Co-simulate the FMU in fmpy from rest under ``loads`` with communication step ``step`` (s).

    Inputs are sampled at the step starts and held over each step (fmpy's behaviour; the FMU's
    step is exact for such inputs). Returns fmpy's structured result array.
    """
    if not (np.isfinite(t_end) and t_end > 0):
        raise InputError("--t-end", f"must be > 0, got {t_end}")
    if not (np.isfinite(step) and 0 < step <= t_end):
        raise InputError("--step", f"must be in (0, t-end], got {step}")
    md = fmpy.read_model_description(str(fmu_path))
    ins = [v.name for v in md.modelVariables if v.causality == "input"]
    outs = [v.name for v in md.modelVariables if v.causality == "output"]
    n = int(round(t_end / step))
    t = np.arange(n + 1) * step
    u = fmu_input_table(ins, loads, t)
    table = np.zeros(t.size, dtype=[("time", np.float64)] + [(name, np.float64) for name in ins])
    table["time"] = t
    for name, row in zip(ins, u, strict=True):
        table[name] = row
    return fmpy.simulate_fmu(str(fmu_path), start_time=0.0, stop_time=float(t[-1]), output_interval=step,
                             input=table, output=outs, fmi_type="CoSimulation")
