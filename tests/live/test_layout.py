"""docs/foxglove/afc-hil.json: every plotted path names a channel and field a pendulum session has."""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LAYOUT = ROOT / "docs" / "foxglove" / "afc-hil.json"
#: Fields of the hil session of p97_rip_iafc_known (the layout's pendulum) and the paced run's /timing.
PENDULUM = {
    "/plant/state": {"pend_angle"}, "/reference": {"value", "y"}, "/control": {"u", "u_applied"},
    "/rig/actuator": {"u_applied"}, "/timing": {"lateness_us", "command_latency_us"},
}


def plotted() -> list[str]:
    layout = json.loads(LAYOUT.read_text())
    return [p["value"] for panel in layout["configById"].values() for p in panel.get("paths", [])]


def test_every_panel_of_the_tree_is_configured() -> None:
    layout = json.loads(LAYOUT.read_text())

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"])


def test_the_plotted_paths_are_session_fields() -> None:
    from afc_hil.experiment.loading import load_experiment
    from afc_hil.experiment.runner import prepared_run

    exp = load_experiment(ROOT / "experiments" / "p97_rip_iafc_known.toml")
    with prepared_run(exp, "implementation", "nominal", 0.05, None, None) as (loop, _):
        loop.controller.reset()
        diagnostics = set(loop.controller.diagnostics())
    known = {**PENDULUM, "/controller/diagnostics": diagnostics | {"A_u_norm", "theta_norm", "V_known"}}
    for path in plotted():
        topic, _, field = path.rpartition(".")
        assert field in known.get(topic, set()), path
    assert {"/controller/diagnostics.V", "/controller/diagnostics.A_alpha_norm", "/timing.lateness_us"} <= set(plotted())
