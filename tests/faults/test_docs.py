"""docs/faults.md has a row for every registered fault kind, naming each of its parameters."""

from pathlib import Path

import pytest

from afc_hil.faults import FAULTS

DOC = (Path(__file__).resolve().parents[2] / "docs" / "faults.md").read_text()
COMMON = ("direction", "seed")  # every bus kind's, described once


@pytest.mark.parametrize("name", FAULTS.names())
def test_every_kind_and_parameter_is_documented(name):
    rows = [line for line in DOC.splitlines() if line.startswith(f"| `{name}` |")]
    assert rows, f"docs/faults.md has no row for {name}"
    for param in FAULTS.get(name).parameters():
        assert param in COMMON or f"`{param}`" in rows[0], f"{name}: parameter {param} not in its row"
