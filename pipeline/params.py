"""Drill parameters: loading, validation and the quantities derived from them.

The parameter file is TOML with sections for grouping and names that are
unique across sections, so overrides address a parameter by name alone
(``delta``, ``d_1``, ``m_p``). Values are SI. The defaults (Table 1 of Ma et
al. 2019 plus documented choices) ship in ``pipeline/data/drill_default.toml``;
a user file only needs the values it changes.
"""

from __future__ import annotations

import functools
import math
import re
import sys
from pathlib import Path

import numpy as np

from ._resources import DEFAULT_PARAMS, validate
from .errors import WORDS, ArgumentError, ParameterError, UnknownParameterError, cli_text, worded

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def _read_toml(path: Path) -> dict:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(f"Parameter file '{path}' does not exist.") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"Parameter file '{path}' is not valid TOML: {exc}.") from None
    except UnicodeDecodeError as exc:
        raise ParameterError(f"Parameter file '{path}' is not UTF-8 text ({exc.reason} at byte {exc.start}); "
                             "save it as UTF-8 TOML.") from None
    except IsADirectoryError:
        raise ParameterError(f"Parameter file '{path}' is a directory; give a TOML file.") from None


def _line_of(path: Path, name: str, *, table: bool = False, section: str | None = None) -> int | None:
    """The line of a TOML file that assigns ``name`` (``name = ...``, bare or quoted), or None.

    With ``table``, the line that opens table ``name`` (``[name]``, ``[name.sub]``), or else one that
    assigns it (``name = {...}``, ``name.key = ...``). With ``section``, only an assignment inside
    table ``[section]`` (``""``: before the first table), so that a name given in two tables is found
    in the one meant.
    """
    def quoted(text):
        return rf"""(?:{re.escape(text)}|"{re.escape(text)}"|'{re.escape(text)}')"""

    key = quoted(name)
    pattern = re.compile(rf"^\s*(?:\[\s*{key}\s*[\].]|{key}\s*[.=])" if table else rf"^\s*{key}\s*=")
    header = re.compile(r"^\s*\[")
    inside = re.compile(rf"^\s*\[\s*{quoted(section)}\s*\]") if section else None
    current = section == ""                       # (before the first table header)
    try:
        with open(path, encoding="utf-8") as fh:
            for i, line in enumerate(fh, 1):
                if section is not None and header.match(line):
                    current = bool(inside and inside.match(line))
                    continue
                if (section is None or current) and pattern.match(line):
                    return i
    except (OSError, UnicodeDecodeError):
        return None
    return None


def _check_tables(doc: dict, path: Path, tables) -> None:
    """Refuse a table of ``doc`` that is not one of ``tables``, naming its line and the closest table.

    ``[pistn]`` was refused by its first parameter without a line ("'m_p' belongs in [piston], not
    [pistn]"), and an empty ``[pistn]`` was accepted without a word (session 21).
    """
    import difflib

    tables = list(tables)
    for section, table in doc.items():
        if not isinstance(table, dict) or section in tables:
            continue                          # (a NAME = value outside a table: _flatten says so)
        line = _line_of(path, section, table=True)
        where = f" (line {line})" if line else ""
        close = [t for t in tables if t.lower() == section.lower()]
        close += [t for t in difflib.get_close_matches(section, tables, n=2) if t not in close]
        if close:
            hint = (f"Did you mean {' or '.join(f'[{t}]' for t in close)}? (Every table is in the shipped "
                    "parameter file, pipeline/data/drill_default.toml.)")
        else:
            hint = f"Known tables: {', '.join(f'[{t}]' for t in tables)}."
        raise ParameterError(f"Parameter file '{path}': unknown table [{section}]{where}. {hint}")


