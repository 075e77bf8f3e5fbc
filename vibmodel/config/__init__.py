"""Platform files (TOML, schema ``vibmodel/1``, docs/file-format.md): load, validate, save, round-trip.

Every problem is raised as :class:`~vibmodel.errors.InputError` with the path of the field in the
file (``chains[1].bars[0].section.circle: must be > 0, got -0.01``). ``reading`` reads files (size
and type limits, one TOML parser), ``validation`` turns a parsed document into a ``Platform`` (with
``fields`` and ``joint_fields``), ``writing`` writes it back.
"""
from __future__ import annotations

from .fields import (
           DIRECTION_MAX,
           DIRECTION_MIN,
           MASS_RANGE,
           MAX_BARS_PER_CHAIN,
           MAX_CHAINS,
           MAX_COEFFICIENT,
           MAX_JOINTS_PER_CHAIN,
           MAX_MATERIALS,
           MAX_NAME_CHARS,
           path_indices,
)
from .reading import MAX_FILE_BYTES, load, loads, parse_toml, read_input_file
from .validation import CONNECT_RTOL, SCHEMA, STRUT_ORDERS, from_dict
from .writing import dumps, save, to_dict, toml_value

__all__ = ["CONNECT_RTOL", "DIRECTION_MAX", "DIRECTION_MIN", "MASS_RANGE", "MAX_BARS_PER_CHAIN", "MAX_CHAINS",
           "MAX_COEFFICIENT", "MAX_FILE_BYTES", "MAX_JOINTS_PER_CHAIN", "MAX_MATERIALS", "MAX_NAME_CHARS", "SCHEMA",
           "STRUT_ORDERS", "dumps", "from_dict", "load", "loads", "parse_toml", "path_indices", "read_input_file",
           "save", "to_dict", "toml_value"]
