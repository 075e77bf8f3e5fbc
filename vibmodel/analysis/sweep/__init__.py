r"""Parameter sweeps: eigenpulsations against one (or several linked) parameters.

:mod:`.paths` (which field a value sets), :mod:`.execution` (:func:`sweep`: chunks on any executor),
:mod:`.tracking` (modes followed by shape continuity) and :mod:`.result` (:class:`Sweep`).
"""
from .execution import DEFAULT_CHUNK, batched_chunk, chunk_ranges, loop_chunk, run_chunks, sweep
from .paths import (
                    KNOWN_PATHS,
                    Target,
                    apply_value,
                    apply_values_state,
                    as_values,
                    check_values,
                    parse_range,
                    path_unit,
                    resolve,
                    resolve_all,
)
from .result import Sweep
from .tracking import TRACKINGS, mac_order

__all__ = ["DEFAULT_CHUNK", "batched_chunk", "chunk_ranges", "loop_chunk", "run_chunks", "sweep", "KNOWN_PATHS",
           "Target", "apply_value", "apply_values_state", "as_values", "check_values", "parse_range", "path_unit",
           "resolve", "resolve_all", "Sweep", "TRACKINGS", "mac_order"]