def _flatten(doc: dict, path: Path, home: dict | None = None) -> tuple[dict, dict]:
    """Values and their tables of a parameter file; ``home``: the shipped table of each name.

    A name outside every table, or in two, is refused with its line and, where ``home`` knows the
    name, the table it belongs in (both were refused without a line; session 21's verification).
    """
    values, section_of = {}, {}
    home = home or {}
    for section, table in doc.items():
        if not isinstance(table, dict):
            line = _line_of(path, section, section="")
            where = f" (line {line})" if line else ""
            put = (f"put it under [{home[section]}]" if section in home else
                   "parameters are NAME = value lines under a [table] such as [piston]")
            raise ParameterError(f"Parameter file '{path}': '{section}'{where} is outside every table; {put}.")
        for name, value in table.items():
            if name in section_of and section_of[name] != section:
                line = _line_of(path, name, section=section)
                where = f" (line {line})" if line else ""
                belongs = f"; it belongs in [{home[name]}] only" if name in home else "; give it once"
                raise ParameterError(f"Parameter file '{path}': '{name}'{where} appears in both "
                                     f"[{section_of[name]}] and [{section}]{belongs}.")
            values[name] = value
            section_of[name] = section
    return values, section_of


#: Text parameters read in any case and stored as the schema spells them: ``method = "lsoda"`` in a file,
#: ``--set method=lsoda`` and ``--method lsoda`` all run LSODA (the file's value was refused by the schema's
#: case-sensitive list).
CASE_FREE = ("method",)

#: The library's argument for a label of ``DrillParams.sources`` that names a CLI option.
_SOURCE_ARGUMENT = {"--set": "overrides"}

#: Parameters that set how a simulation runs, not the drill: a report never counts them as a difference
#: between an analysis and a simulation (the analysis reads none of them).
RUN_SETTINGS = ("duration", "method", "rtol", "fs_out")


