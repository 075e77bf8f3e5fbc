"""Binaries for every platform (issue 9): the aarch64 Linux build under qemu and the Windows DLL
under wine give the x86_64 Linux results; exported symbols and machine types of the PE and Mach-O
files; glibc ≤ 2.17 and macOS ≥ 11."""
from __future__ import annotations

import os
import re
import struct
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from _tools import missing, require_tool

import fmu
from fmu._runtime import CFLAGS, FMI_HEADERS

HERE = Path(__file__).parent


def fmi_function_names(version: int) -> set[str]:
    text = (fmu.fmi_headers_dir() / FMI_HEADERS[version][0]).read_text()
    return set(re.findall(rf"^FMI{version}_Export (fmi{version}\w+)TYPE", text, re.M)) or \
        set(re.findall(rf"(fmi{version}[A-Z]\w+)TYPE\s+fmi", text))


def unzip(path: str, where: Path) -> Path:
    zipfile.ZipFile(path).extractall(where)
    return where


def zig_build(target: str, out: Path) -> Path:
    cmd = [sys.executable, "-m", "ziglang", "cc", "-target", target, "-std=c99", "-O1", "-ffp-contract=off",
           "-I", str(fmu.fmi_headers_dir()), str(HERE / "xharness.c"), "-o", str(out)]
    if "linux" in target:
        cmd.append("-ldl")
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    return out


def outputs(text: str) -> np.ndarray:
    return np.array([[float(v) for v in line.split()] for line in text.strip().splitlines()])


@pytest.fixture(scope="module")
def fmu3(fmus, tmp_path_factory) -> tuple[Path, str]:
    from fmpy import read_model_description
    root = unzip(fmus[3], tmp_path_factory.mktemp("fmu3"))
    return root, read_model_description(fmus[3]).instantiationToken


