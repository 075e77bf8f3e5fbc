"""``vibmodel frf`` and ``vibmodel transmissibility``: exact frequency responses as CSV / JSON and PNG.

``frf FILE --input F_Z --output delta_Z``: any input → output pair of the state space (wrench ``F_X …
M_Z`` or base accelerations ``base_*_ddot``; displacements, rates, accelerations, absolute
accelerations ``abs_*_ddot``), magnitude in dB re 1 output unit per input unit, phase in degrees.
``transmissibility FILE``: ``T(ω)`` from rigid base motion to the platform's absolute motion (the 36
channels, dimensionless), its direct channels plotted with the strut modes marked.
"""
from __future__ import annotations

import argparse
import io
import json
from typing import Any

import numpy as np

from ..analysis.transfer import frf, transmissibility
from ..errors import InputError
from ..io import atomic_write_bytes, atomic_write_text
from ..mechanics.screws import DELTA_LABELS
from .common import DAMPING, PLATFORM_HELP, Count, Real, add_command, check_output_file
from .core import load_model

OMEGA = Real("1/s", 0.0, 1e9, lo_open=True)
N_POINTS = Count(2, 100_000, "pulsations")


def register_frf(sub: Any) -> None:
    """Register ``frf``."""
    p = add_command(sub, "frf", "vibmodel frf hexapod.toml --input F_Z --output delta_Z -o frf.csv --plot frf.png", _frf)
    _common(p)
    p.add_argument("--input", required=True, help="input signal: F_X … M_Z (N, N·m) or base_theta_X_ddot … "
                                                  "base_delta_Z_ddot (rad/s², m/s²)")
    p.add_argument("--output", required=True, help="output signal: theta_X … delta_Z, *_dot, *_ddot, abs_*_ddot")


def register_transmissibility(sub: Any) -> None:
    """Register ``transmissibility``."""
    p = add_command(sub, "transmissibility", "vibmodel transmissibility hexapod.toml -o T.csv --plot T.png", _trans)
    _common(p)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", help=PLATFORM_HELP)
    p.add_argument("--omega-min", type=OMEGA, default=None, help="lowest pulsation, 1/s (default: a twentieth "
                                                                 "of the lowest mode)")
    p.add_argument("--omega-max", type=OMEGA, default=None, help="highest pulsation, 1/s (default: three times "
                                                                 "the highest platform mode)")
    p.add_argument("--points", type=N_POINTS, default=1000, help="number of pulsations (log-spaced), count")
    p.add_argument("--damping", type=DAMPING, default=0.005, metavar="ZETA",
                   help="modal damping ratio of every mode, dimensionless (the joints' own dampers always act)")
    p.add_argument("--strut-order", type=Count(2, 64, "bubbles"), default=None,
                   help="bubbles per field of the bars with mass (default: automatic)")
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    p.add_argument("-o", "--out", dest="csv", default=None, help="write the result as CSV")
    p.add_argument("--plot", default=None, help="write a PNG (magnitude in dB, pulsation and frequency axes)")


def _setup(args: argparse.Namespace) -> tuple[Any, Any, np.ndarray]:
    for path, option in ((args.csv, "-o/--out"), (args.plot, "--plot")):
        if path:
            check_output_file(path, option)
    _, model = load_model(args.file, strut_order=args.strut_order)
    md = model.modes()
    p = np.asarray(md.eigenpulsations)
    nonzero = p[p > 0]
    platform = [x for x, k in zip(p, md.labels, strict=True) if k == "platform" and x > 0]
    lo = args.omega_min or (0.05 * float(nonzero.min()) if nonzero.size else 1.0)
    hi = args.omega_max or (3.0 * float(max(platform)) if platform else 100.0 * lo)
    if not lo < hi:
        raise InputError("--omega-min", f"must be below --omega-max ({hi!r} 1/s), got {lo!r}")
    return model, md, np.geomspace(lo, hi, args.points)


