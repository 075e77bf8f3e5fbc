"""``vibmodel damp FILE --structure iff|iff-hpf|dvf|inertial``: one gain on a platform's actuated struts.

The plant is :func:`controllers.strut_plant` of the platform file (every prismatic joint with a
``stiffness`` is an actuated strut: its ``k_a`` with a force actuator in parallel, a load cell in series,
a relative-velocity sensor, and a geophone on its platform end), with a wrench at ``O`` and a rigid base
motion as disturbances. Writes into the output folder (SI units on every signal):

* ``damp.json`` — :meth:`controllers.StrutDesign.to_dict` plus the report's numbers
  (:func:`vibmodel.report.strut_damping.analyse_struts`: margins, transmissibility and compliance peaks);
* ``damp_report.html`` — the report; ``root_locus.png`` and ``root_locus.json`` — the root locus;
* ``controller.npz`` and ``controller.fmu`` (FMI 2) — the controller (inputs ``N_*``, ``v_*`` or ``va_*``,
  outputs ``u_*``); ``closed_loop.npz`` — python-control's closed loop, inputs the wrench ``F_X … M_Z``;
* with ``--ssp PATH``: plant FMU (wrench and ``u_*`` in; the controller's measurements and the platform
  motion out) + controller FMU as an SSP 1.0 archive.

The files carry the wrench disturbance only: the geophone reads the absolute velocity, and with base
motion that adds the base velocity ``J V_b`` to ``va_*`` (the report's transmissibility accounts for it;
a plant FMU with base-acceleration inputs alone could not).
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from ..errors import InputError
from ..io import atomic_write_bytes, atomic_write_json, atomic_write_text
from .damp_export import check_number, controller_fmu, write_closed_loop_ssp

STRUT_STRUCTURES = ("iff", "iff-hpf", "dvf", "inertial")
STRUT_OBJECTIVES = ("min-damping", "h2", "transmissibility")
#: the CasADi structures on the struts' own sensors (controllers.strut_casadi) and those sensors
CASADI_STRUCTURES = ("static", "decentralised", "dynamic")
STRUT_SENSORS = {"forces": "forces", "strut-rates": "rates"}
DISTURBANCES = ("wrench", "base")


@dataclass(frozen=True)
class StrutOptions:
    """What the strut route designs (defaults = the CLI's; SI).

    Attributes
    ----------
    structure, objective : str
        See :data:`STRUT_STRUCTURES`, :data:`STRUT_OBJECTIVES`.
    structural_damping : float
        Modal damping ratio of every open-loop mode.
    mass_scales : tuple of float
        Body mass and inertia factors of the robust set.
    corner : float or None
        ``iff-hpf`` corner ω_c, 1/s (None: optimised).
    band : (float, float) or None
        Transmissibility band, 1/s (None: a third of the lowest to 3× the highest open-loop pulsation).
    actuators : tuple of str or None
        Actuated prismatic joints (names or ``chain.joint``); None: every sprung one.
    sensors : str or None
        ``static``/``decentralised``/``dynamic`` only: ``"forces"`` (the load cells, integrated) or
        ``"strut-rates"`` (``v``).
    order : int or None
        ``dynamic``: controller order (default the number of struts).
    """

    structure: str = "iff"
    objective: str = "min-damping"
    structural_damping: float = 0.005
    mass_scales: tuple = (0.5, 1.0, 2.0)
    corner: float | None = None
    band: tuple | None = None
    actuators: tuple | None = None
    sensors: str | None = None
    order: int | None = None

    def validated(self) -> StrutOptions:
        """Self, or InputError naming the CLI option."""
        self._check_structure()
        if self.objective not in STRUT_OBJECTIVES:
            raise InputError("--objective", f"the strut structures take {', '.join(STRUT_OBJECTIVES)}, "
                             f"got {self.objective!r}")
        if not self.mass_scales or not all(isinstance(v, (int, float)) and math.isfinite(v) and 0 < v <= 1e3
                                           for v in self.mass_scales):
            raise InputError("--mass-scales", f"every factor must be in (0, 1000], got {self.mass_scales!r}")
        check_number("--structural-damping", self.structural_damping, 0.0, 1.0, open_high=True)
        check_number("--corner", self.corner, 0.0, math.inf, optional=True, open_low=True, open_high=True)
        if self.corner is not None and self.structure != "iff-hpf":
            raise InputError("--corner", f"is the high-pass corner of --structure iff-hpf, got --structure {self.structure}")
        if self.band is not None and not (len(self.band) == 2 and 0 < self.band[0] < self.band[1] < math.inf):
            raise InputError("--band", f"must be two pulsations 0 < low < high (1/s), got {self.band!r}")
        return self

    def _check_structure(self) -> None:
        casadi = self.structure in CASADI_STRUCTURES
        if self.structure not in STRUT_STRUCTURES + CASADI_STRUCTURES:
            raise InputError("--structure", f"must be one of {', '.join(STRUT_STRUCTURES + CASADI_STRUCTURES)}, "
                             f"got {self.structure!r}")
        if casadi != (self.sensors is not None):
            raise InputError("--sensors", f"on actuated struts, --structure {'/'.join(CASADI_STRUCTURES)} needs "
                             f"--sensors {' or '.join(STRUT_SENSORS)} and {'/'.join(STRUT_STRUCTURES)} take none, "
                             f"got --structure {self.structure} --sensors {self.sensors}")
        if self.sensors is not None and self.sensors not in STRUT_SENSORS:
            raise InputError("--sensors", f"must be {' or '.join(STRUT_SENSORS)}, got {self.sensors!r}")
        if casadi and self.objective == "transmissibility":
            raise InputError("--objective", f"--structure {self.structure} takes min-damping or h2, got transmissibility")
        if self.order is not None and self.structure != "dynamic":
            raise InputError("--order", f"is for --structure dynamic, got --structure {self.structure}")


def _plant(platform: Any, o: StrutOptions) -> Any:
    from controllers import strut_plant
    try:
        return strut_plant(platform.model(), actuators=o.actuators, damping=o.structural_damping,
                           inputs=list(DISTURBANCES))
    except InputError as e:
        if e.path == "actuators":
            raise InputError("actuators", f"{e.message}; a hexapod with actuated struts: vibmodel hexapod-config "
                             "--actuator-stiffness K_A -o FILE") from None
        raise


def _write(out: Path, plant: Any, d: Any, a: dict, html: str, png: bytes) -> None:
    from controllers.strut_report import npz_bytes, strut_closed_loop
    out.mkdir(parents=True, exist_ok=True)
    controller_fmu(d.controller, plant, out / "controller.fmu", SimpleNamespace(structure=d.structure,
                                                                                 objective=d.objective))
    atomic_write_bytes(out / "controller.npz", npz_bytes(d.controller))
    wrench = [s for s in plant.disturbances if not s.startswith("base_")]
    atomic_write_bytes(out / "closed_loop.npz", npz_bytes(strut_closed_loop(plant, d.controller, wrench)))
    atomic_write_bytes(out / "root_locus.png", png)
    atomic_write_text(out / "root_locus.json", json.dumps(d.root_locus.to_dict()))
    atomic_write_text(out / "damp_report.html", html)
    atomic_write_json(out / "damp.json", a)


def wrench_plant(plant: Any) -> Any:
    """``plant`` restricted to its wrench inputs (for the FMU and the SSP archive)."""
    keep = [i for i, s in enumerate(plant.disturbances) if not s.startswith("base_")]
    return dataclasses.replace(plant, G=plant.G[:, keep], base_acceleration=plant.base_acceleration[:, keep],
                               disturbances=tuple(plant.disturbances[i] for i in keep),
                               disturbance_units=tuple(plant.disturbance_units[i] for i in keep))


def run_strut_damp(platform: Any, out: Path, opts: StrutOptions | None = None, ssp: Path | None = None) -> dict:
    """Design, analyse and write the files (module docstring) into ``out``; returns the JSON summary."""
    from controllers import design_struts
    from controllers.strut_report import locus_png
    from vibmodel.report.strut_damping import analyse_struts, render_struts
    o = (opts or StrutOptions()).validated()
    plant = _plant(platform, o)
    if o.structure in CASADI_STRUCTURES:
        return _run_casadi(platform, plant, Path(out), o, ssp)
    try:
        d = design_struts(plant, o.structure, mass_scales=o.mass_scales, corner=o.corner, objective=o.objective,
                          band=o.band)
    except InputError as e:
        raise InputError({"mass_scales": "--mass-scales", "band": "--band", "corner": "--corner"}.get(e.path, e.path),
                         e.message) from None
    a = analyse_struts(plant, d)
    files = ["damp.json", "damp_report.html", "root_locus.json", "root_locus.png", "controller.npz",
             "controller.fmu", "closed_loop.npz"]
    a.update(platform=getattr(platform, "name", ""), structural_damping=o.structural_damping,
             design_time_s=d.solve_time, files=files + ([str(ssp)] if ssp is not None else []),
             controller_fmu="controller.fmu")
    png = locus_png(d, f"{o.structure}: gain {d.gain:.4g} {d.gain_unit}")
    html = render_struts(a, plant, d, png, f"Active damping of the struts: {o.structure}, {o.objective}")
    _write(Path(out), plant, d, a, html, png)
    if ssp is not None:
        write_closed_loop_ssp(ssp, wrench_plant(plant), d.controller,
                              SimpleNamespace(structural_damping=o.structural_damping, min_damping=0.0,
                                              peak_reduction_db=0.0), platform.body.mass, f"{o.structure} {o.objective}")
        a["ssp"] = str(ssp)
    return a


def _run_casadi(platform: Any, plant: Any, out: Path, o: StrutOptions, ssp: Path | None) -> dict:
    """The CasADi structures on the strut sensors (:func:`controllers.strut_casadi.strut_design`)."""
    from controllers import design_struts
    from controllers.strut_casadi import strut_design
    from controllers.strut_report import npz_bytes, strut_closed_loop
    from vibmodel.report.strut_damping import analyse_general, render_general
    sensors = STRUT_SENSORS[str(o.sensors)]
    try:
        d, K = strut_design(plant, o.structure, o.objective, sensors, order=o.order, mass_scales=o.mass_scales)
    except InputError as e:
        raise InputError({"sensors": "--sensors", "order": "--order"}.get(e.path, e.path), e.message) from None
    plants = [plant if s == 1.0 else plant.scaled(s) for s in o.mass_scales]
    nominal = int(min(range(len(plants)), key=lambda k: abs(math.log(o.mass_scales[k]))))
    ref = design_struts(plant, "iff" if sensors == "forces" else "dvf", mass_scales=o.mass_scales)
    a = analyse_general(plants, nominal, K, d, str(o.sensors), ref.worst_case_min_damping_ratio)
    a.update(platform=getattr(platform, "name", ""), structural_damping=o.structural_damping,
             files=["damp.json", "damp_report.html", "controller.npz", "controller.fmu", "closed_loop.npz"]
             + ([str(ssp)] if ssp is not None else []), controller_fmu="controller.fmu")
    out.mkdir(parents=True, exist_ok=True)
    controller_fmu(K, plant, out / "controller.fmu", SimpleNamespace(structure=d.structure, objective=d.objective))
    atomic_write_bytes(out / "controller.npz", npz_bytes(K))
    wrench = [s for s in plant.disturbances if not s.startswith("base_")]
    atomic_write_bytes(out / "closed_loop.npz", npz_bytes(strut_closed_loop(plant, K, wrench)))
    atomic_write_text(out / "damp_report.html", render_general(a, plant, K, f"Active damping of the struts: "
                                                               f"{o.structure} on {o.sensors}, {o.objective}"))
    atomic_write_json(out / "damp.json", a)
    if ssp is not None:
        write_closed_loop_ssp(ssp, wrench_plant(plant), K, SimpleNamespace(
            structural_damping=o.structural_damping, min_damping=0.0, peak_reduction_db=0.0), platform.body.mass,
            f"{o.structure} {o.objective}")
        a["ssp"] = str(ssp)
    return a
