"""The reproduction report as a document: blocks rendered to Markdown and HTML from the same
content (``report.md`` and ``report.html``).

Blocks: headings (each with an anchor; levels 2 and 3 make the table of contents, placed where
:meth:`Doc.toc` was called), paragraphs, preformatted lines, tables (cells may be
:class:`Cell`: a coloured verdict, a link), figures, galleries of figures
(:meth:`Doc.gallery`) and folded content (:meth:`Doc.folded`: ``<details>`` in HTML, a labelled
block in Markdown). The HTML page's look is :mod:`afc_hil.reproduction.report_style`: no
fixed width, wrapping ``pre``, wide tables scrolling inside their own box.
"""

from __future__ import annotations

import html
import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from afc_hil.reproduction.report_style import page

#: Heading levels listed in the table of contents.
TOC_LEVELS = (2, 3)


@dataclass(frozen=True)
class Cell:
    """A table cell with more than text.

    Attributes
    ----------
    text : str
        What the cell says (in both renderings).
    css : str
        The HTML cell's class (e.g. ``verdict holds``: its colour; docs/review.md).
    href : str
        A link target (``#anchor`` or a file), in both renderings.
    title : str
        The HTML tooltip (a longer explanation of a short cell).
    """

    text: str
    css: str = ""
    href: str = ""
    title: str = ""

    def as_markdown(self) -> str:
        text = _md_cell(self.text)
        return f"[{text}]({self.href})" if self.href else text

    def as_html(self) -> str:
        body = html.escape(self.text)
        if self.href:
            body = f'<a href="{html.escape(self.href)}">{body}</a>'
        css = f' class="{html.escape(self.css)}"' if self.css else ""
        title = f' title="{html.escape(self.title)}"' if self.title else ""
        return f"<td{css}{title}>{body}</td>"


def _md_cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def slug(text: str) -> str:
    """An anchor from a heading's text: lower case, runs of other characters as one ``-``."""
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "section"


@dataclass(frozen=True)
class TocEntry:
    """A heading listed in the table of contents: its level, its text, its anchor."""

    level: int
    text: str
    anchor: str


class Doc:
    """The report as blocks, rendered to Markdown and HTML from the same content."""

    def __init__(self) -> None:
        self.md: list[str] = []
        self.html: list[str] = []
        self.entries: list[TocEntry] = []
        self._anchors: set[str] = set()
        self._toc_at: int | None = None

    # -------------------------------------------------------------------- text

    def anchor(self, wanted: str) -> str:
        """A unique anchor made from ``wanted`` (``-2``, ``-3``, ... appended when taken)."""
        base = slug(wanted)
        name, i = base, 1
        while name in self._anchors:
            i += 1
            name = f"{base}-{i}"
        self._anchors.add(name)
        return name

    def heading(self, text: str, level: int = 2, anchor: str | None = None, css: str = "") -> str:
        """A heading with its anchor (from ``anchor`` or the text) and, in HTML, the class ``css``;
        returns the anchor."""
        name = self.anchor(anchor or text)
        cls = f' class="{html.escape(css)}"' if css else ""
        self.md.append(f'<a id="{name}"></a>\n\n{"#" * level} {text}\n')
        self.html.append(f'<h{level} id="{name}"{cls}>{html.escape(text)}</h{level}>')
        if level in TOC_LEVELS:
            self.entries.append(TocEntry(level, text, name))
        return name

    def para(self, text: str, css: str = "") -> None:
        self.md.append(text + "\n")
        cls = f' class="{html.escape(css)}"' if css else ""
        self.html.append(f"<p{cls}>{html.escape(text)}</p>")

    def pre(self, lines: Sequence[str]) -> None:
        self.md.append("```\n" + "\n".join(lines) + "\n```\n")
        self.html.append("<pre>" + html.escape("\n".join(lines)) + "</pre>")

    def table(self, header: Sequence[str], rows: Sequence[Sequence[str | Cell]], css: str = "") -> None:
        """A table; in HTML inside a box that scrolls sideways when the table is wider than the page."""
        md_of = lambda c: c.as_markdown() if isinstance(c, Cell) else _md_cell(c)  # noqa: E731
        html_of = lambda c: c.as_html() if isinstance(c, Cell) else f"<td>{html.escape(str(c))}</td>"  # noqa: E731
        self.md.append("| " + " | ".join(map(_md_cell, header)) + " |\n|" + "---|" * len(header) + "\n"
                       + "".join("| " + " | ".join(map(md_of, r)) + " |\n" for r in rows))
        head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
        body = "".join("<tr>" + "".join(map(html_of, r)) + "</tr>" for r in rows)
        cls = f' class="{html.escape(css)}"' if css else ""
        self.html.append(f'<div class="table-box"><table{cls}><thead><tr>{head}</tr></thead>'
                         f"<tbody>{body}</tbody></table></div>")

    def image(self, path: str, caption: str, alt: str = "") -> None:
        """A figure (a file relative to the report) with its caption and its image's short text
        ``alt`` (default: the caption); in HTML it links to the file."""
        alt = alt or caption
        self.md.append(f"![{alt}]({path})\n\n*{caption}*\n")
        src = html.escape(path)
        self.html.append(f'<figure><a href="{src}"><img src="{src}" alt="{html.escape(alt)}" loading="lazy"></a>'
                         f"<figcaption>{html.escape(caption)}</figcaption></figure>")

    # -------------------------------------------------------------------- structure

    @contextmanager
    def gallery(self, css: str = "") -> Iterator[None]:
        """Figures side by side (in HTML; one after the other in Markdown); ``css``: more classes
        (``maps``: wider figures)."""
        self.html.append(f'<div class="{html.escape(("gallery " + css).strip())}">')
        try:
            yield
        finally:
            self.html.append("</div>")

    @contextmanager
    def folded(self, summary: str) -> Iterator[None]:
        """Content folded under ``summary``: ``<details>`` in HTML, a bold label in Markdown."""
        self.md.append(f"**{summary}**\n")
        self.html.append(f"<details><summary>{html.escape(summary)}</summary>")
        try:
            yield
        finally:
            self.html.append("</details>")

    def toc(self) -> None:
        """Place the table of contents here (filled with every heading when the report is written)."""
        self._toc_at = len(self.md), len(self.html)

    def _toc_blocks(self) -> tuple[str, str]:
        top = min((e.level for e in self.entries), default=2)
        md = "".join(f"{'  ' * (e.level - top)}- [{e.text}](#{e.anchor})\n" for e in self.entries)
        items = "".join(f'<li class="toc-{e.level}"><a href="#{e.anchor}">{html.escape(e.text)}</a></li>'
                        for e in self.entries)
        return f"**Contents**\n\n{md}", f'<nav class="toc"><h2>Contents</h2><ul>{items}</ul></nav>'

    def rendered(self) -> tuple[str, str]:
        """``(markdown, html page)``: the blocks with the table of contents where it was placed."""
        md, body = list(self.md), list(self.html)
        if self._toc_at is not None:
            md_toc, html_toc = self._toc_blocks()
            md.insert(self._toc_at[0], md_toc)
            body.insert(self._toc_at[1], html_toc)
        return "\n".join(md), page("afc-hil reproduction", "\n".join(body))

    def write(self, out_dir: Path) -> tuple[Path, Path]:
        md_path, page_path = out_dir / "report.md", out_dir / "report.html"
        md, html_page = self.rendered()
        md_path.write_text(md)
        page_path.write_text(html_page)
        return md_path, page_path
