"""The generic C runtime, compiled once per runtime version and target.

The runtime holds no model data (each FMU carries its numbers in ``resources/``), so one set of
binaries serves every FMU.  They are looked up, in this order:

1. shipped with the package (``fmu/runtime/bin``), if its manifest matches the current sources;
2. the user cache (``$VIBMODEL_FMU_CACHE`` or the platform's cache directory), one folder per
   source hash;
3. built there with zig (the ``ziglang`` wheel, a complete cross toolchain, installed by the optional
   extra ``vibmodel[build]``; exporting from the shipped binaries needs no compiler), under a file lock
   so that parallel processes (pytest-xdist workers, several exports) build once and never race.
"""
from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import json
import os
import secrets
import shutil
import signal
import struct
import subprocess
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from types import FrameType

if sys.platform == "win32":  # pragma: no cover - exercised on Windows only
    import msvcrt
else:
    import fcntl

RUNTIME_DIR = Path(__file__).parent / "runtime"
SHIPPED_DIR = RUNTIME_DIR / "bin"
CORE_SOURCES = ("lti_model.h", "lti_model.c", "lti_core.h", "lti_core.c", "lti_param.h", "lti_param.c",
                "lti_instance.h", "lti_instance.c")
WRAPPERS = {2: "fmi2_lti.c", 3: "fmi3_lti.c"}
FMI_HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
               3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
CFLAGS = ("-std=c99", "-O2", "-g0", "-fPIC", "-shared", "-fvisibility=hidden", "-ffp-contract=off",
          "-Wall", "-Wextra", "-Werror")


class FMUBuildError(RuntimeError):
    """Raised when the FMU cannot be built (no runtime binary and no toolchain, compile error, I/O)."""


@dataclass(frozen=True)
class Target:
    """One binary of an FMU: FMI version, FMI platform folder, zig target(s) and file extension.

    Two zig targets make a universal (fat) Mach-O.
    """

    fmi: int
    platform: str
    zig: tuple[str, ...]
    ext: str

    @property
    def file(self) -> str:
        return f"fmi{self.fmi}-{self.platform}{self.ext}"


TARGETS = (
    Target(3, "x86_64-linux", ("x86_64-linux-gnu.2.17",), ".so"),
    Target(3, "aarch64-linux", ("aarch64-linux-gnu.2.17",), ".so"),
    Target(3, "x86_64-windows", ("x86_64-windows-gnu",), ".dll"),
    Target(3, "x86_64-darwin", ("x86_64-macos.11.0",), ".dylib"),
    Target(3, "aarch64-darwin", ("aarch64-macos.11.0",), ".dylib"),
    Target(2, "linux64", ("x86_64-linux-gnu.2.17",), ".so"),
    Target(2, "win64", ("x86_64-windows-gnu",), ".dll"),
    Target(2, "darwin64", ("x86_64-macos.11.0", "aarch64-macos.11.0"), ".dylib"),
)


def fmi_headers_dir() -> Path:
    """The folder of FMI headers shipped with fmpy (``fmpy/c-code``, BSD-2-Clause)."""
    import fmpy

    path = Path(fmpy.__file__).parent / "c-code"
    if not all((path / h).is_file() for hs in FMI_HEADERS.values() for h in hs):
        raise FMUBuildError(f"FMI headers not found in {path} (is fmpy installed completely?)")
    return path


def source_files(fmi_version: int) -> tuple[str, ...]:
    """The C files of the runtime for one FMI version (compiled together)."""
    return tuple(f for f in CORE_SOURCES if f.endswith(".c")) + (WRAPPERS[fmi_version],)


def source_hash() -> str:
    """SHA-256 over everything that determines the binaries: sources, FMI headers, flags, targets."""
    h = hashlib.sha256()
    headers = fmi_headers_dir()
    for name in CORE_SOURCES + tuple(WRAPPERS.values()):
        h.update(name.encode() + b"\0" + (RUNTIME_DIR / name).read_bytes())
    for hs in FMI_HEADERS.values():
        for name in hs:
            h.update(name.encode() + b"\0" + (headers / name).read_bytes())
    h.update(repr((CFLAGS, TARGETS, "pe:-s")).encode())
    return h.hexdigest()


