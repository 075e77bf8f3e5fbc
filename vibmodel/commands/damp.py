"""``vibmodel damp``: design an active-damping controller (CasADi/IPOPT), verify it, write its report.

Default design: robust H2 static feedback on the displacement and velocity of the three platform
points where the loads act (``A1 A2 A3`` for the paper's platform), every closed-loop mode ≥ 10 %
damping and every resonance peak lowered by ``--peak-reduction-db`` (default 18 dB) for the shell
mass scaled by 0.5, 1 and 2 (5–20 kg for the paper's 10 kg). ``--structure``, ``--sensors`` and
``--order`` choose the other designs of :func:`controllers.design` (collocated rate sensors).
"""
from __future__ import annotations

import argparse
import dataclasses
import io
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..io import atomic_write_bytes, atomic_write_json, atomic_write_text
from ..presets.paper import (
    actuator_points_at,
    eq29_loads,
    output_points_at,
    paper_platform,
    platform_load_points,
    point_loads_at,
)
from .common import PLATFORM_HELP, Count, Real, Reals, add_command
from .core import load_model
from .damp_export import (
    check_number,
    controller_fmu,
    design_parameters,
    plant_fmu,
    preflight_folder,
    preflight_ssp,
    write_closed_loop_ssp,
)
from .damp_struts import StrutOptions, run_strut_damp

__all__ = ["DampOptions", "controller_fmu", "design_parameters", "plant_fmu", "preflight_folder", "preflight_ssp",
           "run_damp", "write_closed_loop_ssp"]

#: mass factors of the robust set (shell mass × 0.5, 1, 2)
MASS_FACTORS = (0.5, 1.0, 2.0)
STRUCTURAL_DAMPING = 0.005
STRUCTURES = ("static", "decentralised", "dynamic")
#: decentralised designs on the platform's sprung prismatic joints (controllers.design_struts)
STRUT_STRUCTURES = ("iff", "iff-hpf", "dvf", "inertial")
OBJECTIVES = ("h2", "min-damping")
SENSORS = ("platform-points", "rates")
#: sensors of the CasADi structures on a platform's actuated struts (vibmodel.commands.damp_struts)
STRUT_SENSOR_CHOICES = ("forces", "strut-rates")


@dataclasses.dataclass(frozen=True)
class DampOptions:
    """What ``vibmodel damp`` designs (defaults = the CLI's).

    Attributes
    ----------
    actuators : str
        ``"joints"`` (a force in every prismatic joint) or ``"points"`` (vertical and tangential
        forces at the three load points).
    structure, objective : str
        See :data:`STRUCTURES`, :data:`OBJECTIVES`.
    sensors : str or None
        ``"platform-points"`` (displacement and velocity of the three load points) or ``"rates"``
        (collocated joint / point rates); None: platform points for the static H2 design, rates otherwise.
    order : int or None
        Order of a dynamic controller (default: number of actuators).
    max_force : float or None
        Actuator force limit (N) under the paper's loads (eq. 29).
    structural_damping : float
        Modal damping ratio of the open loop.
    peak_reduction_db : float
        Required reduction of every resonance peak, dB (static H2 design).
    min_damping : float
        Damping ratio every closed-loop mode keeps (H2 designs).
    """

    actuators: str = "joints"
    structure: str = "static"
    objective: str = "h2"
    sensors: str | None = None
    order: int | None = None
    max_force: float | None = None
    structural_damping: float = STRUCTURAL_DAMPING
    peak_reduction_db: float = 18.0
    min_damping: float = 0.10

    def resolved_sensors(self) -> str:
        """The sensors actually used (see :attr:`sensors`)."""
        if self.sensors is not None:
            return self.sensors
        return "platform-points" if (self.structure, self.objective) == ("static", "h2") else "rates"

    def validated(self) -> DampOptions:
        """Self, or InputError naming the option (checked before any long computation)."""
        _choice("--actuators", self.actuators, ("joints", "points"))
        _choice("--structure", self.structure, STRUCTURES + STRUT_STRUCTURES)
        if self.objective not in OBJECTIVES:
            raise InputError("--objective", f"--structure {self.structure} takes {', '.join(OBJECTIVES)} "
                             f"(transmissibility is for the strut structures {', '.join(STRUT_STRUCTURES)}), "
                             f"got {self.objective!r}")
        if self.sensors is not None:
            _choice("--sensors", self.sensors, SENSORS)
        if self.resolved_sensors() == "platform-points" and (self.structure, self.objective) != ("static", "h2"):
            raise InputError("--sensors", f"platform-points feed the static H2 design only, got --structure "
                             f"{self.structure} --objective {self.objective}; use --sensors rates")
        if self.order is not None and (self.structure != "dynamic" or self.order < 1):
            raise InputError("--order", f"is an integer >= 1 for --structure dynamic, got {self.order} "
                             f"with --structure {self.structure}")
        check_number("--max-force", self.max_force, 0.0, math.inf, optional=True, open_low=True, open_high=True)
        check_number("--structural-damping", self.structural_damping, 0.0, 1.0, open_high=True)
        check_number("--peak-reduction-db", self.peak_reduction_db, 0.0, 200.0)
        check_number("--min-damping", self.min_damping, 0.0, 0.9, open_high=True)
        return self


