"""Shared material of the live-report tests (issue 23): platform files edited as TOML text (the independent
truth: the file a user would write, loaded and solved by ``Platform.model().modes()``), and the
WebAssembly module driven outside the browser by wasmtime.

Importable as ``live_tools`` (tests/conftest.py puts ``tests/`` on ``sys.path``).
"""
from __future__ import annotations

import re
import struct
from pathlib import Path
from typing import Any

import numpy as np
import rtoml

from vibmodel.cli import main

#: the parameter paths the tests tune, per platform file
PAPER_PATHS = "body.mass,chains[0].bars[*].section.circle,damping.zeta"
HEXAPOD_PATHS = "body.mass,materials.steel.E,body.centre,chains[1].bars[1].section.tube"


#: the paper's platform with chain 1 rigid (4 coordinates: no live transmissibility)
RIGID_PATHS = "body.mass,body.inertia,chains[1].material.E"


def platform_files(folder: Path, rigid: bool = False) -> dict[str, Path]:
    """The paper's platform (consistent reading) and the UPS hexapod as platform files in ``folder``
    (with ``rigid`` also ``"rigid"``: the paper's platform with chain 1 rigid)."""
    out = {"paper": folder / "paper.toml", "hexapod": folder / "hexapod.toml"}
    assert main(["paper-config", "-o", str(out["paper"])]) == 0
    assert main(["hexapod-config", "-o", str(out["hexapod"])]) == 0
    if rigid:
        out["rigid"] = folder / "rigid.toml"
        assert main(["paper-config", "--rigid-chain", "1", "-o", str(out["rigid"])]) == 0
    return out


def _set(doc: dict, name: str, value: float) -> None:
    """Write one scalar, named as the live report names it (0-based indices), into the file's TOML tree."""
    if name == "body.mass":
        doc["body"]["mass"] = value
    elif m := re.fullmatch(r"body\.inertia\[(\d)\]\[\1\]", name):     # the file gives the diagonal
        doc["body"]["inertia"][int(m[1])] = value
    elif m := re.fullmatch(r"body\.centre\[(\d)\]", name):
        doc["body"]["centre"][int(m[1])] = value
    elif m := re.fullmatch(r"chains\[(\d+)\]\.bars\[\*\]\.section\.circle", name):
        for bar in doc["chains"][int(m[1])]["bars"]:
            bar["section"] = {"circle": value}
    elif m := re.fullmatch(r"chains\[(\d+)\]\.bars\[(\d+)\]\.section\.tube\[(\d)\]", name):
        doc["chains"][int(m[1])]["bars"][int(m[2])]["section"]["tube"][int(m[3])] = value
    elif m := re.fullmatch(r"chains\[(\d+)\]\.material\.E", name):     # every bar of the chain
        for bar in doc["chains"][int(m[1])]["bars"]:           # a material of its own for the chain's bars
            own = f"{bar['material']}_chain{m[1]}"
            doc["materials"][own] = {**doc["materials"][bar["material"]], "E": value}
            bar["material"] = own
    elif m := re.fullmatch(r"materials\.(\w+)\.E", name):
        doc["materials"][m[1]]["E"] = value
    elif name == "damping.zeta":
        pass            # not a field of the platform file: the report's modal damping (no effect on ω)
    else:
        raise KeyError(name)


def edited_file(src: Path, values: dict[str, float], dst: Path) -> Path:
    """``src`` with ``values`` written into its TOML text, saved as ``dst``."""
    doc = rtoml.loads(src.read_text(encoding="utf-8"))
    for name, v in values.items():
        _set(doc, name, float(v))
    dst.write_text(rtoml.dumps(doc), encoding="utf-8")
    return dst


def file_modes(path: Path) -> np.ndarray:
    """Eigenpulsations (1/s, ascending) of the platform file, as ``vibmodel modes`` computes them."""
    from vibmodel.commands.response import load_platform
    return np.sort(load_platform(str(path)).model().modes().eigenpulsations)


def cli_error(run_cli: Any, path: Path) -> str:
    """The one-line field error ``vibmodel modes FILE`` prints for a bad file (after ``FILE: ``)."""
    rc, _, err = run_cli(["modes", str(path)])
    assert rc == 2, err
    return err.strip().split(f"{path}: ", 1)[-1]


def relative_error(a: Any, b: Any) -> float:
    """Largest ``|a − b| / |b|`` entry by entry."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.max(np.abs(a - b) / np.abs(b)))


class WasmModel:
    """The live report's WebAssembly module run by wasmtime: load a tape, set parameters, rebuild."""

    def __init__(self, module: bytes, tape: bytes) -> None:
        import wasmtime
        self.store = wasmtime.Store(wasmtime.Engine())
        self.module = wasmtime.Module(self.store.engine, module)
        self.x = wasmtime.Instance(self.store, self.module, []).exports(self.store)
        self.mem = self.x["memory"]
        self.call("_initialize")
        ptr = self.call("vm_alloc", len(tape))
        self.mem.write(self.store, tape, ptr)
        self.loaded = self.call("vm_load", ptr, len(tape))
        self.n, self.nu, self.ny, self.np = (self.call(f"vm_{k}") for k in ("n", "nu", "ny", "np"))

    def call(self, name: str, *args: Any) -> Any:
        return self.x[name](self.store, *args)

    def doubles(self, ptr: int, count: int) -> np.ndarray:
        return np.frombuffer(self.mem.read(self.store, ptr, ptr + 8 * count), dtype="<f8").copy()

    def text(self, ptr: int) -> str:
        raw = self.mem.read(self.store, ptr, ptr + 1024)
        return raw[:raw.index(0)].decode("utf-8")

    def names(self) -> list[str]:
        return [self.text(self.call("vm_name", k)) for k in range(self.np)]

    def params(self) -> np.ndarray:
        return self.doubles(self.call("vm_params"), self.np)

    def rebuild(self, p: Any) -> int:
        """Build at ``p`` (all scalars); returns the module's status (1 built, 0 refused, -1 a rule broken)."""
        self.mem.write(self.store, struct.pack(f"<{self.np}d", *p), self.call("vm_params"))
        return int(self.call("vm_rebuild"))

    def omega(self) -> np.ndarray:
        return self.doubles(self.call("vm_omega"), self.n)

    def shapes(self) -> np.ndarray:
        """Modes as columns (ascending), in the coordinates q."""
        return self.doubles(self.call("vm_shapes"), self.n * self.n).reshape(self.n, self.n).T

    def error(self) -> str:
        return self.text(self.call("vm_error"))

    def frf(self, omega: Any) -> np.ndarray:
        """``H[k, out, in]`` (complex) at the pulsations ``omega`` (1/s)."""
        w = np.asarray(omega, dtype=float)
        ptr = self.call("vm_alloc", 8 * w.size)
        self.mem.write(self.store, w.astype("<f8").tobytes(), ptr)
        out = self.doubles(self.call("vm_frf", ptr, w.size), 2 * w.size * self.ny * self.nu)
        self.call("vm_free", ptr)
        h = out.reshape(w.size, self.ny, self.nu, 2)
        return h[..., 0] + 1j * h[..., 1]
