"""``vibmodel damp FILE --structure iff|iff-hpf|dvf``: the strut design's files (SI units).

Writes into the output folder: ``damp.json`` (:meth:`controllers.StrutDesign.to_dict` plus the
platform's name and the structural damping), ``root_locus.json`` (:meth:`controllers.RootLocus.to_dict`),
``root_locus.png`` (the locus, chosen gain marked) and ``controller.npz`` (``A B C D inputs outputs``).
"""
from __future__ import annotations

import io
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vibmodel.io import atomic_write_bytes, atomic_write_text

from .iff import StrutDesign, design_struts
from .struts import strut_plant


def _png(d: StrutDesign, title: str) -> bytes:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(6.4, 4.8))
    d.root_locus.plot(fig.gca(), title=title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def _npz(d: StrutDesign) -> bytes:
    K = d.controller
    buf = io.BytesIO()
    np.savez(buf, A=np.asarray(K.A).reshape(K.nstates, K.nstates), B=np.asarray(K.B).reshape(K.nstates, K.ninputs),
             C=np.asarray(K.C).reshape(K.noutputs, K.nstates), D=np.asarray(K.D).reshape(K.noutputs, K.ninputs),
             inputs=np.array(K.input_labels), outputs=np.array(K.output_labels))
    return buf.getvalue()


def run_strut_damp(platform: Any, out: Path, structure: str, structural_damping: float = 0.005,
                   mass_scales: Sequence[float] | None = None, corner: float | None = None,
                   actuators: Sequence[str] | None = None) -> dict:
    """Design ``structure`` on every sprung prismatic joint of ``platform`` (or ``actuators``), write the
    files (module docstring) into ``out`` and return the JSON summary."""
    plant = strut_plant(platform.model(), actuators=actuators, damping=structural_damping)
    d = design_struts(plant, structure, mass_scales=mass_scales, corner=corner)
    summary = d.to_dict()
    summary.update(platform=getattr(platform, "name", ""), structural_damping=structural_damping,
                   design_time_s=d.solve_time, files=["damp.json", "root_locus.json", "root_locus.png", "controller.npz"])
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out / "controller.npz", _npz(d))
    atomic_write_bytes(out / "root_locus.png", _png(d, f"{structure}: gain {d.gain:.4g} {d.gain_unit}"))
    atomic_write_text(out / "root_locus.json", json.dumps(d.root_locus.to_dict()))
    atomic_write_text(out / "damp.json", json.dumps(summary, indent=2))
    return summary
