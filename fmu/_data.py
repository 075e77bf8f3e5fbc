"""The numbers-only model file ``resources/lti_model.bin`` read by the runtime at instantiation.

Layout (little-endian, every field 8 bytes; mirrored by ``runtime/lti_model.h``): ``LTIMODEL``,
format version, ``nx nu ny nblocks``, 16 token bytes, block kinds, block sizes, then the float64
arrays ``A B C D x0 V W Bz Cz S`` (row-major; ``S`` the balancing scale) and the block parameters, and the CRC-32 (zlib's)
of everything before it, as a u64.
"""
from __future__ import annotations

import struct
import zlib

import numpy as np

from ._realize import Realisation
from ._spec import ModelSpec

FORMAT_VERSION = 2
MODEL_FILE = "lti_model.bin"

def model_file_bytes(spec: ModelSpec, real: Realisation) -> bytes:
    """The model file of ``spec`` with its block realisation ``real``."""
    A, B, C, D = spec.A, spec.B, spec.C, spec.D
    Bz = real.W @ B
    Cz = C @ real.V
    kinds = [b.kind for b in real.blocks]
    sizes = [b.size for b in real.blocks]
    params = [p for b in real.blocks for p in b.params]
    head = b"LTIMODEL" + struct.pack("<5Q", FORMAT_VERSION, spec.nx, spec.nu, spec.ny, len(kinds)) + spec.token
    head += struct.pack(f"<{len(kinds)}Q", *kinds) + struct.pack(f"<{len(sizes)}Q", *sizes)
    arrays = [A, B, C, D, spec.x0, real.V, real.W, Bz, Cz, real.balance, np.asarray(params, dtype=float)]
    body = b"".join(np.ascontiguousarray(a, dtype="<f8").tobytes() for a in arrays)
    data = head + body
    return data + struct.pack("<Q", zlib.crc32(data))
