"""Bit-exact snapshot of what the platform-file layer produces, to compare two versions of the code.

Two steps, run from the repository root with the code under test first on the path::

    PYTHONPATH=$PWD python tools/snapshot_models.py corpus DIR        # write the corpus of files once
    PYTHONPATH=$PWD python tools/snapshot_models.py snapshot DIR OUT.json

``corpus`` writes the platform files: every preset variant ``vibmodel paper-config`` /
``hexapod-config`` writes (the paper cases i–iv and load cases 1–7, both readings, each rigid chain;
hexapod leg and actuator variants), ~50 random hexapods of
:func:`vibmodel.presets.hexapod.hexapod_platform` written by ``vibmodel.dumps``, and mutated files of
``tests/fuzz_platform.py`` (seeded) — each exactly as the code of that moment writes it, so that the
same bytes are read by both versions. ``snapshot`` loads every file and records, with the exact bits
of every float (``float.hex``): the ``Model`` arrays, the eigenpulsations, the text ``dumps`` writes
back, or the error message (class and text) when the file is refused. Two snapshots are compared with
``cmp`` or ``diff``.
"""
from __future__ import annotations

import json
import math
import random
import sys
from pathlib import Path
from typing import Any

import numpy as np

import vibmodel

MODEL_ARRAYS = ("U", "mass", "stiffness", "eta_M", "eta_K", "chain_factor", "mechanism", "stiffness_factor",
                "reference_point", "ref_mass", "ref_factor", "ref_to_coordinates")


def _bits(a: Any) -> Any:
    """Nested lists of ``float.hex`` strings of an array (shape kept)."""
    arr = np.asarray(a, dtype=float)
    return {"shape": list(arr.shape), "hex": [float(x).hex() for x in arr.ravel()]}


def preset_platforms() -> dict[str, vibmodel.Platform]:
    """Every preset variant the ``paper-config`` / ``hexapod-config`` commands write, by a file name."""
    from vibmodel.commands.core import paper_geometry
    out: dict[str, vibmodel.Platform] = {}
    for case in ("i", "ii", "iii", "iv", "1", "2", "3", "4", "5", "6", "7"):
        l, d = paper_geometry(case, f"paper:{case}")
        for reading in ("consistent", "published"):
            for rigid in (None, 1, 2, 3):
                out[f"paper_{case}_{reading}_rigid{rigid}"] = vibmodel.paper_platform(l, d, rigid_chain=rigid,
                                                                                      reading=reading)
    for legs in ("UPS", "SPS"):
        for actuator in ("locked", "free"):
            for rigid in (None, 0, 3):
                out[f"hexapod_{legs}_{actuator}_rigid{rigid}"] = vibmodel.hexapod_platform(
                    legs=legs, actuator=actuator, rigid_leg=rigid)
    out["hexapod_default"] = vibmodel.hexapod_platform()
    return out


def random_hexapods(n: int = 50, seed: int = 20) -> dict[str, vibmodel.Platform]:
    """``n`` seeded random hexapods (geometry, legs, sections, moduli, body)."""
    from vibmodel.presets.hexapod import hexapod_platform
    rng = random.Random(seed)
    out = {}
    for k in range(n):
        d = rng.uniform(0.005, 0.05)
        plat = hexapod_platform(
            base_radius=rng.uniform(0.2, 1.0), platform_radius=rng.uniform(0.1, 0.6), height=rng.uniform(0.2, 1.5),
            base_half_angle=math.radians(rng.uniform(3, 25)), platform_half_angle=math.radians(rng.uniform(3, 25)),
            legs=rng.choice(["UPS", "SPS"]), actuator=rng.choice(["locked", "locked", "free"]), strut_diameter=d,
            cylinder_diameters=rng.choice([None, (2.5 * d, 1.2 * d)]), E=rng.uniform(5e10, 3e11),
            G=rng.uniform(2e10, 1.2e11), mass=rng.uniform(1.0, 200.0),
            inertia=rng.choice([None, (rng.uniform(0.5, 2), rng.uniform(0.5, 2), rng.uniform(1, 3))]),
            centre=rng.choice([(0.0, 0.0, 0.0), (rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.2, 0.2))]),
            rigid_leg=rng.choice([None, None, None, rng.randrange(6)]))
        out[f"random_hexapod_{k:02d}"] = plat
    return out


def fuzzed_texts(n: int = 400, seed: int = 13) -> dict[str, str]:
    """``n`` seeded mutated platform files of ``tests/fuzz_platform.py`` (valid and invalid)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    import fuzz_platform
    rng = random.Random(seed)
    chooser, bases = fuzz_platform.RandomChooser(rng), fuzz_platform.base_documents()
    return {f"fuzz_{k:03d}": fuzz_platform.mutated_file(chooser, bases) for k in range(n)}


def write_corpus(directory: Path) -> int:
    """Write the corpus files into ``directory``; returns their count."""
    directory.mkdir(parents=True, exist_ok=True)
    texts = {name: vibmodel.dumps(p) for name, p in {**preset_platforms(), **random_hexapods()}.items()}
    texts.update(fuzzed_texts())
    for name, text in texts.items():
        (directory / f"{name}.toml").write_bytes(text.encode("utf-8", "surrogatepass"))
    return len(texts)


def record(path: Path) -> dict:
    """What loading ``path`` gives: the model's arrays, eigenpulsations and written text, or the error."""
    try:
        plat = vibmodel.load(path)
    except vibmodel.VibmodelError as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
    out: dict[str, Any] = {"dumps": vibmodel.dumps(plat)}
    try:
        model = plat.model()
        out["coordinates"] = list(model.coordinates)
        out.update({name: _bits(getattr(model, name)) for name in MODEL_ARRAYS})
        out["eigenpulsations"] = _bits(model.modes().eigenpulsations)
    except vibmodel.VibmodelError as exc:
        out["model_error"] = f"{type(exc).__name__}: {exc}"
    return out


def snapshot(directory: Path) -> dict:
    """:func:`record` of every ``*.toml`` file of ``directory``, by file name."""
    return {p.name: record(p) for p in sorted(directory.glob("*.toml"))}


def main(argv: list[str]) -> int:
    if len(argv) == 2 and argv[0] == "corpus":
        print(f"wrote {write_corpus(Path(argv[1]))} files to {argv[1]}")
        return 0
    if len(argv) == 3 and argv[0] == "snapshot":
        snap = snapshot(Path(argv[1]))
        Path(argv[2]).write_text(json.dumps(snap, indent=0, sort_keys=True))
        ok = sum("error" not in r for r in snap.values())
        print(f"{len(snap)} files: {ok} loaded, {len(snap) - ok} refused; written to {argv[2]}")
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