def _choice(field: str, value: Any, allowed: tuple) -> None:
    if value not in allowed:
        raise InputError(field, f"must be one of {', '.join(allowed)}, got {value!r}")


def scaled_mass(platform: Any, factor: float) -> Any:
    """The platform with its body's mass and inertia multiplied by ``factor``."""
    b = platform.body
    inertia: Any = tuple(np.asarray(b.inertia, dtype=float) * factor) if not np.isscalar(b.inertia) else \
        float(np.asarray(b.inertia, dtype=float)) * factor
    return dataclasses.replace(platform, body=dataclasses.replace(b, mass=b.mass * factor, inertia=inertia))


# --------------------------------------------------------------- the paper's sites on any platform
def paper_signals(platform: Any) -> tuple[tuple, tuple, Any, tuple]:
    """``(point loads F1 F2 F3, output points A1 A2 A3, eq. 29 loads, six point actuators)`` at the
    load points of ``platform`` (the body points of its first three chains; :mod:`vibmodel.presets.paper`)."""
    from controllers import PointActuator
    pts = platform_load_points(platform)
    forces = point_loads_at(pts)
    loads = eq29_loads(0.0, point_loads=forces)      # l would only place the default point loads: given here
    acts = tuple(PointActuator(n, P, d) for n, P, d in actuator_points_at(pts))
    return forces, output_points_at(pts), loads, acts


# ------------------------------------------------------------------------------------ design
def design_plants(platform: Any, opts: DampOptions) -> tuple[list, Any]:
    """The plants of the robust set (shell mass × :data:`MASS_FACTORS`) and the loads."""
    from controllers import plant
    forces, outputs, loads, points = paper_signals(platform)
    acts = "joints" if opts.actuators == "joints" else points
    if opts.resolved_sensors() == "platform-points":
        sensors: tuple = ("platform_point", "platform_point_rate")
    else:
        sensors = ("joint_rate",) if opts.actuators == "joints" else ("point_rate",)
    kw: dict[str, Any] = dict(actuators=acts, sensors=sensors, disturbances=forces, performance=("points",), points=outputs,
              damping=opts.structural_damping)
    return [plant(scaled_mass(platform, f).model(), **kw) for f in MASS_FACTORS], loads


#: the API's parameter names → the CLI options, for the designs' error messages
CLI_FIELDS = {"min_damping": "--min-damping", "max_force": "--max-force", "peak_reduction_db": "--peak-reduction-db",
              "order": "--order", "structure": "--structure", "sensors": "--sensors", "actuators": "--actuators"}


def run_design(plants: list, loads: Any, opts: DampOptions) -> Any:
    """The controller of ``opts`` for the nominal plant, robust over the others (errors name the CLI option)."""
    try:
        return _design(plants, loads, opts)
    except InputError as e:
        raise InputError(CLI_FIELDS.get(e.path, e.path), e.message) from None


