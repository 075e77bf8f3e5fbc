"""Platform files (TOML, schema ``vibmodel/1``, docs/file-format.md): load, validate, save, round-trip.

Every problem is an :class:`~vibmodel.errors.InputError` naming the field's path in the file
(``chains[1].bars[0].section.circle: must be > 0, got -0.01``). ``reading``: files (size and type
limits, one TOML parser); ``validation`` (with ``fields``, ``joint_fields``): document → ``Platform``;
``writing``: ``Platform`` → document and text.
"""
from __future__ import annotations

from . import fields
from .fields import path_indices
from .reading import MAX_FILE_BYTES, load, loads, parse_toml, read_input_file
from .validation import CONNECT_RTOL, SCHEMA, STRUT_ORDERS, from_dict
from .writing import dumps, save, to_dict

#: input limits (docs/robustness.md), also as ``config.fields.*``
DIRECTION_MIN, DIRECTION_MAX, MASS_RANGE = fields.DIRECTION_MIN, fields.DIRECTION_MAX, fields.MASS_RANGE
MAX_CHAINS, MAX_BARS_PER_CHAIN, MAX_JOINTS_PER_CHAIN = fields.MAX_CHAINS, fields.MAX_BARS_PER_CHAIN, fields.MAX_JOINTS_PER_CHAIN
MAX_MATERIALS, MAX_NAME_CHARS, MAX_COEFFICIENT = fields.MAX_MATERIALS, fields.MAX_NAME_CHARS, fields.MAX_COEFFICIENT

__all__ = ["CONNECT_RTOL", "DIRECTION_MAX", "DIRECTION_MIN", "MASS_RANGE", "MAX_BARS_PER_CHAIN", "MAX_CHAINS",
           "MAX_COEFFICIENT", "MAX_FILE_BYTES", "MAX_JOINTS_PER_CHAIN", "MAX_MATERIALS", "MAX_NAME_CHARS", "SCHEMA",
           "STRUT_ORDERS", "dumps", "from_dict", "load", "loads", "parse_toml", "path_indices",
           "read_input_file", "save", "to_dict"]
