"""Pressure-unit parsing and conversion to SI (Pa).

drillproc stores pressures in pascal gauge internally. Readers convert at the
file boundary with :func:`factor_to_pa` and record the original unit in the metadata.
"""

from __future__ import annotations

import re

from .errors import WORDS, UnitError, worded

#: Canonical unit name -> factor to pascal.
PRESSURE_UNITS = {
    "Pa": 1.0,
    "kPa": 1e3,
    "MPa": 1e6,
    "GPa": 1e9,
    "bar": 1e5,
    "mbar": 1e2,
    "psi": 6894.757293168361,
    "hPa": 1e2,
    "kgf/cm^2": 98066.5,         # technical atmosphere (at): 1 kgf = 9.80665 N, exact by definition
}

# Spelling variants (lower-case, spaces removed) -> canonical name.
_ALIASES = {
    "pa": "Pa", "pascal": "Pa", "pascals": "Pa", "n/m^2": "Pa", "n/m2": "Pa", "n/m²": "Pa",
    "kpa": "kPa", "kilopascal": "kPa",
    "mpa": "MPa", "megapascal": "MPa", "n/mm^2": "MPa", "n/mm2": "MPa", "n/mm²": "MPa",
    "gpa": "GPa",
    "bar": "bar", "bars": "bar", "barg": "bar", "bar(g)": "bar",
    "mbar": "mbar", "millibar": "mbar",
    "psi": "psi", "lbf/in^2": "psi", "lbf/in2": "psi", "lb/in^2": "psi", "lbf/in²": "psi",
    "hpa": "hPa", "hectopascal": "hPa",
    "kn/m^2": "kPa", "kn/m2": "kPa", "kn/m²": "kPa", "mn/m^2": "MPa", "mn/m2": "MPa", "mn/m²": "MPa",
    "kgf/cm^2": "kgf/cm^2", "kgf/cm2": "kgf/cm^2", "kgf/cm²": "kgf/cm^2",
    "kg/cm^2": "kgf/cm^2", "kg/cm2": "kgf/cm^2", "kg/cm²": "kgf/cm^2",
}

# A gauge or absolute mark after a pressure unit (lower-case, spaces removed): 'bar(g)', 'barg', 'kPa g',
# 'MPa(gauge)'; 'bar(a)', 'bara', 'psia', 'kPa abs'.
_GAUGE_MARK = re.compile(r"^(?P<base>.+?)(?:\(g\)|\[g\]|\(gauge\)|\[gauge\]|gauge|_g|-g|g)$")
_ABSOLUTE_MARK = re.compile(r"^(?P<base>.+?)(?:\(a\)|\[a\]|\(abs\)|\[abs\]|\(absolute\)|absolute|abs|_a|-a|a)$")


def _unit_key(unit) -> str:
    return strip_brackets(re.sub(r"\s+", "", str(unit))).lower()


#: Spellings whose case names a different unit from the one a pressure channel plausibly holds:
#: 'mPa' is the millipascal and 'Mbar' the megabar (case-insensitive matching read them as MPa and
#: mbar, factors of 1e9 and 1e10 from the letter of the label); also 'mPA', 'MBar' and the like, with a
#: gauge or absolute mark. All-lower or all-upper spellings ('mpa', 'MPA', 'MBAR') carry no case and keep
#: their usual reading, as do 'Mpa' and 'mBar' (the prefix's own case).
_CASE_CLASHES = {"mPa": ("millipascal", "MPa"), "Mbar": ("megabar", "mbar")}


