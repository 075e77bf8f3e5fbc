"""Assemble the FMU archive: model description, numbers-only model file, prebuilt runtime
binaries for every platform, complete sources; written atomically."""
from __future__ import annotations

import os
import secrets
import zipfile
from pathlib import Path

from ._data import MODEL_FILE, model_file_bytes
from ._param import PARAM_FILE
from ._realize import realise
from ._runtime import (
    CORE_SOURCES,
    FMI_HEADERS,
    RUNTIME_DIR,
    TARGETS,
    WRAPPERS,
    FMUBuildError,
    fmi_headers_dir,
    runtime_binaries,
    source_hash,
    terminate_raises,
)
from ._spec import ModelSpec
from ._xml import build_description_fmi3, model_description_fmi2, model_description_fmi3

__all__ = ["FMUBuildError", "package", "archive_members"]


def archive_members(spec: ModelSpec, fmi_version: int) -> dict[str, bytes]:
    """Every file of the FMU, by archive name (binaries included)."""
    real = realise(spec.A)
    runtime = source_hash()[:12]
    members: dict[str, bytes] = {}
    if fmi_version == 2:
        members["modelDescription.xml"] = model_description_fmi2(spec, real, runtime).encode("utf-8")
    else:
        members["modelDescription.xml"] = model_description_fmi3(spec, real, runtime).encode("utf-8")
        members["sources/buildDescription.xml"] = build_description_fmi3(spec).encode("utf-8")
    members[f"resources/{MODEL_FILE}"] = model_file_bytes(spec, real)
    if spec.param is not None:
        members[f"resources/{PARAM_FILE}"] = spec.param.file_bytes(spec.token, (spec.nu, spec.ny))
    headers = fmi_headers_dir()
    for name in CORE_SOURCES + (WRAPPERS[fmi_version],):
        members[f"sources/{name}"] = (RUNTIME_DIR / name).read_bytes()
    for name in FMI_HEADERS[fmi_version]:
        members[f"sources/{name}"] = (headers / name).read_bytes()
    binaries = runtime_binaries()
    for t in TARGETS:
        if t.fmi == fmi_version:
            members[f"binaries/{t.platform}/{spec.model_identifier}{t.ext}"] = binaries[(t.fmi, t.platform)].read_bytes()
    return members


def _partial_path(parent: Path, name: str) -> Path:
    # O_EXCL with mode 0666 so the umask applies (mkstemp would leave the FMU at 0600)
    while True:
        partial = parent / f".{name}.{secrets.token_hex(6)}.part"
        try:
            os.close(os.open(partial, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            return partial
        except FileExistsError:  # pragma: no cover - 48 random bits
            continue


def package(spec: ModelSpec, fmi_version: int, path: Path) -> Path:
    """Write the FMU of ``spec`` to ``path`` atomically; nothing is left behind on failure or signal.

    The archive goes to a temporary ``.part`` file next to ``path`` and replaces ``path`` with
    ``os.replace``; on any exception, SIGINT or SIGTERM the temporary file is removed.
    A symbolic link at ``path`` is written through (its target is replaced).
    """
    path = Path(path)
    if path.is_symlink():
        path = path.resolve()
    parent = path.absolute().parent
    if not parent.is_dir():
        raise FMUBuildError(f"path: the directory {parent} does not exist")
    if path.exists() and not path.is_file():
        raise FMUBuildError(f"path: {path} exists and is not a regular file")
    members = archive_members(spec, fmi_version)
    with terminate_raises():
        partial = _partial_path(parent, path.name)
        try:
            with zipfile.ZipFile(partial, "w") as zf:
                for name in sorted(members):
                    # binaries deflate slowly and little; text compresses well
                    method = zipfile.ZIP_STORED if name.startswith("binaries/") else zipfile.ZIP_DEFLATED
                    zf.writestr(name, members[name], compress_type=method)
            os.replace(partial, path)
        except BaseException:
            partial.unlink(missing_ok=True)
            raise
    return path