def cache_root() -> Path:
    """The user cache folder for runtime binaries (``$VIBMODEL_FMU_CACHE`` overrides)."""
    env = os.environ.get("VIBMODEL_FMU_CACHE", "").strip()
    if env:
        return Path(env)
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local"))
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME", "") or Path.home() / ".cache")
    return base / "vibmodel-fmu"


def _complete(folder: Path, digest: str) -> bool:
    try:
        manifest = json.loads((folder / "MANIFEST.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return manifest.get("source_hash") == digest and all((folder / t.file).is_file() for t in TARGETS)


def runtime_binaries() -> dict[tuple[int, str], Path]:
    """Paths of the runtime binaries, keyed by ``(fmi_version, platform)``; built if needed.

    Raises
    ------
    FMUBuildError
        If no matching binaries exist and they cannot be built (zig missing, compile error).
    """
    digest = source_hash()
    use_shipped = os.environ.get("VIBMODEL_FMU_NO_SHIPPED", "") in ("", "0")
    if use_shipped and _complete(SHIPPED_DIR, digest):
        folder = SHIPPED_DIR
    else:
        folder = cache_root() / f"runtime-{digest[:16]}"
        if not _complete(folder, digest):
            build_runtime(folder, digest)
    return {(t.fmi, t.platform): folder / t.file for t in TARGETS}


# ---- building ----------------------------------------------------------------------------------


@contextlib.contextmanager
def _file_lock(path: Path) -> Iterator[None]:
    """An exclusive advisory lock on ``path`` (blocks until free)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+b") as fh:
        if sys.platform == "win32":  # pragma: no cover - exercised on Windows only
            fh.seek(0)
            while True:
                try:
                    msvcrt.locking(fh.fileno(), msvcrt.LK_LOCK, 1)
                    break
                except OSError:
                    continue
            try:
                yield
            finally:
                fh.seek(0)
                msvcrt.locking(fh.fileno(), msvcrt.LK_UNLCK, 1)
        else:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


@contextlib.contextmanager
def terminate_raises() -> Iterator[None]:
    """While active, SIGTERM raises ``SystemExit(143)`` so that ``finally`` blocks clean up.

    SIGINT already raises ``KeyboardInterrupt``.  Outside the main thread nothing changes.
    """
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGTERM"):
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def zig_command() -> list[str]:
    """The zig C compiler command (``python -m ziglang cc``)."""
    if importlib.util.find_spec("ziglang") is None:
        raise FMUBuildError("no runtime binaries for this version of the FMU runtime (the shipped ones in "
                            f"{SHIPPED_DIR} do not match its sources, or VIBMODEL_FMU_NO_SHIPPED is set), and zig, "
                            "which rebuilds them, is an optional extra: pip install 'vibmodel[build]'")
    return [sys.executable, "-m", "ziglang", "cc"]


def _compile_all(jobs: list[tuple[int, str, Path]], src: Path, headers: Path) -> None:
    """Compile ``(fmi, zig target, output)`` jobs, two at a time (zig itself is multi-threaded)."""
    cc = zig_command()
    pending = list(jobs)
    running: list[tuple[subprocess.Popen[str], list[str]]] = []
    failures: list[str] = []
    while pending or running:
        while pending and len(running) < 2:
            fmi, zt, out = pending.pop(0)
            # a relative output name and (for PE) no symbol table keep the binaries byte-reproducible:
            # Mach-O embeds the output path as install name, lld's PE a debug directory otherwise
            extra = ("-s",) if "windows" in zt else ()
            cmd = [*cc, "-target", zt, *CFLAGS, *extra, "-I", str(src), "-I", str(headers),
                   *[str(src / f) for f in source_files(fmi)], "-o", out.name, "-lm"]
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=out.parent)
            running.append((proc, cmd))
        proc, cmd = running.pop(0)
        try:
            text, _ = proc.communicate(timeout=900)
        except subprocess.TimeoutExpired:
            proc.kill()
            text = "timed out after 900 s"
        if proc.returncode != 0:
            failures.append(f"{' '.join(cmd)}:\n{text.strip()}")
    if failures:
        raise FMUBuildError("runtime compilation failed: " + "\n".join(failures))


CPU_TYPES = {"x86_64": (0x01000007, 3), "aarch64": (0x0100000C, 0)}


def fat_macho(slices: list[tuple[str, bytes]]) -> bytes:
    """A universal Mach-O from ``(arch, thin Mach-O bytes)`` slices (big-endian fat header)."""
    align = 14   # slices start on 2^14-byte boundaries (the page size of arm64 macOS)
    pos = 8 + 20 * len(slices)
    offsets = []
    for _, data in slices:
        pos = (pos + (1 << align) - 1) & ~((1 << align) - 1)
        offsets.append(pos)
        pos += len(data)
    out = bytearray(pos)
    out[0:8] = struct.pack(">II", 0xCAFEBABE, len(slices))
    for k, ((arch, data), off) in enumerate(zip(slices, offsets, strict=True)):
        cputype, subtype = CPU_TYPES[arch]
        out[8 + 20 * k:28 + 20 * k] = struct.pack(">iiIII", cputype, subtype, off, len(data), align)
        out[off:off + len(data)] = data
    return bytes(out)


def build_runtime(folder: Path, digest: str) -> None:
    """Build every target into ``folder`` (atomically, under a lock; other processes wait)."""
    root = folder.parent   # the work folder sits next to the result, so os.replace stays on one file system
    with _file_lock(cache_root() / f"{folder.name}.lock"):
        if _complete(folder, digest):
            return   # another process built it while we waited
        headers = fmi_headers_dir()
        work = root / f".build-{secrets.token_hex(6)}"
        with terminate_raises():
            try:
                src = work / "src"
                src.mkdir(parents=True)
                for name in CORE_SOURCES + tuple(WRAPPERS.values()):
                    shutil.copyfile(RUNTIME_DIR / name, src / name)
                jobs, thin = [], {}
                for t in TARGETS:
                    for zt in t.zig:
                        out = work / f"{t.fmi}-{zt}" / f"lti{t.ext}"
                        if (t.fmi, zt) not in thin:
                            out.parent.mkdir()
                            jobs.append((t.fmi, zt, out))
                            thin[(t.fmi, zt)] = out
                _compile_all(jobs, src, headers)
                stage = work / "out"
                stage.mkdir()
                for t in TARGETS:
                    if len(t.zig) == 1:
                        shutil.copyfile(thin[(t.fmi, t.zig[0])], stage / t.file)
                    else:
                        parts = [(zt.split("-")[0], thin[(t.fmi, zt)].read_bytes()) for zt in t.zig]
                        (stage / t.file).write_bytes(fat_macho(parts))
                (stage / "MANIFEST.json").write_text(json.dumps(
                    {"source_hash": digest, "files": {t.file: hashlib.sha256((stage / t.file).read_bytes()).hexdigest()
                                                      for t in TARGETS}}, indent=1), encoding="utf-8")
                if folder.exists():
                    shutil.rmtree(folder)
                os.replace(stage, folder)
            finally:
                shutil.rmtree(work, ignore_errors=True)


def ship() -> Path:
    """Rebuild the binaries shipped with the package (``fmu/runtime/bin``); for maintainers."""
    build_runtime(SHIPPED_DIR, source_hash())
    return SHIPPED_DIR


if __name__ == "__main__":  # python -m fmu._runtime: refresh the shipped binaries
    print(ship())