def case_clash_message(unit, where: str = "", words: dict | None = None, channel: str | None = None) -> str | None:
    """The refusal of a unit whose letter case names an implausible unit (:data:`_CASE_CLASHES`), or None.

    Parameters
    ----------
    unit : str
        A unit label as written (``'mPa'``, ``'[Mbar]'``, ``'mPa(g)'``).
    where : str, default ""
        What it belongs to (``"P2 (column 3)"`` or ``"--unit P2"``); its first word names the
        channel in the suggested ``--unit`` override.
    words : dict, optional
        The vocabulary of the advice (:data:`pipeline.errors.WORDS`: ``units=`` or ``--unit``); the CLI's by
        default.
    channel : str, optional
        The channel named in the advice; by default the first word of ``where``.

    Returns
    -------
    str or None
        The one-line message, without the file name; None for any other unit.
    """
    label = strip_brackets(re.sub(r"\s+", "", str(unit)))
    bases = [label]                                          # 'mPa', and without a mark: 'mPa(g)', 'Mbara'
    for mark in (_GAUGE_MARK, _ABSOLUTE_MARK):
        m = mark.match(label.lower())
        if m:
            bases.append(label[:len(m.group("base"))])
    for base in bases:
        reading = _CASE_CLASHES.get(base)
        if reading is None and base.lower() == "mpa" and base[0] == "m" and base[1:] != "pa":
            reading = _CASE_CLASHES["mPa"]                   # 'mPA', 'mpA': a lower-case m, a capital after it
        if reading is None and base.lower() == "mbar" and base[0] == "M" and not base.isupper():
            reading = _CASE_CLASHES["Mbar"]                  # 'MBar': a capital M, not all capitals
        if reading is not None:
            literal, meant = reading
            if base != label and _ABSOLUTE_MARK.match(label.lower()) and not _GAUGE_MARK.match(label.lower()):
                meant += "(a)"                                # keep it absolute: 'mPa(a)' -> MPa(a)
            if channel is None:
                channel = where.split(" (")[0].removeprefix("--unit ") if where else "CHANNEL"
            for_what = f" for {where}" if where else ""
            words = WORDS["cli"] if words is None else words
            return (f"Unit '{unit}'{for_what} reads as the {literal}, which no chamber pressure is given in; "
                    f"if the channel is in {meant}, say so with {words['given']('units', channel, meant)}.")
    return None


def absolute_base(unit: str | None) -> str | None:
    """The pressure unit of an absolute-pressure label (``'bar(a)'``, ``'psia'``, ``'kPa abs'`` -> its
    canonical name), else None.

    Parameters
    ----------
    unit : str or None
        A unit label; spaces, enclosing brackets and case are ignored.

    Returns
    -------
    str or None
        A key of :data:`PRESSURE_UNITS` (``"bar"`` for ``'bar(a)'``); None for a gauge or plain
        unit, a non-pressure unit or None.
    """
    if unit is None:
        return None
    key = _unit_key(unit)
    m = _ABSOLUTE_MARK.match(key)
    if m and key not in _ALIASES and m.group("base") in _ALIASES:
        return _ALIASES[m.group("base")]
    return None

#: Units that are not pressures but may legitimately appear on extra channels.
OTHER_UNITS = {"s", "m", "m/s", "m/s^2", "m/s2", "m/s²", "g", "v", "mv", "a", "ma", "n", "kn",
               "°c", "degc", "c", "k", "hz", "rpm", "l/min", "m^3/s", "m3/s", "-", "1", "none", ""}


def known_units_text() -> str:
    return ", ".join(PRESSURE_UNITS)


