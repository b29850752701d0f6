"""The reproduction report as a document: blocks rendered to Markdown and HTML from the same
content (``report.md`` and ``report.html``)."""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path


class Doc:
    """The report as blocks, rendered to Markdown and HTML from the same content."""

    def __init__(self) -> None:
        self.md: list[str] = []
        self.html: list[str] = []

    def heading(self, text: str, level: int = 2) -> None:
        self.md.append(f"{'#' * level} {text}\n")
        self.html.append(f"<h{level}>{html.escape(text)}</h{level}>")

    def para(self, text: str) -> None:
        self.md.append(text + "\n")
        self.html.append(f"<p>{html.escape(text)}</p>")

    def pre(self, lines: Sequence[str]) -> None:
        self.md.append("```\n" + "\n".join(lines) + "\n```\n")
        self.html.append("<pre>" + html.escape("\n".join(lines)) + "</pre>")

    def table(self, header: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
        cell = lambda s: str(s).replace("|", "\\|").replace("\n", " ")  # noqa: E731
        self.md.append("| " + " | ".join(map(cell, header)) + " |\n|" + "---|" * len(header) + "\n"
                       + "".join("| " + " | ".join(map(cell, r)) + " |\n" for r in rows))
        head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
        self.html.append(f"<table><tr>{head}</tr>{body}</table>")

    def image(self, path: str, caption: str) -> None:
        self.md.append(f"![{caption}]({path})\n\n*{caption}*\n")
        self.html.append(f'<figure><img src="{html.escape(path)}" width="640"><figcaption>'
                         f"{html.escape(caption)}</figcaption></figure>")

    def write(self, out_dir: Path) -> tuple[Path, Path]:
        md, page = out_dir / "report.md", out_dir / "report.html"
        md.write_text("\n".join(self.md))
        style = "body{font-family:sans-serif;max-width:1100px;margin:auto} table{border-collapse:collapse;font-size:12px}" \
                "td,th{border:1px solid #ccc;padding:2px 6px} pre{background:#f6f6f6;padding:6px;font-size:12px}"
        page.write_text(f"<!doctype html><html><head><meta charset='utf-8'><title>afc-hil reproduction</title>"
                        f"<style>{style}</style></head><body>" + "\n".join(self.html) + "</body></html>\n")
        return md, page
