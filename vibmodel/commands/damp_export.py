"""The FMU and SSP files of a damping design (``vibmodel damp``): plant FMU, controller FMU, plant +
controller SSP archive with the design's parameter set (SI units on every variable)."""
from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..errors import InputError
from ..exporting import SSPParameter, gain_name, static_gain_parametric, write_ssp
from ..io import preflight_output
from .common import write_via_file

__all__ = ["check_number", "controller_fmu", "design_parameters", "plant_fmu", "preflight_folder", "preflight_ssp",
           "write_closed_loop_ssp"]


def plant_fmu(plant: Any, K: Any, path: Path) -> Any:
    """The plant as an FMI 2 FMU: inputs disturbances then actuator forces, outputs the controller's
    measurements then the performance outputs (units of :attr:`controllers.Plant.units`); returns its system."""
    import fmu
    psys = plant.sys[list(K.input_labels) + list(plant.performance), list(plant.disturbances) + list(plant.controls)]
    units = {s: plant.units[s] for s in list(psys.input_labels) + list(psys.output_labels) if plant.units.get(s)}
    fmu.export(psys, path, fmi_version=2, model_name="plant", units=units,
               description="vibmodel plant: platform with actuators (inputs: disturbances, actuator forces; "
               "outputs: the controller's measurements, then the performance outputs)")
    return psys


def design_parameters(K: Any, plant: Any, opts: Any, mass: float) -> list:
    """The design's numbers for the SSP parameter set: the controller's matrices entry by entry
    (``D_c[u,y]`` in N per sensor unit, ``A_c``, ``B_c``, ``C_c`` of a dynamic controller) and the
    design options. The gains ``D_c[u,y]`` of a static controller are the controller FMU's tunable parameters
    of the same names (:func:`controller_fmu`), so the SSP binds them to it; the other numbers document the
    design (a dynamic controller's FMU has no parameters: its matrices are fixed at export)."""
    nx, ny, nu = K.nstates, K.ninputs, K.noutputs
    A, B, C, D = (np.asarray(m, dtype=float).reshape(s) for m, s in ((K.A, (nx, nx)), (K.B, (nx, ny)),
                                                                       (K.C, (nu, nx)), (K.D, (nu, ny))))
    ys, us = list(K.input_labels), list(K.output_labels)
    unit = {s: plant.units.get(s) or None for s in ys + us}
    out = [SSPParameter(gain_name(u, y), D[i, j], unit[u], unit[y], f"feedthrough gain from {y} to {u}")
           for i, u in enumerate(us) for j, y in enumerate(ys)]
    out += [SSPParameter(f"A_c[{i},{j}]", A[i, j], None, "s", "controller state matrix (1/s)")
            for i in range(nx) for j in range(nx)]
    out += [SSPParameter(f"B_c[{i},{y}]", B[i, j], None, unit[y], f"input matrix, from {y}")
            for i in range(nx) for j, y in enumerate(ys)]
    out += [SSPParameter(f"C_c[{u},{j}]", C[i, j], unit[u], None, f"output matrix, to {u}")
            for i, u in enumerate(us) for j in range(nx)]
    out += [SSPParameter("structural_damping", opts.structural_damping, None, None, "modal damping ratio of the plant"),
            SSPParameter("min_damping", opts.min_damping, None, None, "damping ratio required of every mode"),
            SSPParameter("peak_reduction_db", opts.peak_reduction_db, None, None, "required peak reduction, dB"),
            SSPParameter("nominal_mass", mass, None, None, "nominal shell mass of the design, kg")]
    return out


def write_closed_loop_ssp(path: Path, plant: Any, K: Any, opts: Any, mass: float, label: str,
                          step: float = 1e-4, stop_time: float = 0.5) -> Any:
    """Plant and controller FMUs (FMI 2) with the design's parameter set as an SSP archive at ``path``."""
    with tempfile.TemporaryDirectory(prefix="vibmodel-ssp-") as tmp:
        plant_fmu(plant, K, Path(tmp) / "plant.fmu")
        controller_fmu(K, plant, Path(tmp) / "controller.fmu", SimpleNamespace(structure=label, objective=""))
        return write_ssp(path, {"plant": Path(tmp) / "plant.fmu", "controller": Path(tmp) / "controller.fmu"},
                         design_parameters(K, plant, opts, mass), name="closed_loop", step=step, stop_time=stop_time,
                         description=f"vibmodel closed loop: plant + {label} controller; the disturbance inputs "
                         f"{' '.join(plant.disturbances)} are left unconnected for the importer to drive")