def _design(plants: list, loads: Any, opts: DampOptions) -> Any:
    from controllers import design, h2_design
    i = MASS_FACTORS.index(1.0)
    p, robust = plants[i], [q for k, q in enumerate(plants) if k != i]
    if opts.resolved_sensors() == "platform-points":
        return h2_design(p, robust=robust, min_damping=opts.min_damping, max_force=opts.max_force, loads=loads,
                         peak_reduction_db=opts.peak_reduction_db)
    return design(p, opts.structure, opts.objective, order=opts.order, max_force=opts.max_force, loads=loads,
                  robust=robust, min_damping=opts.min_damping if opts.objective == "h2" else 0.02)


def _npz(**arrays: Any) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def write_outputs(out: Path, plants: list, d: Any, analysis: dict, html: str) -> None:
    """controller.npz, closed_loop.npz, controller.fmu, damp_report.html, damp.json (atomic writes)."""
    from controllers import closed_loop
    p = plants[MASS_FACTORS.index(1.0)]
    K = d.controller
    cl = closed_loop(p, K)
    out.mkdir(parents=True, exist_ok=True)
    controller_fmu(K, p, out / "controller.fmu", d)      # first: the step that compiles C, most likely to fail
    atomic_write_bytes(out / "controller.npz", _npz(A=np.asarray(K.A).reshape(K.nstates, K.nstates),
                                                    B=np.asarray(K.B).reshape(K.nstates, K.ninputs),
                                                    C=np.asarray(K.C).reshape(K.noutputs, K.nstates),
                                                    D=np.asarray(K.D), inputs=np.array(K.input_labels),
                                                    outputs=np.array(K.output_labels)))
    atomic_write_bytes(out / "closed_loop.npz", _npz(A=np.asarray(cl.A), B=np.asarray(cl.B), C=np.asarray(cl.C),
                                                     D=np.asarray(cl.D), inputs=np.array(cl.input_labels),
                                                     outputs=np.array(cl.output_labels),
                                                     states=np.array(cl.state_labels)))
    atomic_write_text(out / "damp_report.html", html)
    atomic_write_json(out / "damp.json", analysis)


def run_damp(platform: Any, out: Path, opts: DampOptions | None = None, ssp: Path | None = None) -> dict:
    """Design, verify and write the outputs into the folder ``out`` (and the SSP archive ``ssp``);
    returns the JSON summary."""
    from vibmodel.report.damping import analyse, render  # imports controllers (python-control, casadi)
    opts = (opts or DampOptions()).validated()
    out = preflight_folder(Path(out))
    plants, loads = design_plants(platform, opts)
    d = run_design(plants, loads, opts)
    masses = [platform.body.mass * f for f in MASS_FACTORS]
    a = analyse(plants, masses, MASS_FACTORS.index(1.0), d, loads)
    a.update(structure=d.structure, objective=d.objective, sensors=opts.resolved_sensors(), actuators=opts.actuators,
             order=int(d.controller.nstates), iterations=d.iterations, status=d.status, ipopt_success=d.success,
             design_time_s=d.solve_time, structural_damping=opts.structural_damping, controller_fmu="controller.fmu")
    html = render(a, d, plants[MASS_FACTORS.index(1.0)], f"Active damping: {d.structure} {d.objective}, "
                  f"{opts.actuators} actuators, {opts.resolved_sensors()} sensors", opts.structural_damping)
    write_outputs(out, plants, d, a, html)
    if ssp is not None:
        write_closed_loop_ssp(ssp, plants[MASS_FACTORS.index(1.0)], d.controller, opts, platform.body.mass,
                              f"{d.structure} {d.objective}")
        a["ssp"] = str(ssp)
    return a


# ------------------------------------------------------------------------------------ CLI
EXAMPLE = """vibmodel damp paper:iv -o damp_out            # robust H2 static feedback on A1..A3 (the default)
vibmodel damp paper:iv --structure dynamic --objective min-damping --order 3 -o damp_dyn
vibmodel damp paper:iv --actuators points --max-force 5 -o damp_pts --json"""


