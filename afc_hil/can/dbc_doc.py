"""The frames of every plant's DBC as Markdown tables (docs/rig.md quotes this output; a test
checks that it still does). ``python -m afc_hil.can.dbc_doc`` prints it."""

from __future__ import annotations

import cantools.database

from afc_hil.can.dbc import PLANT_DBCS, dbc_path


def frame_table(plant: str) -> str:
    """One plant's frames: id, name, length, sender, and each signal's bits, range and unit."""
    db = cantools.database.load_file(str(dbc_path(plant)), strict=True)
    lines = [f"#### {plant} (`afc_hil/can/dbc/{dbc_path(plant).name}`)", "",
             "| id | frame | bytes | sender | signal | bits | range | unit |", "|---|---|---|---|---|---|---|---|"]
    for msg in sorted(db.messages, key=lambda m: m.frame_id):
        for i, sig in enumerate(sorted(msg.signals, key=lambda s: s.start)):
            head = (f"0x{msg.frame_id:03X}", msg.name, str(msg.length), ", ".join(msg.senders)) if i == 0 else ("", "", "", "")
            sign = "signed " if sig.is_signed else ""
            lines.append(f"| {' | '.join(head)} | `{sig.name}` | {sig.start}..{sig.start + sig.length - 1} ({sign}{sig.length}) "
                         f"| {sig.minimum:g} … {sig.maximum:g} | {sig.unit or ''} |")
    return "\n".join(lines)


def frame_tables() -> str:
    """Every plant's table, plants in name order."""
    return "\n\n".join(frame_table(p) for p in sorted(PLANT_DBCS))


if __name__ == "__main__":
    print(frame_tables())