def controller_fmu(K: Any, plant: Any, path: Path, d: Any) -> None:
    """The controller as an FMI 2 FMU, every variable with its unit and a description.

    A static controller (``u = D y``, no states) becomes a parametric FMU whose tunable parameters are its
    gains ``D_c[u,y]`` (:func:`vibmodel.exporting.static_gain_parametric`: an FMI tool or an SSP parameter
    set changes the controller); a dynamic controller's matrices are fixed at export."""
    import fmu
    units, desc = {}, {}
    for y in K.input_labels:
        units[y] = plant.units.get(y, "")
        desc[y] = f"measurement {y} ({units[y]}): input of the controller"
    D = np.asarray(K.D, dtype=float).reshape(K.noutputs, K.ninputs)
    for i, u in enumerate(K.output_labels):
        units[u] = plant.units.get(u, "N")
        terms = " + ".join(f"({v:.6g} {units[u]}/{units[y]})*{y}" for v, y in zip(D[i], K.input_labels, strict=True))
        desc[u] = (f"actuator force {u} ({units[u]}; > 0 extends its joint / pushes along its direction); "
                   + (f"= {terms} (the start values of the tunable gains D_c[{u},*])" if not K.nstates
                      else "dynamic controller, see controller.npz"))
    for s in K.state_labels:      # a dynamic controller's states have no physical unit of their own
        desc[s] = "controller state"
    parametric = None if K.nstates else static_gain_parametric(D, list(K.input_labels), list(K.output_labels), units)
    write_via_file(path, lambda tmp: fmu.export(
        K, tmp, fmi_version=2, model_name="controller", units=units, descriptions=desc, parametric=parametric,
        description=f"vibmodel active damping controller ({d.structure}, {d.objective}, {K.nstates} states): "
        "u = C x_c + D y, the gains in controller.npz and in the table of damp_report.html"))


def check_number(field: str, value: Any, lo: float, hi: float, optional: bool = False, open_low: bool = False,
            open_high: bool = False) -> None:
    """InputError naming ``field`` unless ``value`` is a finite number in the interval (None passes if ``optional``)."""
    if value is None and optional:
        return
    ok = isinstance(value, (int, float)) and math.isfinite(value) and \
        (value > lo if open_low else value >= lo) and (value < hi if open_high else value <= hi)
    if not ok:
        lo_s, hi_s = ("(" if open_low else "[") + f"{lo:g}", f"{hi:g}" + (")" if open_high else "]")
        raise InputError(field, f"must be a finite number in {lo_s}, {hi_s}, got {value!r}")


def preflight_folder(path: Path) -> Path:
    """Check, before the design, that ``path`` is (or can be created as) a writable folder."""
    preflight_output(path, "-o/--output", directory=True)     # loops, files, permissions: named errors
    p = Path(os.path.abspath(path))
    anc = p
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir() or not os.access(anc, os.W_OK | os.X_OK):
        raise InputError("-o/--output", f"cannot create or write the folder {str(path)[:80]} "
                         f"({str(anc)[:80]} is not a writable folder)")
    return p


def preflight_ssp(path: Path, field: str) -> Path:
    """Check, before the design, that ``path`` names a ``.ssp`` file in a writable folder."""
    preflight_output(path, field)
    p = Path(os.path.abspath(path))
    if p.suffix != ".ssp":
        raise InputError(field, f"must end in .ssp (libcosim unpacks only such archives), got {str(path)[:80]}")
    if p.is_dir():
        raise InputError(field, f"is a folder, not a file: {str(path)[:80]}")
    anc = p.parent
    while not anc.exists() and anc != anc.parent:    # missing folders are created when it is written
        anc = anc.parent
    if not anc.is_dir() or not os.access(anc, os.W_OK | os.X_OK):
        raise InputError(field, f"cannot create or write the folder {str(p.parent)[:80]} "
                         f"({str(anc)[:80]} is not a writable folder)")
    return p
