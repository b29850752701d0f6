"""docs/rig.md's frame tables are the DBC files' own (regenerated and compared)."""

from pathlib import Path

from afc_hil.can.dbc_doc import frame_tables

DOC = Path(__file__).resolve().parents[2] / "docs" / "rig.md"


def test_rig_doc_quotes_the_dbc_tables() -> None:
    text = DOC.read_text()
    quoted = text.split("<!-- dbc tables begin -->\n", 1)[1].split("<!-- dbc tables end -->", 1)[0]
    assert quoted.strip() == frame_tables().strip()
    assert "Calibration" in quoted and "0x080" in quoted