def native_run(fmu3, tmp_path) -> np.ndarray:
    root, token = fmu3
    exe = zig_build("x86_64-linux-gnu.2.17", tmp_path / "xh")
    lib = root / "binaries" / "x86_64-linux" / "six_dof_fmi3.so"
    proc = subprocess.run([str(exe), str(lib), token, str(root / "resources") + "/", "6", "7", "60"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stderr.strip().endswith("ok"), proc.stderr
    return outputs(proc.stdout)


@pytest.mark.timeout(900)
def test_aarch64_under_qemu_equals_x86_64(fmu3, tmp_path):
    qemu = require_tool("qemu-aarch64")
    if not Path("/usr/aarch64-linux-gnu").is_dir():
        missing("libc6-arm64-cross (/usr/aarch64-linux-gnu)")
    root, token = fmu3
    exe = zig_build("aarch64-linux-gnu.2.17", tmp_path / "xh-arm")
    lib = root / "binaries" / "aarch64-linux" / "six_dof_fmi3.so"
    proc = subprocess.run([qemu, "-L", "/usr/aarch64-linux-gnu", str(exe), str(lib), token,
                           str(root / "resources") + "/", "6", "7", "60"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and proc.stderr.strip().endswith("ok"), proc.stderr
    arm, x86 = outputs(proc.stdout), native_run(fmu3, tmp_path)
    assert arm.shape == x86.shape == (60, 7)
    assert np.max(np.abs(arm - x86) / np.max(np.abs(x86), axis=0)) <= 1e-13


@pytest.mark.timeout(900)
def test_windows_dll_under_wine_equals_linux(fmu3, tmp_path):
    wine = require_tool("wine64", "/usr/lib/wine/wine64")
    root, token = fmu3
    exe = zig_build("x86_64-windows-gnu", tmp_path / "xh.exe")
    lib = root / "binaries" / "x86_64-windows" / "six_dof_fmi3.dll"
    env = dict(os.environ, WINEDEBUG="-all", WINEPREFIX=tempfile.mkdtemp())
    proc = subprocess.run([wine, str(exe), str(lib), token, str(root / "resources") + "/", "6", "7", "60"],
                          capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0 and "ok" in proc.stderr, proc.stderr[-2000:]
    win, lin = outputs(proc.stdout.replace("\r", "")), native_run(fmu3, tmp_path)
    assert np.max(np.abs(win - lin) / np.max(np.abs(lin), axis=0)) <= 1e-13


# ---- symbol tables, parsed here -------------------------------------------------------------------

def pe_exports(data: bytes) -> tuple[int, set[str]]:
    """(machine, exported names) of a PE/COFF DLL."""
    pe = struct.unpack_from("<I", data, 0x3C)[0]
    assert data[pe:pe + 4] == b"PE\0\0"
    machine, nsec = struct.unpack_from("<HH", data, pe + 4)
    opt_size = struct.unpack_from("<H", data, pe + 20)[0]
    opt = pe + 24
    assert struct.unpack_from("<H", data, opt)[0] == 0x20B   # PE32+
    export_rva = struct.unpack_from("<I", data, opt + 112)[0]
    sections = [struct.unpack_from("<8sIIII", data, opt + opt_size + 40 * i) for i in range(nsec)]

    def off(rva: int) -> int:
        for _, vsize, va, rsize, raw in sections:
            if va <= rva < va + max(vsize, rsize):
                return rva - va + raw
        raise AssertionError(rva)
    e = off(export_rva)
    n_names, _, names_rva = struct.unpack_from("<III", data, e + 24)[0], 0, struct.unpack_from("<I", data, e + 32)[0]
    names = set()
    for i in range(n_names):
        p = off(struct.unpack_from("<I", data, off(names_rva) + 4 * i)[0])
        names.add(data[p:data.index(b"\0", p)].decode())
    return machine, names


#: defined by the linker in every dylib (the image header and the DSO handle), not by the runtime
LINKER_SYMBOLS = {"__mh_dylib_header", "___dso_handle"}


def macho_slices(data: bytes) -> list[bytes]:
    if struct.unpack_from(">I", data)[0] == 0xCAFEBABE:
        n = struct.unpack_from(">I", data, 4)[0]
        out = []
        for i in range(n):
            _, _, off, size, _ = struct.unpack_from(">iiIII", data, 8 + 20 * i)
            out.append(data[off:off + size])
        return out
    return [data]


def macho_info(data: bytes) -> tuple[int, tuple[int, int], set[str]]:
    """(cputype, minimum macOS (major, minor), external defined symbols) of a thin Mach-O."""
    magic, cputype, _, _, ncmds, _, _ = struct.unpack_from("<IiiIIII", data)
    assert magic == 0xFEEDFACF
    pos, minos, syms = 32, None, set()
    for _ in range(ncmds):
        cmd, size = struct.unpack_from("<II", data, pos)
        if cmd == 0x32:   # LC_BUILD_VERSION
            v = struct.unpack_from("<I", data, pos + 12)[0]
            minos = (v >> 16, (v >> 8) & 0xFF)
        elif cmd == 0x2:  # LC_SYMTAB
            symoff, nsyms, stroff, _ = struct.unpack_from("<IIII", data, pos + 8)
            for i in range(nsyms):
                strx, ntype, sect, _, _ = struct.unpack_from("<IBBHQ", data, symoff + 16 * i)
                if ntype & 0x01 and ntype & 0x0E == 0x0E and not ntype & 0x10:   # external, defined, not private
                    name = data[stroff + strx:data.index(b"\0", stroff + strx)].decode()
                    if name not in LINKER_SYMBOLS:
                        syms.add(name[1:])   # C names carry a leading underscore
        pos += size
    return cputype, minos, syms


@pytest.mark.parametrize("version", [2, 3])
def test_windows_and_macos_binaries_export_exactly_the_fmi_functions(fmus, version):
    expected = fmi_function_names(version)
    assert len(expected) == (44 if version == 2 else 75)   # every function the headers declare
    z = zipfile.ZipFile(fmus[version])
    dlls = [n for n in z.namelist() if n.endswith(".dll")]
    dylibs = [n for n in z.namelist() if n.endswith(".dylib")]
    assert len(dlls) == 1 and len(dylibs) == (1 if version == 2 else 2)
    machine, names = pe_exports(z.read(dlls[0]))
    assert machine == 0x8664 and names == expected
    cpus = []
    for name in dylibs:
        for sl in macho_slices(z.read(name)):
            cpu, minos, syms = macho_info(sl)
            cpus.append(cpu)
            assert minos is not None and minos <= (11, 0)
            assert syms == expected, sorted(syms ^ expected)[:5]
    assert sorted(cpus) == [0x01000007, 0x0100000C]


@pytest.mark.parametrize("version", [2, 3])
def test_linux_binaries_need_glibc_2_17_at_most(fmus, version, tmp_path):
    readelf = require_tool("readelf")
    root = unzip(fmus[version], tmp_path)
    for lib in root.glob("binaries/*/*.so"):
        text = subprocess.run([readelf, "-V", "--wide", str(lib)], capture_output=True, text=True).stdout
        versions = [tuple(int(p) for p in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)", text)]
        assert versions and max(versions) <= (2, 17), (lib.name, max(versions))
        dyn = subprocess.run([readelf, "--dyn-syms", "--wide", str(lib)], capture_output=True, text=True).stdout
        exported = {line.split()[-1].split("@")[0] for line in dyn.splitlines()
                    if " FUNC " in line and " GLOBAL " in line and " UND " not in line}
        assert exported == fmi_function_names(version)


def test_build_flags_are_strict():
    assert {"-Wall", "-Wextra", "-Werror", "-ffp-contract=off"} <= set(CFLAGS)
