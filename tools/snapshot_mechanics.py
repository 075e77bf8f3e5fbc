"""Bit-level snapshot of the mechanics core, to prove a refactor changes no result.

Builds a corpus of platforms — the paper's platform for every case, both readings, all elastic and
each chain rigid; ~100 random hexapods (geometry, legs, actuator, centre, rigid leg); paper platforms
with other joints (chains carrying 0 … 6 wrenches) and with the centre of mass away from the chains
(the far-chain route); shifted copies
(``mechanics.platform.translated``, near and far from O, so the far-chain route runs); and a few
round trips through a platform file (the reader shares point objects) — and writes every array of
each :class:`~vibmodel.mechanics.platform.Model`, its chain stiffnesses and condition figures, its
modes (eigenpulsations, shapes) and a static response, as ``float.hex`` strings, to a JSON file.
An input the code refuses is recorded by its exception's type and message.

Usage::

    PYTHONPATH=$PWD python tools/snapshot_mechanics.py OUT.json           # write a snapshot
    PYTHONPATH=$PWD python tools/snapshot_mechanics.py OUT.json --compare BEFORE.json
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import replace
from typing import Any

import numpy as np

import vibmodel
from vibmodel.mechanics.joints import Joint
from vibmodel.mechanics.platform import Model, Platform, translated
from vibmodel.presets.hexapod import hexapod_platform
from vibmodel.presets.paper import PAPER_CASES

CASES: dict[str, dict[str, Any]] = PAPER_CASES
ARRAYS = ("U", "mass", "stiffness", "eta_M", "eta_K", "chain_factor", "mechanism", "stiffness_factor",
          "reference_point", "ref_mass", "ref_factor", "ref_to_coordinates")


def _hex(a: object) -> object:
    """Nested lists of ``float.hex`` (and None) for an array, a float or a sequence of them."""
    if a is None:
        return None
    if isinstance(a, (float, int, np.floating, np.integer)):
        return float(a).hex()
    arr = np.asarray(a, dtype=float)
    return {"shape": list(arr.shape), "hex": [float(v).hex() for v in arr.ravel()]}


def _guard(fn: Callable[[], object]) -> object:
    try:
        return fn()
    except Exception as exc:  # noqa: BLE001 - a refused input is a result to compare
        return {"error": type(exc).__name__, "message": str(exc)}


def _model_record(model: Model) -> dict:
    out: dict = {name: _hex(getattr(model, name)) for name in ARRAYS}
    out["coordinates"] = list(model.coordinates)
    out["units"] = list(model.units)
    out["chain_columns"] = list(model.chain_columns)
    out["chain_stiffness"] = [_hex(K) for K in model.chain_stiffness]
    out["condition"] = None if model.condition is None else {
        k: (_hex(v) if not isinstance(v, tuple) else [_hex(x) for x in v]) for k, v in vars(model.condition).items()}

    def modes() -> dict:
        md = model.modes()
        return {"eigenpulsations": _hex(md.eigenpulsations), "shapes": _hex(md.shapes),
                "shapes_delta": _hex(md.shapes_delta), "blocks": [list(b) for b in md.blocks],
                "degenerate": [list(g) for g in md.degenerate], "mechanism_dof": md.mechanism_dof}

    def static() -> dict:
        r = model.static([1.0, -2.0, -10.0, 0.3, 0.2, -0.1])
        return {"delta": _hex(r.delta), "q": _hex(r.coordinates),
                "wrenches": {k: _hex(v) for k, v in r.chain_wrenches.items()},
                "joints": {k: _hex(v) for k, v in r.joint_motions.items()},
                "reaction": _hex(r.rigid_reaction)}

    out["modes"] = _guard(modes)
    out["static"] = _guard(static)
    return out


def _record(platform: Platform) -> object:
    def build() -> object:
        return _model_record(platform.model())
    return _guard(build)


def _paper() -> Iterator[tuple[str, Platform]]:
    for case, spec in CASES.items():
        for reading in ("consistent", "published"):
            for rigid in (None, 1, 2, 3):
                yield (f"paper {case} {reading} rigid={rigid}",
                       vibmodel.paper_platform(spec["l"], spec["d"], rigid_chain=rigid, reading=reading))


def _hexapods(n: int, seed: int = 20) -> Iterator[tuple[str, Platform]]:
    rng = np.random.default_rng(seed)
    for k in range(n):
        kw: dict = dict(base_radius=float(rng.uniform(0.2, 1.5)), platform_radius=float(rng.uniform(0.1, 1.0)),
                  height=float(rng.uniform(0.2, 1.5)), base_half_angle=float(rng.uniform(0.02, 0.9)),
                  platform_half_angle=float(rng.uniform(0.02, 0.9)), legs=str(rng.choice(["UPS", "SPS"])),
                  actuator=str(rng.choice(["locked", "locked", "free"])),
                  strut_diameter=float(rng.uniform(0.005, 0.05)), mass=float(rng.uniform(1.0, 100.0)),
                  centre=tuple(float(v) for v in (rng.normal(0.0, 0.2, 3) if rng.random() < 0.5 else (0.0, 0.0, 0.0))),
                  rigid_leg=None if rng.random() < 0.6 else int(rng.integers(1, 7)))
        if k % 10 == 9:                       # a radial hexapod: a mechanism
            kw["platform_half_angle"] = float(np.radians(60.0)) - kw["base_half_angle"]
        if k % 7 == 3:
            kw["inertia"] = tuple(float(v) for v in rng.uniform(0.1, 5.0, 3))
        yield f"hexapod {k} {kw}", _guard(lambda kw=kw: hexapod_platform(**kw))    # type: ignore[misc]


def _variants() -> Iterator[tuple[str, object]]:
    """Paper platforms with other joints (chains carrying 0 … 6 wrenches: the SVD route with three or
    more) and with the centre of mass moved away from the chains (the far-chain route)."""
    rng = np.random.default_rng(11)
    kinds = [(), ("revolute",), ("universal",), ("spherical",), ("cylindrical",), ("prismatic",),
             ("spherical", "revolute"), ("spherical", "prismatic"), ("spherical", "universal"),
             ("spherical", "cylindrical"), ("revolute", "revolute"), ("planar",)]
    for case, spec in CASES.items():
        for reading in ("consistent", "published"):
            for rigid in (None, 1):
                p = vibmodel.paper_platform(spec["l"], spec["d"], rigid_chain=rigid, reading=reading)
                for k, kind in enumerate(kinds):
                    chains = []
                    for i, ch in enumerate(p.chains):
                        pick = kinds[(k + i) % len(kinds)] if i else kind
                        pts = [ch.bars[0].start, ch.bars[-1].end, ch.bars[0].end]
                        joints = tuple(Joint(t, pts[m % 3], _axes(t, rng)) for m, t in enumerate(pick))
                        chains.append(replace(ch, joints=joints))
                    yield f"paper {case} {reading} rigid={rigid} joints {k}", replace(p, chains=tuple(chains))
                for scale in (0.5, 5.0, 50.0):
                    c = tuple(float(v) for v in rng.normal(0.0, scale * spec["l"], 3))
                    yield f"paper {case} {reading} rigid={rigid} centre {c}", replace(p, body=replace(p.body, centre=c))


def _axes(kind: str, rng: np.random.Generator) -> tuple:
    n = {"revolute": 1, "universal": 2, "cylindrical": 1, "prismatic": 1, "planar": 1}.get(kind, 0)
    return tuple(tuple(float(v) for v in rng.normal(size=3)) for _ in range(n))


def corpus() -> Iterator[tuple[str, object]]:
    """``(name, platform or refused-input record)`` of every platform of the corpus."""
    rng = np.random.default_rng(7)
    base = list(_paper()) + list(_hexapods(100)) + list(_variants())
    yield from base
    for name, p in base[::3]:
        if not isinstance(p, Platform):
            continue
        for scale in (0.05, 3.0, 1e3, 1e5):
            shift = rng.normal(0.0, scale, 3)
            yield f"{name} shifted {shift.tolist()}", translated(p, shift)
    with tempfile.TemporaryDirectory() as d:
        for name, p in base[::8]:
            if not isinstance(p, Platform):
                continue
            path = os.path.join(d, "p.toml")
            vibmodel.save(p, path)
            yield f"{name} from file", _guard(lambda path=path: vibmodel.load(path))    # type: ignore[misc]


def snapshot() -> dict:
    return {name: (_record(p) if isinstance(p, Platform) else p) for name, p in corpus()}


def _leaves(a: object, path: str = "") -> Iterator[tuple[str, object]]:
    if isinstance(a, dict):
        for k, v in a.items():
            yield from _leaves(v, f"{path}/{k}")
    elif isinstance(a, list):
        for i, v in enumerate(a):
            yield from _leaves(v, f"{path}[{i}]")
    else:
        yield path, a


def compare(new: dict, old: dict) -> int:
    """Print every difference; return their number (0: bit-identical)."""
    bad = 0
    if set(new) != set(old):
        print("corpus differs:", sorted(set(new) ^ set(old))[:5])
        bad += 1
    leaves = 0
    for name in sorted(set(new) & set(old)):
        a, b = dict(_leaves(new[name])), dict(_leaves(old[name]))
        leaves += len(a)
        if a != b:
            bad += 1
            diff = [k for k in a.keys() | b.keys() if a.get(k) != b.get(k)]
            print(f"DIFF {name}: {sorted(diff)[:5]}")
    print(f"{len(new)} platforms, {leaves} values compared, {bad} differing")
    return bad


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--compare", metavar="BEFORE")
    args = ap.parse_args(argv)
    snap = snapshot()
    with open(args.out, "w") as f:
        json.dump(snap, f)
    if args.compare:
        with open(args.compare) as f:
            return 1 if compare(snap, json.load(f)) else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