def normalize_unit(unit: str | None, *, context: str = "", words: dict | None = None,
                   channel: str | None = None) -> str | None:
    """Return the canonical pressure-unit name for ``unit``.

    Returns None for an empty unit. Raises :class:`UnitError` for a unit that
    is not a known pressure unit.

    Parameters
    ----------
    unit : str or None
        A unit label (``'[bar]'``, ``'MPa(g)'``, ``'N/mm^2'``); spaces, enclosing brackets and
        case are ignored, a gauge mark is accepted.
    context : str, default ""
        What the unit belongs to (``"P2 (column 3)"``, ``"--unit P2"``), named in the error.
    words : dict, optional
        The vocabulary of the error's advice (:data:`pipeline.errors.WORDS`: ``units=`` or ``--unit``); by
        default both: the library's as ``str()`` of the error, the CLI's as its ``cli``.
    channel : str, optional
        The channel named in the advice; by default the first word of ``context``.

    Returns
    -------
    str or None
        A key of :data:`PRESSURE_UNITS`; None for None, ``""``, ``"none"`` or ``"-"``.

    Raises
    ------
    UnitError
        An absolute-pressure unit (``'bar(a)'``: the message says how to ingest it), or a unit
        that is no known pressure unit.
    """
    if unit is None:
        return None
    key = _unit_key(unit)      # "[bar]", "(MPa)", "bar(g)"
    if key in ("", "none", "-"):
        return None
    gauge = _GAUGE_MARK.match(key)

    def refusal(w):
        clash = case_clash_message(unit, context, w, channel)
        if clash is not None:
            return clash
        if key in _ALIASES or (gauge and gauge.group("base") in _ALIASES):
            return None
        base = absolute_base(unit)
        if base is not None:
            return absolute_message(unit, context, base, w, channel)
        return (f"Unknown pressure unit '{unit}'{f' for {context}' if context else ''}. Known units: "
                f"{known_units_text()}. Override it with {w['given']('units', 'CHANNEL', 'UNIT')}.")

    if refusal(WORDS["cli"]) is not None:
        # without words, in both: the library's (units=) as str(), the CLI's (--unit) as its cli (session 23)
        raise UnitError(refusal(words)) if words is not None else worded(UnitError, refusal)
    if key in _ALIASES:
        return _ALIASES[key]
    return _ALIASES[gauge.group("base")]                    # 'kPa(g)', 'MPag', 'psi(g)', 'bar gauge'


def absolute_message(unit, where: str, base: str, words: dict | None = None, channel: str | None = None) -> str:
    """The refusal of an absolute-pressure unit ``unit`` (``base``: its pressure unit) for ``where``.

    Parameters
    ----------
    unit : str
        The absolute unit as written (``'bar(a)'``).
    where : str
        What it belongs to (``"P2 (column 3)"`` or ``"--unit P2"``), or ``""``; its first word
        names the channel in the suggested ``--unit`` override.
    base : str
        Its pressure unit (:func:`absolute_base`).
    words : dict, optional
        The vocabulary of the advice (:data:`pipeline.errors.WORDS`: ``ambient=``, ``units=`` or ``--ambient``,
        ``--unit``); the CLI's by default.
    channel : str, optional
        The channel named in the suggested override; by default the first word of ``where``.

    Returns
    -------
    str
        The one-line message, without the file name.
    """
    override = channel or (where.split(" (")[0].removeprefix("--unit ") if where else "CHANNEL")
    for_what = f" for {where}" if where else ""
    words = WORDS["cli"] if words is None else words
    ambient = ("drillproc ingest --ambient 101.3kPa" if words is WORDS["cli"]
               else "ambient=101300, in Pa absolute")
    return (f"'{unit}'{for_what} is an absolute pressure; drillproc stores gauge pressure (the cavitation floor is "
            "-0.09 MPa gauge), and the ambient pressure to subtract is not in the file. Ingest it with the "
            f"barometric pressure at the test ({ambient}), export the channel as gauge "
            "pressure, or, if the sensor reads gauge after all, ingest it with "
            f"{words['given']('units', override, base)}.")


#: Ambient (barometric) pressures admitted by :func:`parse_ambient`, Pa absolute: a mine at altitude
#: (~4,500 m: ~58 kPa) down to a deep mine's workings (~3 km below the surface: ~135 kPa), with margin.
AMBIENT_RANGE_PA = (40.0e3, 150.0e3)


