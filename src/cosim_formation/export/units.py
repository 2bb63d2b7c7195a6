"""SI unit strings of Modelica (``m/s2``, ``N.s/m``) as FMI ``BaseUnit`` exponents.

The modelDescription must define every unit it uses as exponents of the SI base units.
Modelica unit strings are products of unit symbols joined by ``.``, optionally with one
``/``, each symbol with an integer exponent written after it (``s2``, ``m-1``). This small
parser covers the SI base units, ``rad`` and the derived units a mechanics model uses; an
unknown symbol is an error, so that a unit is never silently written wrong.
"""

from __future__ import annotations

import re

from cosim_formation.errors import ExportError

#: FMI 2.0 BaseUnit attributes, in schema order.
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

#: Exponents of the SI base units for each unit symbol known here.
_SYMBOLS: dict[str, dict[str, int]] = {
    "kg": {"kg": 1},
    "g": {},  # handled by factor below
    "m": {"m": 1},
    "s": {"s": 1},
    "A": {"A": 1},
    "K": {"K": 1},
    "mol": {"mol": 1},
    "cd": {"cd": 1},
    "rad": {"rad": 1},
    "sr": {"rad": 2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "Hz": {"s": -1},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "Ohm": {"kg": 1, "m": 2, "s": -3, "A": -2},
    "1": {},
}
_FACTORS = {"g": 1e-3}
_FACTOR_RE = re.compile(r"^([A-Za-z]+|1)(-?\d+)?$")


def base_unit_exponents(unit: str) -> tuple[dict[str, int], float]:
    """Exponents of the SI base units and the factor of a Modelica unit string.

    Parameters
    ----------
    unit : str
        For example ``"m/s2"``, ``"N.s/m"``, ``"kg.m2"``, ``"1"``.

    Returns
    -------
    exponents : dict of str to int
        Non-zero exponents keyed by base unit (``kg``, ``m``, ``s``, ``A``, ``K``,
        ``mol``, ``cd``, ``rad``).
    factor : float
        Scale to the SI value (1 for coherent SI units).

    Raises
    ------
    ExportError
        An unknown symbol or a malformed string.

    """
    numerator, _, denominator = unit.partition("/")
    if "/" in denominator:
        raise ExportError(f"unit '{unit}': at most one '/' is allowed")
    exponents: dict[str, int] = {}
    factor = 1.0
    for part, sign in ((numerator, 1), (denominator, -1)):
        if not part:
            continue
        for factor_text in part.split("."):
            symbol, power = _parse_factor(factor_text, unit)
            for base, exp in _SYMBOLS[symbol].items():
                exponents[base] = exponents.get(base, 0) + sign * power * exp
            factor *= _FACTORS.get(symbol, 1.0) ** (sign * power)
    return {k: v for k, v in exponents.items() if v != 0}, factor


def _parse_factor(text: str, unit: str) -> tuple[str, int]:
    match = _FACTOR_RE.match(text)
    if not match or match.group(1) not in _SYMBOLS:
        known = ", ".join(sorted(_SYMBOLS))
        raise ExportError(f"unit '{unit}': unknown unit symbol '{text}' (known: {known})")
    return match.group(1), int(match.group(2) or 1)
