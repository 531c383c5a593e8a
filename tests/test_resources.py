"""Files shipped with the package: the schemas inside it are the repository's schemas/."""

from pathlib import Path

import pytest

from pipeline._resources import SCHEMA_DIR, load_schema

REPO_SCHEMAS = Path(__file__).resolve().parents[1] / "schemas"


@pytest.mark.parametrize("name", ["recording", "drill", "summary"])
def test_package_schemas_are_the_repository_schemas(name):
    shipped = SCHEMA_DIR / f"{name}.schema.json"
    assert shipped.read_bytes() == (REPO_SCHEMAS / f"{name}.schema.json").read_bytes()
    assert load_schema(name)["$schema"].startswith("https://json-schema.org/")
