"""Sweep files validate like experiment files: one line naming the key, exit code 2; the
parameter paths reach the run."""

from __future__ import annotations

import json

import pytest

from afc_hil.cli import main
from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import prepared_run
from afc_hil.sweeps.axes import grid_values, latin_hypercube, Axis
from afc_hil.sweeps.paths import ParameterPath, PathError, parse_path
from afc_hil.sweeps.points import plan_points
from afc_hil.sweeps.spec import SweepError, load_sweep

from tests.sweeps.helpers import EXPERIMENTS, write_sweep

AXIS = '[[axes]]\npath = "{path}"\nvalues = [{values}]\n'


@pytest.mark.parametrize("body, named", [
    ('seedz = 3\n', "'seedz'"),
    (AXIS.format(path="plant.params.tip_mas", values="0.1"), "'tip_mas'"),
    (AXIS.format(path="plant.parms.tip_mass", values="0.1"), "'parms'"),
    (AXIS.format(path="conditions.implementation.sensors.pend_angle.0.counts_per_rv", values="1024"), "'counts_per_rv'"),
    (AXIS.format(path="conditions.implementation.sensors.pend_angel.0.counts_per_rev", values="1024"), "'pend_angel'"),
    (AXIS.format(path="conditions.implementation.actuator.7.lo", values="1"), "#7"),
    (AXIS.format(path="controller.params.w_alpah", values="1.0"), "'w_alpah'"),
    (AXIS.format(path="disturbances.watr.params.tip_mass", values="0.1"), "'watr'"),
    (AXIS.format(path="conditions.implementation.period_s", values="-0.01"), "period_s"),
    ('[[axes]]\npath = "plant.params.tip_mass"\nvalus = [0.1]\n', "'valus'"),
    ('[[axes]]\npath = "plant.params.tip_mass"\n', "exactly one of"),
    ('[rules]\nok = "balanced =="\n', "'ok'"),
    ('success = "nope"\n[rules]\nok = "balanced == 1"\n', "'nope'"),
    ('seeds = 0\n', "'seeds'"),
    ('disturbance = "pump"\n', "'pump'"),
])
def test_a_malformed_sweep_file_is_one_line_and_exit_2(tmp_path, capsys, body, named):
    path = write_sweep(tmp_path, body, experiments=("p97_rip_iafc",))
    with pytest.raises(SweepError) as info:
        load_sweep(path)
    assert named in str(info.value) and str(path) in str(info.value)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and named in err
    assert not (tmp_path / "out").exists()


def test_the_paths_reach_the_run(tmp_path):
    exp = load_experiment(EXPERIMENTS / "p97_rip_iafc.toml")
    settings = [("plant.params.tip_mass", 0.07), ("conditions.implementation.period_s", 0.02),
                ("conditions.implementation.sensors.pend_angle.0.counts_per_rev", 1024),
                ("conditions.implementation.actuator.1.hi", 4.0),
                ("controller.params.w_alpha", 3.0), ("disturbances.water.params.tip_mass", 0.15)]
    for text, value in settings:
        exp = parse_path(text, exp, value).apply(exp, value)
    with prepared_run(exp, "implementation", "water") as (loop, meta):
        assert json.loads(meta["plant_params"])["tip_mass"] == 0.07
        assert loop.period_s == 0.02 and meta["u_max"] == "4.0"
        assert loop.scenario.events[0].params["tip_mass"] == 0.15
        assert [s.chain.instruments[0].counts_per_rev for s in loop.sensors if s.name == "pend_angle"] == [1024]
    assert exp.controller.values("implementation")["w_alpha"] == 3.0


def test_a_path_with_a_wrong_value_type_is_refused():
    exp = load_experiment(EXPERIMENTS / "p97_rip_lqr.toml")
    with pytest.raises(PathError, match="must be a number"):
        parse_path("plant.params.tip_mass", exp, "heavy")
    assert ParameterPath("a.b.0.c", ("a", "b", "0", "c")).name == "c"


def test_grid_latin_hypercube_and_points(tmp_path):
    assert grid_values(0.0, 0.2, 21)[3] == 0.03 and len(grid_values(0.0, 0.2, 21)) == 21
    axes = (Axis(ParameterPath("x", ("x",)), "x", low=0.0, high=1.0), Axis(ParameterPath("y", ("y",)), "y", low=10.0, high=20.0))
    sample = latin_hypercube(axes, 8, seed=3)
    assert sample == latin_hypercube(axes, 8, seed=3)
    for k, (lo, hi) in enumerate(((0.0, 1.0), (10.0, 20.0))):  # one sample in each eighth of each axis
        assert sorted(int((s[k] - lo) / (hi - lo) * 8) for s in sample) == list(range(8))
    path = write_sweep(tmp_path, 'seeds = 3\n' + AXIS.format(path="plant.params.tip_mass", values="0.1, 0.12")
                       + AXIS.format(path="conditions.implementation.period_s", values="0.01, 0.02"),
                       experiments=("p97_rip_lqr", "p97_rip_iafc"))
    points = plan_points(load_sweep(path))
    assert len(points) == 2 * 2 * 2 * 3 and len({p.key for p in points}) == len(points)
    assert [p.index for p in points] == list(range(len(points)))
    assert points[0].seed == 1 and len({p.seed for p in points[:3]}) == 3
    assert [dict(p.columns) for p in points[:12:3]] == [{"tip_mass": m, "period_s": t} for m in (0.1, 0.12) for t in (0.01, 0.02)]
