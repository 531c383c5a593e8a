"""Pressure-unit parsing and conversion to SI (Pa).

drillproc stores pressures in pascal gauge internally. Readers convert at the
file boundary with :func:`factor_to_pa` and record the original unit in the metadata.
"""

from __future__ import annotations

import re

from .errors import UnitError

#: Canonical unit name -> factor to pascal.
PRESSURE_UNITS = {
    "Pa": 1.0,
    "kPa": 1e3,
    "MPa": 1e6,
    "GPa": 1e9,
    "bar": 1e5,
    "mbar": 1e2,
    "psi": 6894.757293168361,
}

# Spelling variants (lower-case, spaces removed) -> canonical name.
_ALIASES = {
    "pa": "Pa", "pascal": "Pa", "pascals": "Pa", "n/m^2": "Pa", "n/m2": "Pa", "n/m²": "Pa",
    "kpa": "kPa", "kilopascal": "kPa",
    "mpa": "MPa", "megapascal": "MPa", "n/mm^2": "MPa", "n/mm2": "MPa", "n/mm²": "MPa",
    "gpa": "GPa",
    "bar": "bar", "bars": "bar", "barg": "bar", "bar(g)": "bar",
    "mbar": "mbar", "millibar": "mbar",
    "psi": "psi", "psig": "psi", "lbf/in^2": "psi", "lbf/in2": "psi", "lb/in^2": "psi",
}

#: Units that are not pressures but may legitimately appear on extra channels.
OTHER_UNITS = {"s", "m", "m/s", "m/s^2", "m/s2", "m/s²", "g", "v", "mv", "a", "ma", "n", "kn",
               "°c", "degc", "c", "k", "hz", "rpm", "l/min", "m^3/s", "m3/s", "-", "1", "none", ""}


def known_units_text() -> str:
    return ", ".join(PRESSURE_UNITS)


def normalize_unit(unit: str | None, *, context: str = "") -> str | None:
    """Return the canonical pressure-unit name for ``unit``.

    Returns None for an empty unit. Raises :class:`UnitError` for a unit that
    is not a known pressure unit.
    """
    if unit is None:
        return None
    key = strip_brackets(re.sub(r"\s+", "", str(unit))).lower()      # "[bar]", "(MPa)", "bar(g)"
    if key in ("", "none", "-"):
        return None
    if key in _ALIASES:
        return _ALIASES[key]
    where = f" for {context}" if context else ""
    raise UnitError(f"Unknown pressure unit '{unit}'{where}. Known units: {known_units_text()}. "
                    "Override it with --unit CHANNEL=UNIT.")


def is_pressure_unit(unit: str | None) -> bool:
    try:
        return normalize_unit(unit) is not None
    except UnitError:
        return False


def factor_to_pa(unit: str) -> float:
    """Factor that converts a value in ``unit`` to pascal."""
    canonical = normalize_unit(unit)
    if canonical is None:
        raise UnitError("No unit given; cannot convert to Pa. Known units: " + known_units_text())
    return PRESSURE_UNITS[canonical]


_DECORATION = re.compile(r"^\s*(?P<name>.*?)\s*(?:\[(?P<b>[^\]]*)\]|\((?P<p>[^)]*)\)|\{(?P<c>[^}]*)\})\s*$")


def strip_brackets(text: str) -> str:
    """A unit without its enclosing brackets: ``'[bar]'`` → ``'bar'``, ``'(bar(g))'`` → ``'bar(g)'``.

    Brackets that belong to the unit (``bar(g)``) are kept; unbalanced ones at the ends are dropped.
    """
    s = str(text).strip()
    while len(s) >= 2 and (s[0], s[-1]) in (("[", "]"), ("(", ")")):
        s = s[1:-1].strip()
    if s.count("(") != s.count(")") or s.count("[") != s.count("]"):
        s = s.strip("[]() ")
    return s


def split_name_unit(label: str) -> tuple[str, str | None]:
    """Split a column label such as ``'p_rear [bar]'`` or ``'P2 (MPa)'`` into name and unit."""
    m = _DECORATION.match(label)
    if m and m.group("name"):
        unit = m.group("b") or m.group("p") or m.group("c")
        return m.group("name"), (unit.strip() if unit is not None else None)
    return label.strip(), None
