r"""The updated platform: fitted values written into the platform's fields (pure), and its file text.

Scalar paths are set as a sweep sets them (:func:`vibmodel.analysis.sweep.paths.apply_value`); the
vector paths (``body.inertia``, ``body.centre``, ``section.tube``) here. ``damping.*`` is no field of a
platform file: its fitted value is in the file's comment block (give it to the other commands as
``--damping``).
"""
from __future__ import annotations

import datetime
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from ...config import dumps
from ...mechanics.bars import Section
from ...mechanics.platform import Platform
from ...system.paths import resolve_path
from ..sweep.paths import apply_value, resolve

#: parameter kinds that are no field of the platform file
NOT_IN_FILE = frozenset({"zeta", "alpha", "beta"})


def _with_tubes(platform: Platform, bars: tuple, d_out: float, d_in: float) -> Platform:
    chains = list(platform.chains)
    for ci, bi in bars:
        c = chains[ci]
        old = c.bars[bi].section
        sec = replace(Section.tube(d_out, d_in), y=old.y) if old is not None else Section.tube(d_out, d_in)
        chains[ci] = replace(c, bars=tuple(replace(b, section=sec) if k == bi else b for k, b in enumerate(c.bars)))
    return replace(platform, chains=tuple(chains))


def apply_values(platform: Platform, values: Mapping[str, Any]) -> Platform:
    """``platform`` with every path of ``values`` (path → number or row-major numbers) set; pure."""
    out = platform
    for path, v in values.items():
        x = np.atleast_1d(np.asarray(v, dtype=float)).ravel()
        a = resolve_path(out, path)
        if a.kind in NOT_IN_FILE:
            continue
        if a.kind == "inertia_tensor":
            J = x.reshape(3, 3)
            J = 0.5 * (J + J.T)
            out = replace(out, body=replace(out.body, inertia=tuple(tuple(float(e) for e in row) for row in J)))
        elif a.kind == "centre_vector":
            out = replace(out, body=replace(out.body, centre=tuple(float(e) for e in x)))
        elif a.kind == "tube":
            out = _with_tubes(out, a.bars, float(x[0]), float(x[1]))
        else:
            out = apply_value(out, resolve(out, path), float(x[0]))
    return out


def _fmt(x: float | None) -> str:
    return "undetermined" if x is None else f"{x:.10g}"


def header(result: Any, source: str = "") -> list[str]:
    """The comment block of an updated file: what was fitted, to what, how sure, from which data."""
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [f"# updated by vibmodel calibrate, {now}" + (f", from {source}" if source else ""),
             f"# status {result.status} after {result.iterations} iterations; cost {result.cost:.6g} "
             f"(start {result.initial_cost:.6g}); residual std {result.sigma:.4g}",
             "# fitted (value, standard error, 95 % interval, start):"]
    for e in result.estimates:
        d = e.to_dict()
        where = "" if e.name.split("[")[0].split(".")[0] != "damping" else "  (not a file field: use --damping)"
        lines.append(f"#   {e.name} = {_fmt(d['value'])} {e.unit}, std {_fmt(d['std'])}, "
                     f"ci95 [{_fmt(d['ci95'][0])}, {_fmt(d['ci95'][1])}], start {_fmt(d['initial'])}{where}")
    lines += [f"# warning: {w}" for w in result.warnings]
    return lines


def updated_text(platform: Platform, result: Any, source: str = "") -> str:
    """The updated platform file (``vibmodel/1`` TOML) with the comment block of :func:`header` first."""
    return "\n".join(header(result, source)) + "\n" + dumps(apply_values(platform, result.values))
