"""The look of ``report.html``: its stylesheet and the page around the report's blocks.

Nothing has a fixed width: the page is at most ``PAGE_MAX_WIDTH`` wide and narrower in a
narrower window, ``pre`` blocks wrap their lines, images shrink to their box, and a table
wider than the page scrolls sideways inside its own box (``.table-box``), so the page itself
never scrolls sideways. Verdict cells are coloured by class (``verdict holds``, ``fails``,
``partly``, ``not-measured``); the colours are also told by a symbol in the cell's text
(:data:`afc_hil.reproduction.sections.VERDICT_LOOKS`), for print and colour-blind readers.
"""

from __future__ import annotations

import html

#: The page's largest width (CSS pixels); the window is the limit below it.
PAGE_MAX_WIDTH = "1280px"

CSS = f"""
*{{box-sizing:border-box}}
body{{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;line-height:1.45;color:#1d1d1f;
  margin:0;padding:0 16px;background:#fff;overflow-wrap:break-word}}
main{{max-width:{PAGE_MAX_WIDTH};margin:0 auto;padding:8px 0 48px}}
h1{{font-size:1.7em;margin:0.6em 0 0.2em}}
h2{{font-size:1.35em;margin:1.6em 0 0.4em;padding-top:0.3em;border-top:1px solid #ddd}}
h3{{font-size:1.12em;margin:1.3em 0 0.3em}}
h4{{font-size:1em;margin:1em 0 0.3em}}
p{{margin:0.4em 0 0.6em;max-width:100%}}
a{{color:#0b57d0}}
.meta{{color:#555}}
.legend{{color:#444;font-size:0.92em}}
pre{{background:#f6f7f9;border:1px solid #e3e5e8;border-radius:4px;padding:8px 10px;font-size:12px;
  white-space:pre-wrap;overflow-wrap:anywhere;max-width:100%;margin:0.4em 0}}
.table-box{{max-width:100%;overflow-x:auto;margin:0.4em 0 0.8em}}
table{{border-collapse:collapse;font-size:13px}}
th{{background:#f0f2f5;text-align:left;vertical-align:bottom}}
td,th{{border:1px solid #d5d8dc;padding:3px 7px;vertical-align:top}}
table.claims td:last-child{{min-width:18em}}
td.verdict{{font-weight:600;white-space:nowrap}}
td.holds{{background:#d8f0dc;color:#0f5223}}
td.fails{{background:#f9d9d6;color:#8a1c12}}
td.partly{{background:#fbeccb;color:#6d4a00}}
td.not-measured{{background:#e8e8e8;color:#444}}
h3.claim{{border-left:6px solid #bbb;padding:2px 0 2px 10px;margin-top:1.8em}}
h3.claim.holds{{border-color:#2e9e4a}}
h3.claim.fails{{border-color:#c9372c}}
h3.claim.partly{{border-color:#d99a00}}
nav.toc{{background:#f8f9fb;border:1px solid #e3e5e8;border-radius:4px;padding:4px 14px 8px;margin:0.8em 0}}
nav.toc h2{{border:0;margin:0.3em 0;font-size:1.1em}}
nav.toc ul{{margin:0;padding:0;list-style:none;columns:3 260px;column-gap:24px}}
nav.toc li{{break-inside:avoid;margin:1px 0}}
nav.toc li.toc-2{{font-weight:600;margin-top:4px}}
nav.toc li.toc-3{{padding-left:1em;font-size:0.93em}}
.gallery{{display:flex;flex-wrap:wrap;gap:12px;margin:0.4em 0 0.8em}}
.gallery figure{{flex:1 1 300px;max-width:420px}}
.gallery.maps figure{{flex:1 1 460px;max-width:640px}}
figure{{margin:0.4em 0;max-width:100%}}
figure img{{max-width:100%;height:auto;display:block;border:1px solid #e3e5e8}}
figcaption{{font-size:0.88em;color:#444;margin-top:3px}}
details{{margin:0.4em 0 0.8em;border:1px solid #e3e5e8;border-radius:4px;padding:2px 10px}}
details[open]{{padding-bottom:8px}}
summary{{cursor:pointer;color:#333;font-size:0.95em;padding:3px 0}}
"""


def page(title: str, body: str) -> str:
    """The whole HTML page: the stylesheet in its head, ``body`` (already HTML) in ``<main>``."""
    return (f'<!doctype html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{html.escape(title)}</title><style>{CSS}</style></head>"
            f"<body><main>\n{body}\n</main></body></html>\n")
