"""The small field validators of the platform file: each returns the value or raises
:class:`~vibmodel.errors.InputError` naming the field's path (``chains[1].bars[0].from``)."""
from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from ..errors import QUOTE_LIMIT, InputError, quote

#: input limits (docs/robustness.md): they keep memory and time linear and small
MAX_CHAINS = 10_000
MAX_BARS_PER_CHAIN = 100
MAX_JOINTS_PER_CHAIN = 100
MAX_MATERIALS = 10_000
MAX_NAME_CHARS = 200
MASS_RANGE = (1e-100, 1e100)                      # kg (and the largest inertia entry, kg·m²)
#: length of an axis, normal or local y (only its direction counts: its squares stay normal doubles)
DIRECTION_MIN, DIRECTION_MAX = 1e-100, 1e100
#: the largest joint stiffness or damping entry and material density (SI): products stay finite
MAX_COEFFICIENT = 1e100


def table(d: Any, path: str, form: str = "a table") -> dict:
    """``d`` when it is a table (a dict)."""
    if not isinstance(d, dict):
        raise InputError(path, f"must be {form}, got {quote(d)}")
    return d


def require(d: dict, key: str, path: str) -> Any:
    """The value of the required field ``key`` of table ``d`` at ``path``."""
    if key not in d:
        raise InputError(f"{path}.{key}" if path else key, "missing required field")
    return d[key]


def key_path(path: str, key: object) -> str:
    """``path.key`` for an error message, with an over-long (hostile) key cut short."""
    k = str(key)
    k = k if len(k) <= QUOTE_LIMIT else k[: QUOTE_LIMIT - 1] + "…"
    return f"{path}.{k}" if path else k


def no_unknown(d: dict, allowed: Iterable[str], path: str) -> None:
    """Refuse the first field of ``d`` not in ``allowed``."""
    for k in d:
        if k not in allowed:
            raise InputError(key_path(path, k), f"unknown field; expected one of {sorted(allowed)}")


def number(v: Any, path: str, positive: bool = False, nonneg: bool = False) -> float:
    """A finite number (not a bool) as a float; ``positive``: > 0, ``nonneg``: >= 0."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(path, f"must be a number, got {quote(v)}")
    try:
        x = float(v)
    except OverflowError:                          # an integer beyond the doubles
        raise InputError(path, f"must be finite, got {quote(v)}") from None
    if not math.isfinite(x):
        raise InputError(path, f"must be finite, got {quote(v)}")
    if positive and x <= 0:
        raise InputError(path, f"must be > 0, got {quote(v)}")
    if nonneg and x < 0:
        raise InputError(path, f"must be >= 0, got {quote(v)}")
    return x


def bounded(v: Any, path: str, limit: float = MAX_COEFFICIENT) -> float:
    """A number within ``0 … limit``."""
    x = number(v, path, nonneg=True)
    if x > limit:
        raise InputError(path, f"must be at most {limit:g}, got {quote(v)}")
    return x


def vector(v: Any, path: str, nonzero: bool = False) -> tuple[float, float, float]:
    """Three finite numbers; ``nonzero``: a direction of length within DIRECTION_MIN … DIRECTION_MAX."""
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise InputError(path, f"must be a list of 3 numbers, got {quote(v)}")
    a, b, c = v
    if type(a) is float and type(b) is float and type(c) is float and math.isfinite(a + b + c):
        out = (a, b, c)                            # the usual case, without a call per item
    else:   # (a finite sum of floats has no NaN nor infinity among its terms)
        out = (number(a, f"{path}[0]"), number(b, f"{path}[1]"), number(c, f"{path}[2]"))
    if nonzero and not DIRECTION_MIN <= math.hypot(*out) <= DIRECTION_MAX:
        raise InputError(path, f"must be a non-zero vector (a direction of length {DIRECTION_MIN:g} … "
                               f"{DIRECTION_MAX:g}), got {quote(list(v))}")
    return out


def shared_point(p: tuple, points: Iterable[tuple]) -> tuple:
    """The first of ``points`` equal to ``p`` bit for bit (== equates 0.0 and -0.0), else ``p`` (memory)."""
    return next((q for q in points if q == p and (0.0 not in p or repr(q) == repr(p))), p)


def string(v: Any, path: str) -> str:
    """A non-empty name of at most MAX_NAME_CHARS characters."""
    if not isinstance(v, str) or not v.strip():
        raise InputError(path, f"must be a non-empty string, got {quote(v)}")
    if len(v) > MAX_NAME_CHARS:
        raise InputError(path, f"must be at most {MAX_NAME_CHARS} characters, got {len(v)}: {quote(v)}")
    return v


def listed(v: Any, path: str, limit: int, what: str) -> list:
    """A list of at most ``limit`` items."""
    if not isinstance(v, list):
        raise InputError(path, f"must be a list, got {quote(v)}")
    if len(v) > limit:
        raise InputError(path, f"lists {len(v)} {what}; at most {limit} are supported")
    return v


def path_indices(token: str, n: int, what: str, path: str) -> tuple[int, ...]:
    """The indices an index token of a field path selects among ``n`` items: ``*`` all of them, else
    the one given (the parameter and sweep paths, ``chains[i].bars[j]``); an index beyond them is an
    :class:`~vibmodel.errors.InputError` at ``path``."""
    if token == "*":
        return tuple(range(n))
    i = int(token)
    if i >= n:
        raise InputError(path, f"{what} index {i} out of range ({n} {what}s)")
    return (i,)
