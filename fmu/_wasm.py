"""The parametric runtime compiled to WebAssembly (``runtime/lti_wasm.c``, for the live HTML report).

``lti_wasm.c`` includes the runtime's own ``lti_model.c`` and ``lti_param.c``, so the module runs the
FMU's tape interpreter and model build unchanged. The built module ships in ``runtime/wasm`` with a
manifest of the hash of what determines it (sources, flags, target); ``python -m fmu._wasm`` rebuilds it
with zig (``python -m ziglang cc``, the ``build`` extra). The build is byte-reproducible: no paths, no
time stamps, no debug information in the output.
"""
from __future__ import annotations

import hashlib
import json
import subprocess
import tempfile
from pathlib import Path

from ._runtime import RUNTIME_DIR, FMUBuildError, zig_command

WASM_DIR = RUNTIME_DIR / "wasm"
WASM_FILE = "lti_param.wasm"
#: the C files that make the module (the entry includes the other two .c files)
WASM_SOURCES = ("lti_wasm.c", "lti_model.h", "lti_model.c", "lti_param.h", "lti_param.c")
WASM_TARGET = "wasm32-wasi"
WASM_FLAGS = ("-std=c99", "-O2", "-g0", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror",
              "-mexec-model=reactor", "-Wl,--strip-all")


def wasm_source_hash() -> str:
    """SHA-256 over the sources, flags and target that determine the module."""
    h = hashlib.sha256()
    for name in WASM_SOURCES:
        h.update(name.encode() + b"\0" + (RUNTIME_DIR / name).read_bytes())
    h.update(repr((WASM_TARGET, WASM_FLAGS)).encode())
    return h.hexdigest()


def build_wasm(out: Path) -> Path:
    """Compile the module to ``out`` with zig; returns ``out``.

    Raises
    ------
    FMUBuildError
        If zig is missing or the compilation fails.
    """
    cmd = zig_command() + ["-target", WASM_TARGET, *WASM_FLAGS, "-o", str(Path(out).absolute()), "lti_wasm.c"]
    proc = subprocess.run(cmd, cwd=RUNTIME_DIR, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FMUBuildError(f"wasm build failed: {proc.stderr[-2000:]}")
    return Path(out)


def wasm_module() -> bytes:
    """The module's bytes: the shipped one when its manifest matches the sources, else built now.

    Raises
    ------
    FMUBuildError
        If the shipped module is stale and zig is missing.
    """
    try:
        manifest = json.loads((WASM_DIR / "MANIFEST.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        manifest = {}
    shipped = WASM_DIR / WASM_FILE
    if manifest.get("source_hash") == wasm_source_hash() and shipped.is_file():
        return shipped.read_bytes()
    with tempfile.TemporaryDirectory() as tmp:
        return build_wasm(Path(tmp) / WASM_FILE).read_bytes()


def ship() -> Path:
    """Rebuild the shipped module and its manifest (``python -m fmu._wasm``)."""
    WASM_DIR.mkdir(exist_ok=True)
    path = build_wasm(WASM_DIR / WASM_FILE)
    path.chmod(0o644)      # a data file of the package, not a program
    manifest = {"source_hash": wasm_source_hash(), "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
                "target": WASM_TARGET, "flags": list(WASM_FLAGS)}
    (WASM_DIR / "MANIFEST.json").write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    return path


if __name__ == "__main__":  # pragma: no cover - maintenance entry point
    print(ship())
