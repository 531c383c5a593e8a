"""Locations of files shipped with drillproc (default parameters, JSON Schemas)."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
DATA_DIR = PACKAGE_DIR / "data"
# schemas/ at the top of the repository is the canonical copy; pipeline/schemas is a link to it
# so that a regular (non-editable) install ships the schemas inside the package.
SCHEMA_DIR = PACKAGE_DIR / "schemas"
DEFAULT_PARAMS = DATA_DIR / "drill_default.toml"


@lru_cache(maxsize=None)
def load_schema(name: str) -> dict:
    """Return the JSON Schema ``schemas/<name>.schema.json`` as a dict."""
    path = SCHEMA_DIR / f"{name}.schema.json"
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


#: what to do when a file fails its schema, by schema
_SCHEMA_HINTS = {
    "summary": "Re-run the drillproc analyse or drillproc simulate that wrote it",
    "recording": "Re-run drillproc ingest on the source export",
    "drill": "Fix the value in the parameter file or {overrides} (units and ranges: pipeline/data/drill_default.toml)",
}


def validate(instance, name: str, *, what: str, cli_what: str | None = None) -> None:
    """Validate ``instance`` against schema ``name``; raise a one-line error naming ``what``.

    The error's advice names the library's arguments (``overrides``) and, as its CLI form, the options
    (``--set``); ``cli_what`` is ``what`` in the CLI form, where it differs.
    """
    import jsonschema

    from .errors import WORDS, FormatError, worded

    validator_cls = jsonschema.validators.validator_for(load_schema(name))
    validator = validator_cls(load_schema(name))
    errors = sorted(validator.iter_errors(instance), key=lambda e: list(e.absolute_path))
    if errors:
        err = errors[0]
        loc = "/".join(str(p) for p in err.absolute_path) or "(top level)"
        hint = _SCHEMA_HINTS.get(name, "Check it against the schema")
        raise worded(FormatError, lambda w: f"{(cli_what or what) if w is WORDS['cli'] else what}: does not match "
                                            f"schemas/{name}.schema.json at '{loc}': {err.message}. "
                                            f"{hint.format(**w)}.")
