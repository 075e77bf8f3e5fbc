"""Misuse, random call sequences (fuzz, in a subprocess) and valgrind on a C driver."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import fmpy
from fmpy import read_model_description

import fmu

HERE = Path(__file__).parent


def _binary(path: str, version: int) -> tuple[str, str, int]:
    md = read_model_description(path)
    unzip = fmpy.extract(path)
    plat = "linux64" if version == 2 else "x86_64-linux"
    ident = md.coSimulation.modelIdentifier
    token = md.guid if version == 2 else md.instantiationToken
    return str(Path(unzip) / "binaries" / plat / f"{ident}.so"), token, len(md.modelVariables)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.timeout(240)
def test_fuzz_random_call_sequences(fmus, version, seed):
    binary, token, nvars = _binary(fmus[version], version)
    proc = subprocess.run([sys.executable, str(HERE / "fuzz_driver.py"), binary, token, str(version),
                           "10000", str(seed), str(nvars), "12"], capture_output=True, text=True, timeout=220)
    assert proc.returncode == 0, f"fuzz driver died (rc={proc.returncode}): {proc.stderr[-2000:]}"
    assert "calls=10000" in proc.stdout


@pytest.mark.timeout(240)
def test_valgrind_no_errors_no_leaks(fmus, tmp_path):
    valgrind = shutil.which("valgrind")
    cc = shutil.which("gcc") or shutil.which("cc")
    if not valgrind or not cc:
        pytest.skip("valgrind or a C compiler is missing")
    exe = tmp_path / "harness"
    subprocess.run([cc, "-O1", "-g", "-std=c99", "-I", str(fmu.fmi_headers_dir()), str(HERE / "harness.c"),
                    "-o", str(exe), "-ldl"], check=True, capture_output=True, timeout=120)
    binary, token, nvars = _binary(fmus[2], 2)
    proc = subprocess.run([valgrind, "--error-exitcode=1", "--leak-check=full",
                           "--errors-for-leak-kinds=definite,indirect,possible", "-q",
                           str(exe), binary, token, "6", str(nvars), "12"],
                          capture_output=True, text=True, timeout=220)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip() == "ok"