class DrillParams:
    """A complete, validated set of drill parameters (SI units).

    Attribute access reads a parameter (``params.m_p``, or ``params["m_p"]``; ``dir(params)`` lists
    them, and :func:`parameter_units` gives their units); the derived quantities of eq. 12 are
    properties. Instances are immutable; use :meth:`replace` for a modified copy.

    Parameters
    ----------
    values : dict
        Flat mapping name -> value.
    section_of : dict
        Flat mapping name -> section name in the TOML file.
    sources : list of str
        Files (and ``--set`` overrides) the values came from, in order.
    """

    def __init__(self, values: dict, section_of: dict, sources: list[str]):
        object.__setattr__(self, "_values", dict(values))
        object.__setattr__(self, "_section_of", dict(section_of))
        object.__setattr__(self, "sources", list(sources))

    def __getattr__(self, name):
        if name.startswith("_"):  # not a parameter; also keeps pickle/copy from recursing
            raise AttributeError(name)
        try:
            return self._values[name]
        except KeyError:
            raise self._unknown(name) from None

    def _unknown(self, name) -> UnknownParameterError:
        return UnknownParameterError(unknown_parameter(name, self._values, what="No drill parameter"))

    def __setattr__(self, name, value):
        raise AttributeError("DrillParams is immutable; use .replace(name=value)")

    def __reduce__(self):
        return (DrillParams, (self._values, self._section_of, self.sources))

    def __getitem__(self, name):
        try:
            return self._values[name]
        except (KeyError, TypeError):
            raise self._unknown(name) from None

    def __contains__(self, name):
        return name in self._values

    def __dir__(self):
        # the parameters too, so that a notebook completes params.<Tab> to m_p, P_in, ... (it offered the
        # methods alone: session 23's API audit)
        return sorted(set(super().__dir__()) | set(self._values))

    def _ipython_key_completions_(self) -> list[str]:
        """The parameter names, for IPython's completion of ``params["<Tab>``."""
        return list(self._values)

    def __repr__(self):
        return f"<DrillParams {len(self._values)} values from {', '.join(self.sources)}>"

    def as_dict(self) -> dict:
        """Flat name -> value mapping (a copy)."""
        return dict(self._values)

    def as_toml_dict(self) -> dict:
        """Nested section -> {name: value} mapping, as in the TOML file."""
        out: dict = {}
        for name, value in self._values.items():
            out.setdefault(self._section_of[name], {})[name] = value
        return out

    def coerce(self, name: str, value):
        """``value`` (often text from ``--set``) converted to the type of parameter ``name``.

        Raises :class:`ParameterError` naming the parameter for an unknown name or a value of
        the wrong kind.

        Parameters
        ----------
        name : str
            A parameter name.
        value : str, float, int or bool
            The new value; text is converted to the current value's type (bool: ``1``, ``true``,
            ``yes``, ``on`` are True, ``0``, ``false``, ``no``, ``off`` False, other text is refused;
            int: a whole number; float: finite).
            A value of another parameter type is returned unchanged, except that a parameter of
            :data:`CASE_FREE` (``method``) is read in any case and returned as the schema spells it.

        Returns
        -------
        bool, int, float or object
            The converted value, in the parameter's SI unit.

        Raises
        ------
        ParameterError
            Unknown name, or a value of the wrong kind.
        """
        if name not in self._values:
            raise worded(ParameterError, lambda w: unknown_parameter(name, self._values, words=w))
        current = self._values[name]
        if name in CASE_FREE and isinstance(value, str):
            value = self._listed_spelling(name, value)
        try:
            if isinstance(current, bool):
                if isinstance(value, str):
                    word = value.strip().lower()
                    if word in ("1", "true", "yes", "on"):
                        return True
                    if word in ("0", "false", "no", "off"):
                        return False
                    raise ValueError(word)          # 'ture' was False without a word
                return bool(value)
            if isinstance(current, int):
                number = float(value)
                if not number.is_integer():
                    raise ParameterError(f"Invalid value for parameter {name}: {value!r} is not a whole number "
                                         f"(it is a count or a seed; e.g. {name}={current}).")
                return int(number)
            if isinstance(current, float):
                number = float(value)
                if not math.isfinite(number):
                    raise ParameterError(f"Invalid value for parameter {name}: {value!r} is not a finite number"
                                         f"{self._si_hint(name)}.")
                return number
        except (TypeError, ValueError, OverflowError):
            kind = "boolean" if isinstance(current, bool) else "number"
            hint = self._si_hint(name) if kind == "number" else ""
            raise ParameterError(f"Invalid value for parameter {name}: {value!r} is not a {kind}{hint}.") from None
        return value

    def _listed_spelling(self, name: str, value: str) -> str:
        """``value`` spelt as the schema lists it (``"lsoda"`` -> ``"LSODA"``), else unchanged (the schema
        refuses it)."""
        from ._resources import load_schema

        table = load_schema("drill")["properties"].get(self._section_of.get(name), {})
        spec = table.get("properties", {}).get(name, {})
        listed = {str(word).lower(): word for word in spec.get("enum", ())}
        return listed.get(value.strip().lower(), value)

    def _si_hint(self, name: str) -> str:
        """``; give a plain number in SI units (m), no unit after it, e.g. delta=0.0001`` for a number."""
        unit = parameter_units().get(name, "-")
        si = "a plain number (no unit)" if unit == "-" else f"a plain number in SI units ({unit}), no unit after it"
        return f"; give {si}, e.g. {name}={self._values[name]:g}"

    def replace(self, _source: str = "override", **changes) -> "DrillParams":
        """Return a copy with ``changes`` applied (names must exist; text is converted).

        Parameters
        ----------
        _source : str, default "override"
            Label of this change in :attr:`sources` (``"--set"`` from :func:`load_params`).
        **changes
            Parameter name -> new value (converted by :meth:`coerce`).

        Returns
        -------
        DrillParams
            A new, validated instance; ``self`` is unchanged.

        Raises
        ------
        ParameterError
            An unknown name, a value of the wrong kind, or a value the schema refuses.
        """
        values = dict(self._values)
        for k, v in changes.items():
            values[k] = self.coerce(k, v)
        change = ", ".join(f"{k}={v}" for k, v in changes.items())
        new = DrillParams(values, self._section_of, self.sources + [f"{_source}: {change}"])
        # (sources keeps the CLI's label "--set" for overrides; an error of the library's call names its argument)
        new._validate(new.sources[-1], api_what=f"{_SOURCE_ARGUMENT.get(_source, _source)}: {change}")
        return new

    def _validate(self, what: str, api_what: str | None = None) -> None:
        """Refuse values the schema or eq. 12 rule out; ``what`` (``api_what`` in the library's words) says whence."""
        api_what = what if api_what is None else api_what
        try:
            validate(self.as_toml_dict(), "drill", what=f"Parameters ({api_what})", cli_what=f"Parameters ({what})")
        except Exception as exc:  # FormatError -> ParameterError
            raise ParameterError(str(exc), cli=cli_text(exc)) from None
        # the annular areas of eq. 12 must be positive (d_p1 = 0.06 m > d_p2 gave A1 < 0: analyse read
        # 18.0 m/s for the sample's 10.5 and the simulator never struck, both without a word)
        for small, area in (("d_p1", "the front-chamber area A1"), ("d_p4", "the rear-chamber area A2")):
            if self._values[small] >= self._values["d_p2"]:
                message = (f"{small} = {self._values[small]:g} m must be smaller than the collar d_p2 = "
                           f"{self._values['d_p2']:g} m: {area} = pi/4 (d_p2^2 - {small}^2) of eq. 12 is not positive")
                raise ParameterError(f"{message} ({api_what}).", cli=f"{message} ({what}).")

    # --- derived quantities (eq. 11 and eq. 12) -------------------------------------------
    @property
    def A1(self) -> float:
        """Front-chamber effective area, m² (eq. 12)."""
        return math.pi / 4 * (self.d_p2 ** 2 - self.d_p1 ** 2)

    @property
    def A2(self) -> float:
        """Rear-chamber effective area, m² (eq. 12)."""
        return math.pi / 4 * (self.d_p2 ** 2 - self.d_p4 ** 2)

    @property
    def K_p(self) -> float:
        """Viscous friction coefficient of the piston fits, kg/s (eq. 12).

        The third term uses d_p3 (the errata: printed d_p2).
        """
        return (math.pi * self.mu / math.sqrt(1.0 - self.epsilon ** 2)
                * (self.d_p1 * self.L_p1 / self.h_1 + self.d_p2 * self.L_p2 / self.h_2
                   + self.d_p3 * self.L_p3 / self.h_3 + self.d_p4 * self.L_p4 / self.h_4))

    @property
    def seal_coefficients(self) -> tuple[float, float, float]:
        """(c1, c2, c0) of the seal friction F_f = c1·P1 + c2·P2 + c0, in m², m², N (eq. 12)."""
        c1 = math.pi * self.d_p1 * self.b * self.f
        c2 = math.pi * self.d_p4 * self.b * self.f
        c0 = 2.0 * math.pi * (self.d_p1 + self.d_p4) * self.zeta
        return c1, c2, c0

    def seal_friction(self, p1, p2):
        """Seal friction force F_f in N for chamber pressures ``p1``, ``p2`` in Pa (eq. 12).

        Negative (sub-atmospheric) gauge pressures do not press the seal, so
        they are clipped at zero.

        Parameters
        ----------
        p1, p2 : float or ndarray
            Front- and rear-chamber gauge pressures, Pa (broadcast together).

        Returns
        -------
        float or ndarray
            F_f, N, of the broadcast shape of ``p1`` and ``p2``.
        """
        c1, c2, c0 = self.seal_coefficients
        return c1 * np.maximum(p1, 0.0) + c2 * np.maximum(p2, 0.0) + c0


