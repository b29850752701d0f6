"""experiments/paper_figures/figures.toml: the paper panel of each run the claims read."""

from __future__ import annotations

import pytest

from afc_hil.reproduction.claims import CLAIMS, parse_run, runs_needed
from afc_hil.reproduction.claims_view import panels_text
from afc_hil.reproduction.paper_panels import PAPER_PANELS, load_paper_panels
from afc_hil.reproduction.report import EXPERIMENTS_DIR


def _experiment_panels() -> dict:
    """The experiment files' own ``[[panels]]``: (controller, conditions, disturbance) -> figure."""
    from afc_hil.experiment.loading import load_experiment

    panels = {}
    for path in sorted(EXPERIMENTS_DIR.glob("*.toml")):
        exp = load_experiment(path, check_controller=False)
        prefix = exp.paper_figure.split(" ")[0]  # "[P97]"
        for p in exp.panels:
            panels[(exp.controller_id, p.conditions, p.disturbance)] = f"{prefix} {p.figure}"
    return panels


def test_every_run_the_claims_read_has_its_panel_or_says_there_is_none():
    missing = sorted(str(r) for r in runs_needed(CLAIMS) if r not in PAPER_PANELS)
    assert missing == []
    assert all(p.figure or p.shows.startswith("no figure") for p in PAPER_PANELS.values()
               if not p.run.variant)


def test_the_panels_agree_with_the_experiment_files():
    own = _experiment_panels()
    for run, panel in PAPER_PANELS.items():
        key = (run.controller, run.conditions, run.disturbance)
        if panel.figure and not run.variant:
            assert own.get(key) == panel.figure, (str(run), own.get(key), panel.figure)
        if not panel.figure:
            assert key not in own, f"{run}: the experiment file names a panel, the figures file none"


def test_a_claims_panels_are_listed_once_by_paper_in_figure_order():
    p97_7 = next(c for c in CLAIMS if c.id == "P97-7")
    text = panels_text(p97_7)
    assert text.startswith("[P97] Fig. 2(b), 2(d), 3(b)") and text.endswith("8(d)")
    assert text.count("[P97]") == 1 and len(text.split(", ")) == len(set(text.split(", ")))


@pytest.mark.parametrize("body, problem", [
    ('[[panels]]\nrun = "rip_lqr"\nfigure = "x"\n', "needs exactly the keys"),
    ('[[panels]]\nrun = "a/b/c/d/e"\nfigure = ""\nshows = "s"\n', "a run is controller"),
    ('[[panels]]\nrun = "rip_lqr"\nfigure = ""\nshows = "s"\n' * 2, "given twice"),
])
def test_a_malformed_figures_file_is_one_line_naming_the_entry(tmp_path, body, problem):
    path = tmp_path / "figures.toml"
    path.write_text(body)
    with pytest.raises(ValueError) as err:
        load_paper_panels(path)
    message = str(err.value)
    assert "\n" not in message and str(path) in message and "panels[" in message and problem in message
    assert parse_run("rip_lqr") in load_paper_panels(EXPERIMENTS_DIR / "paper_figures" / "figures.toml")
