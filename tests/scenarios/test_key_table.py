"""The key table of docs/scenarios.md is the one generated from the schema."""

import re
from pathlib import Path

from vlab.scenarios.schema import SCHEMA, markdown_table

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"


def test_doc_key_table_is_the_generated_one():
    text = DOC.read_text()
    found = re.search(r"<!-- keys:begin -->\n(.*?)<!-- keys:end -->", text, re.S)
    assert found, "docs/scenarios.md lacks the <!-- keys:begin --> / <!-- keys:end --> markers"
    assert found.group(1) == markdown_table(), (
        "docs/scenarios.md key table is stale: regenerate it with "
        "`python -m vlab.scenarios.schema --markdown` and paste it between the markers")


def test_table_has_one_row_per_key_with_its_default():
    rows = [ln for ln in markdown_table().splitlines()[2:]]
    assert [r.split("`")[1] for r in rows] == list(SCHEMA)
    row = next(r for r in rows if r.startswith("| `main_step_ms` |"))
    assert row.split(" | ")[1:4] == ["number", "`5.0`", "ms"]