#: Symbols the README and the paper write for a parameter, by its name in the parameter file.
SYMBOLS = {"δ": "delta"}


def unknown_parameter(name, known, *, what: str = "Unknown parameter", where: str = "", words=None) -> str:
    """The one-line message for a parameter name that is not in ``known``.

    The closest names ("Did you mean delta?", also for a symbol such as ``δ``) where there are any,
    else every known name (session 20's simulation review: ~90 names followed every hint); names
    joined with ``+``, each known, are a sweep's key.

    Parameters
    ----------
    name : str
        The name given.
    known : iterable of str
        The parameter names.
    what, where : str
        The message's start ("Unknown parameter") and what follows the name (" in --set").
    words : dict, optional
        :data:`pipeline.errors.WORDS` ``["api"]`` (default: ``overrides={...}``, ``pipeline.sim.sweep``) or
        ``["cli"]`` (``--set NAME=...``, ``drillproc sweep``), for the advice on names joined with ``+``.

    Returns
    -------
    str
    """
    import difflib

    text = str(name).strip()
    known = list(known)
    parts = [n.strip() for n in text.split("+")]
    if len(parts) > 1 and all(n in known for n in parts):
        if (words or WORDS["api"]) is WORDS["cli"]:
            each, sweep = " ".join(f"--set {n}=..." for n in parts), "drillproc sweep"
        else:
            each, sweep = "overrides={" + ", ".join(f"{n!r}: ..." for n in parts) + "}", "pipeline.sim.sweep"
        return (f"{what} '{name}'{where}: names joined with + vary together in {sweep} only; give "
                f"each its own value ({each}).")
    close = difflib.get_close_matches(text, known, n=3)
    same = [k for k in known if k.lower() == text.lower()]        # 'M_p': m_p first, not s_p
    close = same + [c for c in close if c not in same]
    if SYMBOLS.get(text) in known:
        close = [SYMBOLS[text]] + [c for c in close if c != SYMBOLS[text]]
    if close:
        return (f"{what} '{name}'{where}. Did you mean {' or '.join(close)}? (Every name is in the shipped "
                "parameter file, pipeline/data/drill_default.toml.)")
    return f"{what} '{name}'{where}. Known parameters: {', '.join(sorted(known))}."


