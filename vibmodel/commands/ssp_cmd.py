"""``vibmodel ssp``: the closed loop of ``vibmodel damp`` (plant FMU + controller FMU) as an SSP 1.0 archive.

The controller is designed with the defaults of ``vibmodel damp`` (the same options), or loaded from
the ``controller.npz`` that ``vibmodel damp`` wrote (``--controller``; the design options then only
choose the plant, which must have the controller's measurements and actuators).
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from .common import DURATION, PLATFORM_HELP, Real, add_command
from .core import load_model
from .damp import (
    MASS_FACTORS,
    STRUT_SENSOR_CHOICES,
    STRUT_STRUCTURES,
    add_design_arguments,
    design_options,
    design_plants,
    preflight_ssp,
    run_design,
    write_closed_loop_ssp,
)


def load_controller(path: Path) -> Any:
    """The controller ``u = C x + D y`` of a ``controller.npz`` written by ``vibmodel damp``."""
    import control
    try:
        with np.load(path, allow_pickle=False) as z:
            A, B, C, D = (np.asarray(z[k], dtype=float) for k in "ABCD")
            ins, outs = [str(x) for x in z["inputs"]], [str(x) for x in z["outputs"]]
    except (OSError, KeyError, ValueError) as e:
        raise InputError("--controller", f"cannot read a controller.npz (A B C D inputs outputs) from "
                         f"{str(path)[:80]}: {e}") from None
    if D.shape != (len(outs), len(ins)) or not np.all(np.isfinite(D)):
        raise InputError("--controller", f"D must be a finite {len(outs)}x{len(ins)} matrix, got shape {D.shape}")
    nx = A.shape[0]
    return control.ss(A.reshape(nx, nx), B.reshape(nx, len(ins)), C.reshape(len(outs), nx), D,
                      inputs=ins, outputs=outs, states=[f"xc_{i}" for i in range(nx)])


def check_controller(K: Any, plant: Any) -> None:
    """InputError unless the controller reads plant measurements and drives exactly the plant's actuators."""
    unknown = [y for y in K.input_labels if y not in plant.measurements]
    if unknown:
        raise InputError("--controller", f"inputs {unknown[:4]} are not measurements of the plant "
                         f"({list(plant.measurements)[:4]} ...); give the design options it was made with")
    if list(K.output_labels) != list(plant.controls):
        raise InputError("--controller", f"outputs must be {list(plant.controls)}, got {list(K.output_labels)}")


def _cmd(args: argparse.Namespace) -> int:
    if args.structure in STRUT_STRUCTURES or args.sensors in STRUT_SENSOR_CHOICES:
        what = f"--structure {args.structure}" + (f" --sensors {args.sensors}" if args.sensors else "")
        raise InputError("--structure", f"the actuated-strut designs ({what}) write their SSP archive with "
                         f"vibmodel damp FILE {what} -o DIR --ssp PATH")
    opts = design_options(args)
    out = preflight_ssp(Path(args.output), "--output")
    if not (math.isfinite(args.stop_time) and args.stop_time >= args.step):
        raise InputError("--stop-time", f"must be >= --step ({args.step:g} s), got {args.stop_time!r}")
    platform, _ = load_model(args.file)
    plants, loads = design_plants(platform, opts)
    plant = plants[MASS_FACTORS.index(1.0)]
    if args.controller is not None:
        K = load_controller(Path(args.controller))
        check_controller(K, plant)
        label = f"loaded ({Path(args.controller).name})"
    else:
        d = run_design(plants, loads, opts)
        K, label = d.controller, f"{d.structure} {d.objective}"
    a = write_closed_loop_ssp(out, plant, K, opts, platform.body.mass, label, step=args.step,
                              stop_time=args.stop_time)
    summary = dict(ssp=str(out), controller=label, connections=[f"{s}.{c} -> {e}.{f}" for s, c, e, f in a.connections],
                   unconnected_inputs=[f"{c}.{n}" for c, n in a.unconnected_inputs], step=args.step,
                   stop_time=args.stop_time)
    print(json.dumps(summary, indent=2) if args.json else
          f"wrote {args.output}: plant + controller ({label}), {len(a.connections)} connections, unconnected "
          f"disturbance inputs {' '.join(n for _, n in a.unconnected_inputs)}; step {args.step:g} s")
    return 0


EXAMPLE = """vibmodel ssp paper:iv -o closed_loop.ssp                  # design with the defaults of vibmodel damp
vibmodel ssp paper:iv --controller damp_out/controller.npz -o closed_loop.ssp"""


def register(sub: Any) -> None:
    """Add the ``ssp`` sub-command."""
    p = add_command(sub, "ssp", EXAMPLE, _cmd,
                    details="The archive holds SystemStructure.ssd, resources/plant.fmu, resources/controller.fmu "
                    "and resources/design.ssv (and, for a static controller, resources/controller.ssv: its gains, "
                    "bound to the controller FMU's tunable parameters of the same names). Plant sensor outputs feed "
                    "the controller inputs of the same name, "
                    "the controller's forces (N) the plant's actuator inputs; the disturbance inputs F1 F2 F3 (N) "
                    "stay unconnected for the importer to drive. Runs in libcosim "
                    "(libcosimpy CosimExecution.from_ssp_file).")
    p.add_argument("file", help=PLATFORM_HELP + "; needs at least 3 chains")
    add_design_arguments(p)
    p.add_argument("--controller", default=None,
                   help="controller.npz written by vibmodel damp (default: design one with the options above)")
    p.add_argument("--step", type=Real("s", 0.0, 1.0, lo_open=True), default=1e-4,
                   help="communication step of the default experiment, s")
    p.add_argument("--stop-time", type=DURATION, default=0.5, help="stop time of the default experiment, s")
    p.add_argument("-o", "--output", required=True, help="the .ssp archive to write (written atomically)")
    p.add_argument("--json", action="store_true", help="print a JSON summary instead of one line")