def _strut_modes(md: Any) -> list[float]:
    return sorted(float(x) for x, k in zip(md.eigenpulsations, md.labels, strict=True) if k.startswith("strut"))


def _frf(args: argparse.Namespace) -> int:
    model, md, omega = _setup(args)
    inputs = ["base"] if args.input.startswith("base_") else ["wrench"]
    outputs = ("displacement", "rate", "acceleration")
    H, outs, ins = frf(model, omega, inputs=inputs, outputs=outputs, damping=args.damping)
    if args.input not in ins:
        raise InputError("--input", f"unknown input {args.input!r}; expected one of {ins}")
    if args.output not in outs:
        raise InputError("--output", f"unknown output {args.output!r}; expected one of {outs}")
    h = H[:, outs.index(args.output), ins.index(args.input)]
    cols = {"omega_rad_s": omega, "frequency_hz": omega / (2 * np.pi), "magnitude_db": 20 * np.log10(np.abs(h)),
            "phase_deg": np.degrees(np.angle(h)), "re": h.real, "im": h.imag}
    _emit(args, cols, {"input": args.input, "output": args.output, "strut_modes": _strut_modes(md)},
          [(f"{args.input} → {args.output}", h)], md)
    return 0


def _trans(args: argparse.Namespace) -> int:
    model, md, omega = _setup(args)
    T = transmissibility(model, omega, damping=args.damping)
    cols: dict = {"omega_rad_s": omega, "frequency_hz": omega / (2 * np.pi)}
    for i, o in enumerate(DELTA_LABELS):
        for j, b in enumerate(DELTA_LABELS):
            cols[f"{o}/base_{b}.re"] = T[:, i, j].real
            cols[f"{o}/base_{b}.im"] = T[:, i, j].imag
    _emit(args, cols, {"strut_modes": _strut_modes(md), "T0_is_identity": bool(np.allclose(
        T[0], np.eye(6), atol=1e-6)) if omega[0] < 1e-3 * omega[-1] else None},
          [(f"base {c} → {c}", T[:, k, k]) for k, c in enumerate(DELTA_LABELS)], md)
    return 0


def _emit(args: argparse.Namespace, cols: dict, meta: dict, curves: list, md: Any) -> None:
    """CSV, JSON on stdout and the PNG, as asked."""
    if args.csv:
        buf = io.StringIO()
        buf.write(",".join(cols) + "\n")
        for row in zip(*cols.values(), strict=True):
            buf.write(",".join(f"{float(v):.17g}" for v in row) + "\n")
        atomic_write_text(args.csv, buf.getvalue(), "-o/--out")
    if args.plot:
        atomic_write_bytes(args.plot, _png(cols["omega_rad_s"], curves, meta["strut_modes"]), "--plot")
    if args.json:
        print(json.dumps({**meta, **{k: [float(x) for x in v] for k, v in cols.items()}}, allow_nan=False))
    else:
        print(f"{len(cols['omega_rad_s'])} pulsations from {cols['omega_rad_s'][0]:.4g} to "
              f"{cols['omega_rad_s'][-1]:.4g} 1/s; strut modes marked: {len(meta['strut_modes'])}")


def _png(omega: np.ndarray, curves: list, struts: list[float]) -> bytes:
    """Magnitude (dB re 1 SI unit per unit) of ``curves`` against pulsation (1/s) and frequency (Hz)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for label, h in curves:
        ax.semilogx(omega, 20 * np.log10(np.maximum(np.abs(h), 1e-300)), label=label)
    for k, w in enumerate(s for s in struts if omega[0] <= s <= omega[-1]):
        ax.axvline(w, color="#b22", ls=":", lw=1, label="strut modes" if k == 0 else None)
    ax.set_xlabel("pulsation ω (1/s)")
    ax.set_ylabel("magnitude (dB re 1 SI unit per unit)")
    two_pi = 2 * np.pi
    top = ax.secondary_xaxis("top", functions=(lambda w: np.asarray(w) / two_pi, lambda f: np.asarray(f) * two_pi))
    top.set_xlabel("frequency (Hz)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()