#: A parameter more than this factor from its shipped value is warned of as a likely unit slip: a
#: value in mm given as m is 1000 × off, MPa as Pa 1e-6 ×, bar 1e-5 ×, L/min 6e4 ×, while drills of
#: one class differ by a few times at most (the what-if audit draws within 0.4-2.4 × of the shipped
#: values, P_out and K_rock at the ends). The [simulation] run settings (duration, rtol, seed, ...)
#: vary by design and are not judged; nor is a parameter shipped as 0.
SCALE_WARN_FACTOR = 30.0


def implausible_scale(params: "DrillParams", names=None) -> list[str]:
    """Messages for the parameters of ``params`` (all, or ``names``) more than
    :data:`SCALE_WARN_FACTOR` from their shipped value, with the unit they are given in.

    ``simulate --set delta=0.1`` (a clearance of 0.1 mm typed in mm, 1000 × the 1e-4 m shipped) ran
    without a word and gave physical-looking results (session 18's review).
    """
    shipped = _shipped()
    units = parameter_units()
    out = []
    for name in sorted(names if names is not None else params.as_dict()):
        value, ref = params._values.get(name), shipped._values.get(name)
        if shipped._section_of.get(name) == "simulation" or any(
                isinstance(x, bool) or not isinstance(x, (int, float)) for x in (value, ref)):
            continue
        if ref == 0 or value == 0 or not (math.isfinite(value) and math.isfinite(ref)):
            continue
        ratio = abs(value / ref)
        if 1.0 / SCALE_WARN_FACTOR <= ratio <= SCALE_WARN_FACTOR:
            continue
        unit = units.get(name, "")
        out.append(f"{name} = {value:g} {unit} is {ratio:.3g} × its shipped value {ref:g} {unit}. Parameters are "
                   f"in SI units ({unit}): a value in mm, MPa, bar or L/min is off by 1e3, 1e6, 1e5 or 6e4. "
                   "Check it.")
    return out


@functools.lru_cache(maxsize=1)
def _shipped() -> "DrillParams":
    """The shipped defaults, read once (DrillParams is immutable)."""
    return load_params()


