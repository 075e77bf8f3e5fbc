"""The prebuilt runtime (issue 9, item 3): the binaries shipped in fmu/runtime/bin match the current
sources; zig rebuilds them byte for byte; two processes building into one empty cache at the same
time both succeed (file lock), and nothing is left in the cache but the result."""
from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys

import pytest
from ci_tools import need_module

from fmu._runtime import SHIPPED_DIR, TARGETS, source_hash


def test_shipped_binaries_match_the_sources():
    manifest = json.loads((SHIPPED_DIR / "MANIFEST.json").read_text())
    assert manifest["source_hash"] == source_hash(), "stale shipped runtime: run python -m fmu._runtime"
    for t in TARGETS:
        data = (SHIPPED_DIR / t.file).read_bytes()
        assert hashlib.sha256(data).hexdigest() == manifest["files"][t.file]


@pytest.mark.timeout(1200)
def test_parallel_cold_builds_reproduce_the_shipped_binaries(tmp_path):
    need_module("ziglang")
    env = dict(os.environ, VIBMODEL_FMU_CACHE=str(tmp_path / "cache"), VIBMODEL_FMU_NO_SHIPPED="1")
    code = "from fmu._runtime import runtime_binaries; print(sorted({str(p.parent) for p in runtime_binaries().values()}))"
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True) for _ in range(2)]
    outs = [p.communicate(timeout=1100) for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1][-1000:] for o in outs]
    folders = {o[0].strip() for o in outs}
    assert len(folders) == 1
    built = tmp_path / "cache" / f"runtime-{source_hash()[:16]}"
    for t in TARGETS:
        assert (built / t.file).read_bytes() == (SHIPPED_DIR / t.file).read_bytes(), t.file
    leftovers = sorted(p.name for p in (tmp_path / "cache").iterdir())
    assert leftovers == [built.name, built.name + ".lock"]
