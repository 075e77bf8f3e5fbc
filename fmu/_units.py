"""Unit strings → SI base-unit exponents for FMI ``<UnitDefinitions>``.

A unit string is a product of tokens separated by ``.``, optionally divided by
further products after ``/``; each token may carry an integer exponent
(``m2``, ``s-2``).  Examples: ``"N"``, ``"N.m"``, ``"m/s2"``, ``"kg.m2"``, ``"1"``.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

BASE_NAMES = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

#: token -> (factor, exponents over BASE_NAMES)
_TOKENS: dict[str, tuple[float, tuple[int, ...]]] = {
    "1": (1.0, (0, 0, 0, 0, 0, 0, 0, 0)),
    "kg": (1.0, (1, 0, 0, 0, 0, 0, 0, 0)),
    "g": (1e-3, (1, 0, 0, 0, 0, 0, 0, 0)),
    "m": (1.0, (0, 1, 0, 0, 0, 0, 0, 0)),
    "mm": (1e-3, (0, 1, 0, 0, 0, 0, 0, 0)),
    "cm": (1e-2, (0, 1, 0, 0, 0, 0, 0, 0)),
    "km": (1e3, (0, 1, 0, 0, 0, 0, 0, 0)),
    "s": (1.0, (0, 0, 1, 0, 0, 0, 0, 0)),
    "ms": (1e-3, (0, 0, 1, 0, 0, 0, 0, 0)),
    "min": (60.0, (0, 0, 1, 0, 0, 0, 0, 0)),
    "h": (3600.0, (0, 0, 1, 0, 0, 0, 0, 0)),
    "A": (1.0, (0, 0, 0, 1, 0, 0, 0, 0)),
    "K": (1.0, (0, 0, 0, 0, 1, 0, 0, 0)),
    "mol": (1.0, (0, 0, 0, 0, 0, 1, 0, 0)),
    "cd": (1.0, (0, 0, 0, 0, 0, 0, 1, 0)),
    "rad": (1.0, (0, 0, 0, 0, 0, 0, 0, 1)),
    "deg": (math.pi / 180.0, (0, 0, 0, 0, 0, 0, 0, 1)),
    "N": (1.0, (1, 1, -2, 0, 0, 0, 0, 0)),
    "kN": (1e3, (1, 1, -2, 0, 0, 0, 0, 0)),
    "Pa": (1.0, (1, -1, -2, 0, 0, 0, 0, 0)),
    "MPa": (1e6, (1, -1, -2, 0, 0, 0, 0, 0)),
    "GPa": (1e9, (1, -1, -2, 0, 0, 0, 0, 0)),
    "J": (1.0, (1, 2, -2, 0, 0, 0, 0, 0)),
    "W": (1.0, (1, 2, -3, 0, 0, 0, 0, 0)),
    "Hz": (1.0, (0, 0, -1, 0, 0, 0, 0, 0)),
    "V": (1.0, (1, 2, -3, -1, 0, 0, 0, 0)),
}

#: conventional quantity names for the declared types of common units
QUANTITIES = {
    "N": "Force", "N.m": "Torque", "rad": "Angle", "m": "Length", "rad/s": "AngularVelocity",
    "m/s": "Velocity", "m/s2": "Acceleration", "rad/s2": "AngularAcceleration",
    "1": "Dimensionless", "kg": "Mass", "s": "Time", "N/m": "TranslationalStiffness",
    "N.m/rad": "RotationalStiffness", "Pa": "Pressure", "J": "Energy", "W": "Power",
}

_TOKEN_RE = re.compile(r"^([A-Za-z]+|1)(-?[0-9]+)?$")


@dataclass(frozen=True)
class UnitDef:
    """An FMI unit: its name, SI exponents and conversion factor."""

    name: str
    exponents: tuple[int, ...]
    factor: float

    def base_unit_attributes(self) -> dict[str, str]:
        """Attributes of the ``<BaseUnit>`` element (empty for a pure number)."""
        attrs = {k: str(e) for k, e in zip(BASE_NAMES, self.exponents, strict=True) if e != 0}
        if self.factor != 1.0:
            attrs["factor"] = repr(self.factor)
        return attrs


def parse_unit(unit: str) -> UnitDef:
    """Parse a unit string.

    Parameters
    ----------
    unit : str
        Unit such as ``"N.m"`` or ``"m/s2"``.

    Returns
    -------
    UnitDef

    Raises
    ------
    ValueError
        If the string is empty or holds an unknown token.
    """
    if not isinstance(unit, str) or not unit.strip():
        raise ValueError(f"empty or non-string unit {unit!r}")
    parts = unit.split("/")
    factor = 1.0
    exps = [0] * len(BASE_NAMES)
    for p_index, part in enumerate(parts):
        sign = 1 if p_index == 0 else -1
        for token in part.split("."):
            match = _TOKEN_RE.match(token)
            if not match or match.group(1) not in _TOKENS:
                raise ValueError(f"unknown unit token {token!r} in {unit!r}; known tokens: "
                                 + ", ".join(sorted(_TOKENS)))
            power = int(match.group(2)) if match.group(2) else 1
            f, e = _TOKENS[match.group(1)]
            factor *= f ** (sign * power)
            for i, ei in enumerate(e):
                exps[i] += sign * power * ei
    return UnitDef(unit, tuple(exps), factor)


def derivative_unit(unit: str) -> str:
    """The unit of the time derivative of a quantity in ``unit``.

    Examples: ``m`` → ``m/s``, ``m/s`` → ``m/s2``, ``rad/s2`` → ``rad/s3``, ``1`` → ``1/s``.
    """
    match = re.match(r"^(.*)/s(-?[0-9]+)?$", unit)
    if match:
        power = int(match.group(2)) if match.group(2) else 1
        return f"{match.group(1)}/s{power + 1}"
    return f"{unit}/s"
