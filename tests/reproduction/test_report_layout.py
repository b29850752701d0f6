"""report.html as a reader meets it, checked without a browser: the table of contents' anchors
resolve, every claim has a coloured verdict cell, the rule traces are folded, every figure
exists, and nothing in the page or its stylesheet is wider than 1400 px."""

from __future__ import annotations

import json
import re
import shutil
from html.parser import HTMLParser

import pytest

from afc_hil.reproduction.claims import claims_for, evaluate_all
from afc_hil.reproduction.claims_view import VERDICT_LOOKS, claim_anchor, verdict_kind
from afc_hil.reproduction.report import EXPERIMENTS_DIR, reproduce

#: A claims folder of two claims: one on the tank's FL runs (measured), one on a run never made.
CLAIMS = """
[[claims]]
id = "T-1"
paper = "P97"
text = "FL tracks worse on the nominal tank than with the degraded pump."
rule = { rule = "degrades", a = "tank_fl", b = "tank_fl/implementation/pump" }

[[claims]]
id = "T-2"
paper = "P97"
text = "A claim on a run this folder does not make."
rule = { rule = "balanced", run = "rip_lqr" }
"""

VERDICT_CLASSES = {look.css for look in VERDICT_LOOKS.values()}
VOID = {"meta", "img", "br", "hr", "link", "input"}


class Element:
    def __init__(self, tag: str, attrs: dict[str, str], parent: "Element | None") -> None:
        self.tag, self.attrs, self.parent = tag, attrs, parent
        self.children: list[Element] = []
        self.text = ""

    def ancestors(self):
        node = self.parent
        while node is not None:
            yield node
            node = node.parent

    def all_text(self) -> str:
        return self.text + "".join(c.all_text() for c in self.children)

    def walk(self):
        yield self
        for c in self.children:
            yield from c.walk()


class Tree(HTMLParser):
    """The page as a tree of elements (every non-void tag must be closed: a check of its own)."""

    def __init__(self, page: str) -> None:
        super().__init__(convert_charrefs=True)
        self.root = Element("#root", {}, None)
        self.open = self.root
        self.feed(page)
        self.close()

    def handle_starttag(self, tag, attrs):
        element = Element(tag, dict((k, v or "") for k, v in attrs), self.open)
        self.open.children.append(element)
        if tag not in VOID:
            self.open = element

    def handle_endtag(self, tag):
        assert self.open.tag == tag, f"</{tag}> closes <{self.open.tag}>"
        self.open = self.open.parent

    def handle_data(self, data):
        self.open.text += data

    def find(self, tag: str) -> list[Element]:
        return [e for e in self.root.walk() if e.tag == tag]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """A reduced reproduce: the tank's FL file, two claims of its own, no sweep files."""
    base = tmp_path_factory.mktemp("layout")
    experiments = base / "experiments"
    (experiments / "sweeps").mkdir(parents=True)  # a folder of no sweep files: no maps
    (experiments / "claims").mkdir()
    (experiments / "claims" / "tank.toml").write_text(CLAIMS)
    shutil.copy(EXPERIMENTS_DIR / "p97_tank_fl.toml", experiments)
    out = base / "out"
    md, page = reproduce(out, experiments_dir=experiments, workers=2)
    return out, md.read_text(), page.read_text(), Tree(page.read_text()), claims_for(experiments)


def test_every_anchor_link_resolves(report):
    _, md, _, tree, _ = report
    ids = {e.attrs["id"] for e in tree.root.walk() if "id" in e.attrs}
    links = [e.attrs["href"][1:] for e in tree.find("a") if e.attrs.get("href", "").startswith("#")]
    toc = [a.attrs["href"][1:] for nav in tree.find("nav") for a in nav.walk() if a.tag == "a"]
    assert toc and set(toc) <= ids and set(links) <= ids
    assert len(ids) == len([e for e in tree.root.walk() if "id" in e.attrs])  # no anchor given twice
    md_ids = set(re.findall(r'<a id="([^"]+)"></a>', md))
    assert set(re.findall(r"\]\(#([^)]+)\)", md)) <= md_ids


def test_every_claim_has_a_coloured_verdict_cell_linking_to_its_section(report):
    _, md, _, tree, claims = report
    rows = [tr for table in tree.find("table") if "claims" in table.attrs.get("class", "") for tr in table.walk()
            if tr.tag == "tr" and any(c.tag == "td" for c in tr.children)]
    assert [r.children[0].all_text() for r in rows] == [c.id for c in claims]
    for row, claim in zip(rows, claims):
        cell = row.children[2]
        classes = cell.attrs.get("class", "").split()
        assert "verdict" in classes and set(classes) & VERDICT_CLASSES, cell.attrs
        assert row.children[0].children[0].attrs["href"] == f"#{claim_anchor(claim.id)}"
    assert f"({'#' + claim_anchor('T-1')})" in md