def add_design_arguments(p: argparse.ArgumentParser) -> None:
    """The design options of ``vibmodel damp`` (shared with ``vibmodel ssp``)."""
    p.add_argument("--actuators", choices=("joints", "points"), default="joints",
                   help="joints: a force in every prismatic joint of the elastic chains (N); points: a vertical "
                   "and a tangential force at each load point (6 forces, N) (default: joints)")
    p.add_argument("--structure", choices=STRUCTURES + STRUT_STRUCTURES, default="static",
                   help="controller structure: static gain u = -K y, decentralised joint dampers, or dynamic "
                   "of order --order; or one gain on the sprung prismatic joints (actuated struts): iff "
                   "u = (g/s) N (N the strut tension), iff-hpf u = g/(s + w_c) N, dvf u = -c dx/dt, inertial "
                   "u = -g v_a (v_a: absolute velocity along the strut at its platform end) (default: static)")
    p.add_argument("--objective", choices=OBJECTIVES + ("transmissibility",), default=None,
                   help="h2: smallest H2 norm from the loads to the platform motion with every mode damped "
                   ">= --min-damping (strut structures: wrench -> platform velocity); min-damping: largest smallest "
                   "damping ratio; transmissibility (strut structures): smallest peak of the base -> platform "
                   "transmissibility over --band (default: h2; min-damping for the strut structures)")
    p.add_argument("--sensors", choices=SENSORS + STRUT_SENSOR_CHOICES, default=None,
                   help="platform-points: displacement (m) and velocity (m/s) of the three load points (static "
                   "H2 only); rates: the collocated joint rates (m/s) or point velocities (m/s) "
                   "(default: platform-points for static h2, rates otherwise); on actuated struts, with --structure "
                   "static/decentralised/dynamic: forces (the load cells, integrated: decentralised = IFF) or "
                   "strut-rates (the struts' relative velocities)")
    p.add_argument("--order", type=Count(1, 100, "states"), default=None,
                   help="number of states of a dynamic controller (default: number of actuators)")
    p.add_argument("--max-force", type=Real("N", 0.0, 1e12, lo_open=True), default=None,
                   help="limit on every actuator's steady-state peak force under the paper's loads (eq. 29), N "
                   "(default: no limit)")
    p.add_argument("--peak-reduction-db", type=Real("dB", 0.0, 200.0), default=18.0,
                   help="required reduction of every resonance peak (static h2 design)")
    p.add_argument("--min-damping", type=Real("dimensionless", 0.0, 0.9, hi_open=True), default=0.10,
                   help="damping ratio every closed-loop mode keeps in the h2 designs")
    p.add_argument("--structural-damping", type=Real("dimensionless", 0.0, 1.0, hi_open=True),
                   default=STRUCTURAL_DAMPING, help="modal structural damping ratio of the plant (open-loop reference)")


def design_options(args: argparse.Namespace) -> DampOptions:
    """The validated :class:`DampOptions` of parsed :func:`add_design_arguments` options."""
    return DampOptions(args.actuators, args.structure, args.objective or "h2", args.sensors, args.order, args.max_force,
                       args.structural_damping, args.peak_reduction_db, args.min_damping).validated()


def register(sub: Any) -> None:
    """Add the ``damp`` sub-command."""
    p = add_command(sub, "damp", EXAMPLE, _cmd, details="Writes controller.npz, controller.fmu, closed_loop.npz, damp_report.html "
                    "and damp.json into the output folder. The loads are the paper's F1 F2 F3 (eq. 27, 29) at the "
                    "body points of the first three chains; the robust set scales the shell mass by 0.5, 1 and 2.")
    p.add_argument("file", help=PLATFORM_HELP + "; needs at least 3 chains")
    add_design_arguments(p)
    p.add_argument("-o", "--output", required=True, help="output folder (created if missing; must not be a file)")
    p.add_argument("--ssp", default=None, help="also write plant + controller as an SSP 1.0 archive (.ssp) at this "
                   "path (see vibmodel ssp; communication step 1e-4 s)")
    p.add_argument("--json", action="store_true", help="print the JSON summary instead of one line")
    p.add_argument("--mass-scales", type=Reals(Real("dimensionless", 0.0, 1e3, lo_open=True), tuple(range(1, 11))),
                   default="0.5,1,2", help="strut structures: body mass and inertia factors of the robust set, "
                   "comma-separated (default: 0.5,1,2; 1 = nominal only)")
    p.add_argument("--corner", type=Real("1/s", 0.0, 1e12, lo_open=True), default=None,
                   help="iff-hpf: high-pass corner pulsation w_c, 1/s (default: optimised)")
    p.add_argument("--band", type=Reals(Real("1/s", 0.0, 1e12, lo_open=True), (2,)), default=None,
                   help="--objective transmissibility: band LOW,HIGH (1/s) of the peak (default: a third of the lowest "
                   "to three times the highest open-loop pulsation)")
    p.add_argument("--struts", default=None,
                   help="strut structures: the actuated prismatic joints, comma-separated names or chain.joint "
                   "(default: every prismatic joint with a stiffness)")


