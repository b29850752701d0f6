"""Which panel of the papers' figures each run stands for: ``experiments/paper_figures/figures.toml``.

The papers' own figures are lost; their captions survive in the seed texts. Each entry names
a run (``controller/conditions/disturbance[/variant]``, as the claims files do), the panel
(``[P97] Fig. 6(c)``; empty when the paper shows no figure of that run) and what the panel
showed (from its caption). The report labels the bench's figure of each run a claim reads
with it (:func:`afc_hil.reproduction.sections.claim_figures`).
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

from afc_hil.reproduction.claims import Run, parse_run

#: The project's file of paper panels.
PAPER_FIGURES_FILE = Path(__file__).resolve().parents[2] / "experiments" / "paper_figures" / "figures.toml"

_KEYS = ("run", "figure", "shows")


@dataclass(frozen=True)
class PaperPanel:
    """A panel of a paper's figure that a run stands for.

    Attributes
    ----------
    run : Run
    figure : str
        ``[P97] Fig. 6(c)``; "" when the paper shows no figure of the run.
    shows : str
        What the panel showed (its caption's words), or where the paper speaks of the run.
    """

    run: Run
    figure: str
    shows: str

    @property
    def label(self) -> str:
        """``[P97] Fig. 6(c): <what it showed>``, or what the paper says instead of a figure."""
        return f"{self.figure}: {self.shows}" if self.figure else self.shows


def load_paper_panels(path: Path | str = PAPER_FIGURES_FILE) -> Mapping[Run, PaperPanel]:
    """The panels of a figures file by run; a malformed entry is a one-line error naming it."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"{path}: cannot be read as a figures file ({exc})") from None
    panels: dict[Run, PaperPanel] = {}
    for i, entry in enumerate(data.get("panels", ())):
        where = f"{path}: panels[{i}]"
        if not isinstance(entry, dict) or sorted(entry) != sorted(_KEYS):
            raise ValueError(f"{where}: needs exactly the keys {', '.join(_KEYS)}, got {entry!r}")
        if not all(isinstance(entry[k], str) for k in _KEYS):
            raise ValueError(f"{where}: run, figure and shows are strings")
        try:
            run = parse_run(entry["run"])
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
        if run in panels:
            raise ValueError(f"{where}: run {run} given twice")
        panels[run] = PaperPanel(run, entry["figure"], entry["shows"])
    return MappingProxyType(panels)


#: The project's panels, by run.
PAPER_PANELS: Mapping[Run, PaperPanel] = load_paper_panels()
