"""Writing platform files: the document of a platform and its TOML text (floats written with
``repr``, so every value round-trips exactly; optional fields written only when not default)."""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_write_text
from ..mechanics.bars import Material, Section
from ..mechanics.joints import Joint
from ..mechanics.platform import Platform
from .joint_fields import AXES_FIELD
from .validation import SCHEMA


def section_dict(s: Section) -> dict:
    """The section table of ``s``, in the form it was given (circle, tube, rectangle or A/Ix/Iy/Iz)."""
    kind = s.shape[0]
    if kind == "circle":
        d: dict[str, Any] = {"circle": s.shape[1]}
    elif kind in ("tube", "rectangle"):
        d = {kind: [s.shape[1], s.shape[2]]}
    else:
        d = {"A": s.A, "Ix": s.Ix, "Iy": s.Iy, "Iz": s.Iz}
    if s.y is not None:
        d["y"] = list(map(float, s.y))
    return d


def coefficients_value(v: tuple) -> Any:
    """A joint's stiffness or damping as written: one number, a list, or a list of rows."""
    if len(v) == 1 and not isinstance(v[0], (tuple, list)):
        return float(v[0])
    return [[float(x) for x in r] if isinstance(r, (tuple, list)) else float(r) for r in v]


def joint_dict(j: Joint) -> dict:
    """The joint table of ``j``."""
    d: dict[str, Any] = {"type": j.type, "at": list(map(float, j.at))}
    key = AXES_FIELD[j.type][0]
    if key == "axes" and j.axes:
        d["axes"] = [list(map(float, a)) for a in j.axes]
    elif key and key != "axes":
        d[key] = list(map(float, j.axes[0]))
    if j.name:
        d["name"] = j.name
    if len(j.stiffness):
        d["stiffness"] = coefficients_value(j.stiffness)
    if len(j.damping):
        d["damping"] = coefficients_value(j.damping)
    return d


def to_dict(platform: Platform) -> dict:
    """The platform as a ``vibmodel/1`` document (materials shared by name)."""
    materials: dict[str, dict] = {}
    names: dict[tuple, str] = {}

    def mat_name(m: Material) -> str:
        key = (m.name, m.E, m.G, m.density)
        if key not in names:
            base, n, k = m.name or "material", m.name or "material", 2
            while n in materials:
                n, k = f"{base}_{k}", k + 1
            materials[n] = {"E": m.E, "G": m.G} | ({"density": m.density} if m.density else {})
            names[key] = n
        return names[key]

    chains = []
    for c in platform.chains:
        bars = []
        for b in c.bars:
            bd: dict[str, Any] = {"from": list(map(float, b.start)), "to": list(map(float, b.end))}
            if b.material is not None:
                bd["material"] = mat_name(b.material)
            if b.section is not None:
                bd["section"] = section_dict(b.section)
            if b.stiffness_length is not None:
                bd["stiffness_length"] = float(b.stiffness_length)
            bars.append(bd)
        chains.append({"name": c.name, "rigid": bool(c.rigid), "joints": [joint_dict(j) for j in c.joints],
                       "bars": bars})
    body = platform.body
    J = np.asarray(body.inertia, dtype=float)
    inertia = [float(v) for v in np.diag(J)] if np.count_nonzero(J - np.diag(np.diag(J))) == 0 \
        else [[float(v) for v in row] for row in J]
    order = {} if platform.strut_order is None else {"strut_order": int(platform.strut_order)}
    return {"schema": SCHEMA, "name": platform.name, "reading": platform.reading} | order | {
        "body": {"mass": float(body.mass), "inertia": inertia, "centre": list(map(float, body.centre))},
        "materials": materials, "chains": chains}


def toml_value(v: Any) -> str:
    """``v`` (bool, number, string, list or dict of them) as a TOML value on one line."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.floating, np.integer)):     # written as a float: every field takes one
        x = float(v)
        return repr(x) if math.isfinite(x) else ("nan" if x != x else ("inf" if x > 0 else "-inf"))
    if isinstance(v, str):
        # JSON string escapes are valid TOML basic strings; TOML also forbids a raw DEL (U+007F)
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def toml_key(k: str) -> str:
    """A bare TOML key when ``k`` may be one, else a quoted one."""
    return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else json.dumps(k)


def dumps(platform: Platform) -> str:
    """The platform as ``vibmodel/1`` TOML text (docs/file-format.md's layout); ``loads`` gives it back."""
    doc = to_dict(platform)
    out = [f"{k} = {toml_value(doc[k])}" for k in ("schema", "name", "reading")]
    out += [f"strut_order = {doc['strut_order']:d}"] if "strut_order" in doc else []   # the one integer field
    out += ["", "[body]"] + [f"{k} = {toml_value(v)}" for k, v in doc["body"].items()]
    for name, m in doc["materials"].items():
        out += ["", f"[materials.{toml_key(name)}]"] + [f"{k} = {toml_value(v)}" for k, v in m.items()]
    for c in doc["chains"]:
        out += ["", "[[chains]]", f"name = {toml_value(c['name'])}", f"rigid = {toml_value(c['rigid'])}"]
        for key in ("joints", "bars"):
            out += [f"{key} = ["] + [f"  {toml_value(item)}," for item in c[key]] + ["]"]
    return "\n".join(out) + "\n"


def save(platform: Platform, path: str | os.PathLike[str]) -> Path:
    """Write the platform file atomically; returns the path."""
    return atomic_write_text(path, dumps(platform))