def _strut_cmd(args: argparse.Namespace) -> int:
    scales = args.mass_scales if isinstance(args.mass_scales, tuple) else \
        Reals(Real("dimensionless", 0.0, 1e3, lo_open=True), tuple(range(1, 11)))(args.mass_scales)
    struts = tuple(v.strip() for v in args.struts.split(",")) if args.struts else None
    opts = StrutOptions(args.structure, args.objective or "min-damping", args.structural_damping, tuple(scales),
                        args.corner, args.band, struts, args.sensors, args.order).validated()
    out = preflight_folder(Path(args.output))
    ssp = preflight_ssp(Path(args.ssp), "--ssp") if args.ssp is not None else None
    s = run_strut_damp(load_model(args.file)[0], out, opts, ssp=ssp)
    if opts.sensors is not None:
        print(json.dumps(s, indent=2) if args.json else
              f"{args.structure} on {opts.sensors} ({opts.objective}): worst-case min damping ratio "
              f"{s['worst_case_min_damping_ratio']:.4f} (one-gain design {s['one_gain_reference_worst_case']:.4f}); "
              f"IPOPT {s['status']}; wrote {args.output}")
        return 0
    print(json.dumps(s, indent=2) if args.json else
          f"{args.structure} ({opts.objective}): gain {s['gain']:.6g} {s['gain_unit']}, worst-case min damping ratio "
          f"{s['worst_case_min_damping_ratio']:.4f} (mass scale {s['worst_case_scale']:g}; nominal "
          f"{s['nominal_min_damping_ratio']:.4f}), {len(s['zero_frequency_poles'])} zero-frequency poles; "
          f"stability {s['stability']}; wrote {args.output}")
    return 0


def _cmd(args: argparse.Namespace) -> int:
    if args.structure in STRUT_STRUCTURES or args.sensors in STRUT_SENSOR_CHOICES:
        return _strut_cmd(args)
    opts = design_options(args)
    out = preflight_folder(Path(args.output))
    ssp = preflight_ssp(Path(args.ssp), "--ssp") if args.ssp is not None else None
    s = run_damp(load_model(args.file)[0], out, opts, ssp=ssp)
    if s["margins"].get("disk_margin_note"):
        print(f"vibmodel damp: warning: disk margin {s['margins']['disk_margin_note']}", file=sys.stderr)
    print(json.dumps(s, indent=2) if args.json else
          f"worst-case min damping ratio {s['worst_case_min_damping_ratio']:.4f} "
          f"(shell mass {s['worst_case_mass']:g} kg; nominal {s['nominal_min_damping_ratio']:.4f}), smallest peak "
          f"reduction {min(s['peak_reduction_db']):.1f} dB; IPOPT {s['status']}, {s['iterations']} iterations; "
          f"wrote {args.output}")
    return 0


def step_damping(out: Path, log: Callable[[str], None]) -> dict:
    """Demo stage: case (iv), robust H2 design on the B_i joints; outputs in ``out/damping``."""
    s = run_damp(paper_platform(0.2, (0.03, 0.01, 0.02)), Path(out) / "damping")
    log(f"damping: case (iv) worst-case min closed-loop damping {s['worst_case_min_damping_ratio']:.4f} "
        f"({s['worst_case_mass']:g} kg), smallest peak reduction {min(s['peak_reduction_db']):.1f} dB, "
        f"IPOPT {s['status']}")
    return dict(worst_case_min_damping_ratio=s["worst_case_min_damping_ratio"],
                nominal_min_damping_ratio=s["nominal_min_damping_ratio"],
                min_peak_reduction_db=min(s["peak_reduction_db"]), design_time_s=s["design_time_s"],
                ipopt_status=s["status"], folder="damping")