#: an entry of ``DrillParams.sources`` made by :meth:`DrillParams.replace`: "<label>: name=value, ..."
_CHANGE_ENTRY = re.compile(r"^[\w\- ]+: [A-Za-z_]\w*=")


def parameter_files(params: "DrillParams") -> list[dict]:
    """The parameter files among ``params.sources`` as ``{"source", "path", "sha256"}``, for provenance.

    ``sources`` holds a file as it was given (``my_drill.toml``, relative to the directory the
    command ran in), which a reviewer can neither find nor check later; this gives its absolute
    path and content hash. The shipped defaults are identified by the drillproc commit, and the
    ``--set`` entries carry their values; neither is a file here. A source that is no longer a
    readable file gets ``sha256`` None.

    Parameters
    ----------
    params : DrillParams
        Its ``sources`` are read; the first (the shipped defaults) and the changes of
        :meth:`DrillParams.replace` (``--set``, ``override``, ``sweep`` entries) are left out.

    Returns
    -------
    list of dict
        ``{"source": as given, "path": absolute path, "sha256": hex digest or None}`` per file.
    """
    from .recording import file_sha256

    out = []
    for source in params.sources[1:]:
        if _CHANGE_ENTRY.match(source):    # "--set: m_p=8", "override: m_p=8" (replace), "sweep: ..."
            continue
        path = Path(source)
        try:
            digest = file_sha256(path) if path.is_file() else None
        except OSError:
            digest = None
        out.append({"source": source, "path": str(path.resolve()), "sha256": digest})
    return out


def load_params(path=None, overrides: dict | None = None) -> DrillParams:
    """Load drill parameters.

    Parameters
    ----------
    path : str or Path, optional
        A TOML parameter file. Its values replace the defaults; it may be partial.
    overrides : dict, optional
        name -> value applied last (the CLI's ``--set``).

    Returns
    -------
    DrillParams
        Validated against ``schemas/drill.schema.json``; values in SI units.

    Raises
    ------
    ArgumentError
        ``path`` not a file name, or ``overrides`` not a dict.
    ParameterError
        A missing, unreadable or invalid TOML file, an unknown or misplaced parameter, a
        value of the wrong kind or one the schema refuses (from the file or ``overrides``).
    """
    import os

    if path is not None and not isinstance(path, (str, os.PathLike)):
        raise ArgumentError(f"load_params: path must be a TOML file name (str or Path) or None, not "
                            f"{type(path).__name__} {path!r}; give values by name with overrides={{...}}.")
    if overrides is not None and not isinstance(overrides, dict):
        raise ArgumentError(f"load_params: overrides must be a dict of name -> value, not {type(overrides).__name__}.")
    values, section_of = _flatten(_read_toml(DEFAULT_PARAMS), DEFAULT_PARAMS)
    sources = ["drillproc defaults (pipeline/data/drill_default.toml)"]
    if path is not None:
        path = Path(path)
        user_doc = _read_toml(path)
        _check_tables(user_doc, path, dict.fromkeys(section_of.values()))
        user_values, user_sections = _flatten(user_doc, path, home=section_of)
        for name, value in user_values.items():
            if name not in values:
                line = _line_of(path, name)
                raise ParameterError(unknown_parameter(name, values, what=f"Parameter file '{path}': unknown parameter",
                                                       where=f" in [{user_sections[name]}]"
                                                             + (f" (line {line})" if line else "")))
            if isinstance(value, bool) and not isinstance(values[name], bool):
                # m_p = true was read as 1.0 kg (and the analysis gave 73.6 m/s): session 18's review
                raise ParameterError(f"Parameter file '{path}': {name} = {str(value).lower()} is a boolean, and "
                                     f"{name} is a number; give a number in SI units, e.g. {name} = "
                                     f"{values[name]!r}.")
            if isinstance(value, str) and not isinstance(values[name], str):
                # m_p = "8.0" was read as 8.0 without a word, though the schema asks for a number
                try:
                    fix = f"write it without the quotes: {name} = {float(value):g}"
                except ValueError:
                    fix = f"give a number in SI units, e.g. {name} = {values[name]!r}"
                raise ParameterError(f"Parameter file '{path}': {name} = {value!r} is text in quotes, and {name} is "
                                     f"a number; {fix}.")
            if user_sections[name] != section_of[name]:
                line = _line_of(path, name)
                raise ParameterError(f"Parameter file '{path}': '{name}'" + (f" (line {line})" if line else "")
                                     + f" belongs in [{section_of[name]}], not [{user_sections[name]}].")
            try:
                values[name] = DrillParams(values, section_of, []).coerce(name, value)
            except ParameterError as exc:
                raise ParameterError(f"Parameter file '{path}': {exc}",
                                     cli=f"Parameter file '{path}': {cli_text(exc)}") from None
        sources.append(str(path))
    params = DrillParams(values, section_of, sources)
    params._validate(sources[-1])
    if overrides:
        try:
            params = params.replace(_source="--set", **overrides)
        except ParameterError as exc:
            raise ParameterError(f"overrides: {exc}", cli=f"--set: {cli_text(exc)}") from None
    return params