def parse_ambient(text, option: str = "--ambient") -> float:
    """An ambient (barometric) pressure such as ``'101.3kPa'``, ``'1013 mbar'`` or ``'101325'`` (Pa), in Pa.

    The value is absolute by nature; a gauge mark is refused. Outside :data:`AMBIENT_RANGE_PA`
    it is refused too: ``1.013`` with its unit left out would otherwise read as 1 Pa.

    Parameters
    ----------
    text : str or float
        A number with an optional pressure unit (absolute marks such as ``'bar(a)'`` allowed); a
        number without unit is Pa.
    option : str, default "--ambient"
        The option named in the error.

    Returns
    -------
    float
        The ambient pressure, Pa absolute.

    Raises
    ------
    UnitError
        No number, a gauge mark, an unknown unit, or a value outside :data:`AMBIENT_RANGE_PA`.
    """
    s = str(text).strip()
    m = re.match(r"^([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*)$", s)
    if not m:
        raise UnitError(f"{option} {text}: give a pressure with its unit, e.g. {option} 101.3kPa.")
    value, unit = float(m.group(1)), m.group(2).strip()
    if unit:
        key = _unit_key(unit)
        gauge = _GAUGE_MARK.match(key)
        if key not in _ALIASES and gauge and gauge.group("base") in _ALIASES:
            raise UnitError(f"{option} {text}: the ambient pressure is absolute; give it without a gauge mark, "
                            f"e.g. {option} 101.3kPa.")
        base = absolute_base(unit) or (_ALIASES.get(key))
        if base is None:
            raise UnitError(f"{option} {text}: unknown pressure unit '{unit}'. Known units: {known_units_text()}.")
        value *= PRESSURE_UNITS[base]
    lo, hi = AMBIENT_RANGE_PA
    if not lo <= value <= hi:
        raise UnitError(f"{option} {text}: {value:.6g} Pa is no ambient pressure ({lo / 1e3:g}-{hi / 1e3:g} kPa "
                        f"absolute); give its unit, e.g. {option} 101.3kPa or {option} 1013mbar.")
    return value


def is_pressure_unit(unit: str | None) -> bool:
    """True for a known pressure unit in any accepted spelling (gauge marks included, absolute ones not).

    Parameters
    ----------
    unit : str or None
        A unit label.

    Returns
    -------
    bool
        False also for an empty unit; True for ``'mPa'`` and ``'Mbar'``, which are pressure units that
        :func:`normalize_unit` refuses.
    """
    try:
        return normalize_unit(unit) is not None
    except UnitError:
        return unit is not None and case_clash_message(unit) is not None   # a pressure unit, refused later


def factor_to_pa(unit: str) -> float:
    """Factor that converts a value in ``unit`` to pascal.

    Parameters
    ----------
    unit : str
        A pressure unit in any spelling :func:`normalize_unit` accepts.

    Returns
    -------
    float
        Pa per ``unit`` (1e5 for ``"bar"``).

    Raises
    ------
    UnitError
        No unit, an unknown unit or an absolute-pressure unit.
    """
    canonical = normalize_unit(unit)
    if canonical is None:
        raise UnitError("No unit given; cannot convert to Pa. Known units: " + known_units_text())
    return PRESSURE_UNITS[canonical]


_DECORATION = re.compile(r"^\s*(?P<name>.*?)\s*(?:\[(?P<b>[^\]]*)\]|\((?P<p>[^)]*)\)|\{(?P<c>[^}]*)\})\s*$")


def strip_brackets(text: str) -> str:
    """A unit without its enclosing brackets: ``'[bar]'`` → ``'bar'``, ``'(bar(g))'`` → ``'bar(g)'``.

    Brackets that belong to the unit (``bar(g)``) are kept; unbalanced ones at the ends are dropped.

    Parameters
    ----------
    text : str
        A unit, possibly in brackets (anything else is converted with ``str``).

    Returns
    -------
    str
    """
    s = str(text).strip()
    while len(s) >= 2 and (s[0], s[-1]) in (("[", "]"), ("(", ")")):
        s = s[1:-1].strip()
    if s.count("(") != s.count(")") or s.count("[") != s.count("]"):
        s = s.strip("[]() ")
    return s


def split_name_unit(label: str) -> tuple[str, str | None]:
    """Split a column label such as ``'p_rear [bar]'`` or ``'P2 (MPa)'`` into name and unit.

    Parameters
    ----------
    label : str
        The column label; the unit is in a trailing ``[...]``, ``(...)`` or ``{...}``.

    Returns
    -------
    tuple of (str, str or None)
        The name, and the unit (None without decoration or with empty brackets). A label
        that is only a decoration (``'[bar]'``) is returned whole as the name, with no unit.
    """
    m = _DECORATION.match(label)
    if m and m.group("name"):
        unit = m.group("b") or m.group("p") or m.group("c")
        return m.group("name"), (unit.strip() if unit is not None else None)
    return label.strip(), None