def test_the_verdicts_colours_are_the_verdicts_computed_from_the_runs(report):
    out, _, _, tree, claims = report
    runs = json.loads((out / "metrics.json").read_text())
    assert {r["run"] for r in runs} >= {"tank_fl/implementation/nominal", "tank_fl/implementation/pump"}
    cells = {tr.children[0].all_text(): tr.children[2] for table in tree.find("table")
             if "claims" in table.attrs.get("class", "") for tr in table.walk()
             if tr.tag == "tr" and tr.children and tr.children[0].tag == "td"}
    assert "not-measured" in cells["T-2"].attrs["class"]  # rip_lqr was not made here
    t1 = cells["T-1"].attrs["class"].split()
    assert t1[1] in {"holds", "fails"} and cells["T-1"].all_text().split()[1] == t1[1]


def test_rule_traces_are_folded_under_their_claim(report):
    _, md, _, tree, _ = report
    traces = [p for p in tree.find("pre") if re.match(r"\[(ok|NO)\] ", p.all_text())]
    assert traces, "the measured claim's rule trace is in the page"
    assert all(any(a.tag == "details" for a in p.ancestors()) for p in traces)
    for details in tree.find("details"):
        assert details.children and details.children[0].tag == "summary"
    assert "**Rule trace of T-1" in md  # the Markdown labels the trace it cannot fold


def test_every_image_exists_and_each_claim_shows_its_runs_figures(report):
    out, md, _, tree, _ = report
    images = tree.find("img")
    assert images and all((out / img.attrs["src"]).is_file() for img in images)
    assert all((out / src).is_file() for src in re.findall(r"!\[[^]]*\]\(([^)]+)\)", md))
    t1 = next(e for e in tree.root.walk() if e.attrs.get("id") == claim_anchor("T-1"))
    siblings = t1.parent.children[t1.parent.children.index(t1) + 1:]
    claim_part = siblings[:next((i for i, e in enumerate(siblings) if e.tag in ("h2", "h3")), len(siblings))]
    captions = [f.all_text() for e in claim_part for f in e.walk() if f.tag == "figcaption"]
    assert any(c.startswith("[P97] Fig. 10(d):") and "tank_fl/implementation/nominal" in c for c in captions)
    assert any(c.startswith("[P97] Fig. 10(b):") and "tank_fl/implementation/pump" in c for c in captions)


def test_nothing_is_fixed_wider_than_1400_px(report):
    _, _, page, tree, _ = report
    widths = [int(w) for w in re.findall(r"(?:width|min-width)\s*[:=]\s*[\"']?(\d+)(?:px)?", page)]
    assert all(w <= 1400 for w in widths), widths
    css = "".join(s.all_text() for s in tree.find("style"))
    assert "white-space:pre-wrap" in css.replace(" ", "")  # long rule lines wrap
    assert re.search(r"\.table-box\{[^}]*overflow-x:auto", css.replace(" ", ""))  # wide tables scroll in their box
    boxed = [t for t in tree.find("table")]
    assert boxed and all(t.parent.attrs.get("class") == "table-box" for t in boxed)
    assert all("width" not in img.attrs for img in tree.find("img"))


def test_a_partly_verdict_is_a_failed_claim_held_under_some_seeds(tmp_path):
    from afc_hil.reproduction.claims import load_claims, parse_run

    (tmp_path / "c.toml").write_text('[[claims]]\nid = "X"\npaper = "P97"\ntext = "small error"\n'
                                     'rule = { metric = "rmse", op = "<", value = 1.0, run = "tank_fl" }\n')
    claim = load_claims(tmp_path)[0]
    run = parse_run("tank_fl")
    some = evaluate_all({run: ({"rmse": 0.5}, {"rmse": 2.0}, {"rmse": 0.5})}, [claim])[0]
    assert (some.verdict, some.seed_count, verdict_kind(some)) == ("fails", "2/3", "partly")
    none = evaluate_all({run: ({"rmse": 2.0}, {"rmse": 3.0})}, [claim])[0]
    assert (none.verdict, verdict_kind(none)) == ("fails", "fails")
    every = evaluate_all({run: ({"rmse": 0.5}, {"rmse": 0.1})}, [claim])[0]
    assert verdict_kind(every) == "holds"
    assert verdict_kind(evaluate_all({}, [claim])[0]) == "not measured"
