"""Hostile FMI callers (issues 9 and 13): random call sequences with corrupted serialized states,
misuse after an Error, double free, and valgrind on C drivers for FMI 2 and FMI 3."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import fmpy
import pytest
from _tools import compile_driver, valgrind_run
from fmpy import read_model_description

HERE = Path(__file__).parent
PLATFORM = {2: "linux64", 3: "x86_64-linux"}


def unpacked(path: str, version: int) -> tuple[str, str, int, str]:
    """(binary, token, number of variables, resources directory) of an extracted FMU."""
    md = read_model_description(path)
    unzip = Path(fmpy.extract(path))
    ident = md.coSimulation.modelIdentifier
    token = md.guid if version == 2 else md.instantiationToken
    return (str(unzip / "binaries" / PLATFORM[version] / f"{ident}.so"), token, len(md.modelVariables),
            str(unzip / "resources") + "/")


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.timeout(600)
def test_fuzz_random_call_sequences(fmus, version, seed):
    """2 × 1.8·10⁶ random calls per FMI version, ≥ 10⁵ random call sequences (instance lifetimes, one
    started at every successful instantiation) over both seeds: no crash, no OK in the error state, no
    corrupted serialized state accepted (the driver exits 1 otherwise)."""
    binary, token, nvars, res = unpacked(fmus[version], version)
    proc = subprocess.run([sys.executable, str(HERE / "fuzz_driver.py"), binary, token, str(version),
                           "1800000", str(seed), str(nvars), "12", res], capture_output=True, text=True, timeout=580)
    assert proc.returncode == 0, f"fuzz driver rc={proc.returncode}: {proc.stdout[-2000:]} {proc.stderr[-2000:]}"
    assert "calls=1800000" in proc.stdout and "violations=0 corrupted_ok=0" in proc.stdout
    sequences = int(re.search(r"sequences=(\d+)", proc.stdout).group(1))
    assert sequences >= 50_000, proc.stdout   # two seeds per version: >= 10^5 sequences


@pytest.mark.parametrize("version", [2, 3])
def test_double_free_instance_is_harmless(fmus, version):
    binary, token, _, res = unpacked(fmus[version], version)
    code = f"""
import ctypes as C
lib = C.CDLL({binary!r})
if {version} == 2:
    LOG = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_int, C.c_char_p, C.c_char_p)
    ALLOC = C.CFUNCTYPE(C.c_void_p, C.c_size_t, C.c_size_t); FREE = C.CFUNCTYPE(None, C.c_void_p)
    libc = C.CDLL(None); libc.calloc.restype = C.c_void_p; libc.calloc.argtypes = [C.c_size_t, C.c_size_t]
    libc.free.argtypes = [C.c_void_p]
    class CB(C.Structure):
        _fields_ = [("l", LOG), ("a", ALLOC), ("f", FREE), ("s", C.c_void_p), ("e", C.c_void_p)]
    keep = (LOG(lambda *a: None), ALLOC(lambda n, s: libc.calloc(n, s)), FREE(lambda p: libc.free(p)))
    cb = CB(keep[0], keep[1], keep[2], None, None)
    lib.fmi2Instantiate.restype = C.c_void_p
    lib.fmi2Instantiate.argtypes = [C.c_char_p, C.c_int, C.c_char_p, C.c_char_p, C.c_void_p, C.c_int, C.c_int]
    h = lib.fmi2Instantiate(b"x", 1, {token!r}.encode(), b"file://" + {res!r}.encode(), C.byref(cb), 0, 0)
    free = lib.fmi2FreeInstance
else:
    lib.fmi3InstantiateCoSimulation.restype = C.c_void_p
    lib.fmi3InstantiateCoSimulation.argtypes = [C.c_char_p, C.c_char_p, C.c_char_p] + [C.c_bool] * 4 + [
        C.c_void_p, C.c_size_t, C.c_void_p, C.c_void_p, C.c_void_p]
    h = lib.fmi3InstantiateCoSimulation(b"x", {token!r}.encode(), {res!r}.encode(), 0, 0, 0, 0, None, 0, None, None, None)
    free = lib.fmi3FreeInstance
assert h
free.argtypes = [C.c_void_p]
free(C.c_void_p(h)); free(C.c_void_p(h))
print("survived")
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == "survived", proc.stderr


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.timeout(300)
def test_valgrind_no_errors_no_leaks(fmus, tmp_path, version):
    exe = compile_driver("harness.c" if version == 2 else "xharness.c", tmp_path / "harness")
    binary, token, nvars, res = unpacked(fmus[version], version)
    args = [binary, token, "6", str(nvars), "12", "file://" + res] if version == 2 else [binary, token, res, "6", "7", "40"]
    proc = valgrind_run(exe, *args)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    assert (proc.stdout if version == 2 else proc.stderr).strip().endswith("ok")
