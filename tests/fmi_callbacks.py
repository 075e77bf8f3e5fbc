"""FMI 2 callbacks for fmpy instances whose log messages a test reads."""
from __future__ import annotations

from fmpy.fmi2 import (
    calloc,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    free,
)


def logging_callbacks(messages: list[str]) -> fmi2CallbackFunctions:
    """Callbacks that append every message the FMU logs to ``messages`` (decoded, unformatted).

    Keep the returned object alive as long as the instance (e.g. as an attribute of it): the FMU calls
    through it. Passed as ``instantiate(callbacks=...)``, it does not touch fmpy's process-wide logging
    proxy (unlike fmpy's ``logger=`` arguments)."""
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda c, n, st, cat, msg: messages.append(msg.decode()))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return cb