def units_of(params: "DrillParams") -> dict:
    """The SI unit of each parameter of ``params`` that the shipped file documents (:func:`parameter_units`):
    ``summary.json``'s ``parameter_units``, beside ``parameters``, whose names carry no unit."""
    units = parameter_units()
    return {name: units[name] for name in params.as_dict() if name in units}


def parameter_units() -> dict:
    """Parameter name -> SI unit, as documented in the shipped parameter file.

    Every value line of ``drill_default.toml`` carries ``# unit, description``; the
    unit is the text before the first comma (``-`` for a pure number).
    """
    import re

    units = {}
    for line in DEFAULT_PARAMS.read_text(encoding="utf-8").splitlines():
        match = re.match(r"^\s*([A-Za-z_][A-Za-z_0-9]*)\s*=[^#]*#\s*([^,]+),", line)
        if match and len(match.group(2)) <= 12:
            units[match.group(1)] = match.group(2).strip()
    return units


def parse_assignment(text: str, option: str = "--set", example: str = "delta=1e-4") -> tuple[str, str]:
    """Split ``'NAME=VALUE'`` (from ``option``); raise a ParameterError naming the bad text.

    Parameters
    ----------
    text : str
        ``NAME=VALUE``; space around both is stripped.
    option : str, default "--set"
        The option named in the error.
    example : str, default "delta=1e-4"
        Example shown in the error.

    Returns
    -------
    tuple of (str, str)
        Name and value, both as text.

    Raises
    ------
    ParameterError
        No ``=``, or an empty name or value.
    """
    name, sep, value = str(text).partition("=")
    name, value = name.strip(), value.strip()
    if not sep or not name or not value:
        raise ParameterError(f"{option} {str(text)!r}: expected NAME=VALUE, e.g. {option} {example}.")
    return name, value


def parse_overrides(items, option: str = "--set") -> dict:
    """``["delta=1e-4", "m_p=8"]`` (repeated ``option``) -> ``{"delta": "1e-4", "m_p": "8"}``.

    A parameter given twice is a ParameterError naming both: the last one used to win without a word.

    Parameters
    ----------
    items : iterable of str or None
        ``NAME=VALUE`` texts.
    option : str, default "--set"
        The option named in errors.

    Returns
    -------
    dict of str to str
        Name -> value text (converted later by :meth:`DrillParams.coerce`).

    Raises
    ------
    ParameterError
        A malformed item, or a name given twice.
    """
    values, given = {}, {}
    for text in items or ():
        name, value = parse_assignment(text, option)
        if name in given:
            raise ParameterError(f"Parameter '{name}' is set twice ({option} '{given[name]}' and {option} "
                                 f"'{text}'); give each parameter once (to compare values, run drillproc sweep "
                                 f"--set {name}=V1,V2).")
        given[name], values[name] = text, value
    return values
