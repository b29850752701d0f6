"""Each case found trying the bench as a new user would (issue 11): ``afc-hil run`` refuses it
with exit 2 and one line naming the key, and creates nothing."""

from __future__ import annotations

import math

import pytest
from hardening_files import EXPERIMENTS, experiment, one_line_error

from afc_hil.cli import main


def run(path, out, *extra: str) -> int:
    return main(["run", str(path), "--out", str(out), *extra])


def refused(tmp_path, capsys, path, *words: str, extra: tuple[str, ...] = ()) -> str:
    """Run ``path``: exit 2, one line holding every one of ``words``, no output folder."""
    out = tmp_path / "out"
    assert run(path, out, *extra) == 2
    err = one_line_error(capsys)
    for word in words:
        assert word in err, err
    assert not out.exists()
    return err


# --- files that cannot be read -------------------------------------------------------------------
@pytest.mark.parametrize("content", [b"\xff\xfe\x00name = 1\n", 'name = "caf\xe9"\n'.encode("latin-1"),
                                     "duration_s = 1.0\n".encode("utf-16")])
def test_a_binary_file_is_not_utf8_text(tmp_path, capsys, content):
    path = tmp_path / "binary.toml"
    path.write_bytes(content)
    refused(tmp_path, capsys, path, "binary.toml", "not UTF-8 text")


@pytest.mark.parametrize("depth", [990, 100_000])
def test_deep_nesting_is_refused_before_anything_recurses(tmp_path, capsys, depth):
    path = experiment(tmp_path, "p97_rip_lqr.toml", {("reference", "value"): "__DEEP__"})
    path.write_bytes(path.read_bytes().replace(b'"__DEEP__"', b"[" * depth + b"1" + b"]" * depth))
    refused(tmp_path, capsys, path, "experiment.toml", "nest")


def test_nesting_the_reader_follows_but_the_bench_does_not_names_the_key(tmp_path, capsys):
    path = experiment(tmp_path, "p97_rip_lqr.toml", {("reference", "value"): "__DEEP__"})
    path.write_bytes(path.read_bytes().replace(b'"__DEEP__"', b"[" * 40 + b"1" + b"]" * 40))
    refused(tmp_path, capsys, path, "reference.value", "nests more than 16")


# --- controller parameters -----------------------------------------------------------------------
@pytest.mark.parametrize("value", [-1.0, math.nan])
def test_a_negative_or_nan_cartpole_gain_names_it(tmp_path, capsys, value):
    path = experiment(tmp_path, "h13_cartpole_dfls.toml", {("controller", "params", "rho"): value})
    refused(tmp_path, capsys, path, "[controller.params]", "rho")


def test_a_float_parameter_used_as_a_count_names_it(tmp_path, capsys):
    path = experiment(tmp_path, "p97_ballbeam_fuzzy.toml", {("controller", "params", "derivative_window"): 1.797e308})
    refused(tmp_path, capsys, path, "[controller.params]", "derivative_window")


# --- durations -----------------------------------------------------------------------------------
@pytest.mark.parametrize("value", [1e308, 1e300, 2**63, 2**64])
def test_a_duration_longer_than_a_run_holds_is_refused_saying_so(tmp_path, capsys, value):
    path = experiment(tmp_path, "p97_rip_lqr.toml", {}, duration_s=value)
    refused(tmp_path, capsys, path, "'duration_s'", "holds at most 1e+07 ticks")


def test_duration_option_is_bounded_the_same_way(tmp_path, capsys):
    refused(tmp_path, capsys, EXPERIMENTS / "p97_rip_lqr.toml", "--duration", "holds at most",
            extra=("--duration", "1e300"))


def test_a_duration_within_the_bound_runs(tmp_path):
    path = experiment(tmp_path, "p97_tank_fl.toml", {}, duration_s=1.0)
    assert run(path, tmp_path / "out") == 0
    assert (tmp_path / "out" / "metrics.json").exists()


# --- instruments ---------------------------------------------------------------------------------
def test_a_table_where_an_instrument_kind_goes_names_kind(tmp_path, capsys):
    chain = [{"kind": {"a": 1}}]
    path = experiment(tmp_path, "p97_rip_lqr.toml", {("conditions", "implementation", "sensors", "pend_angle"): chain})
    refused(tmp_path, capsys, path, "[conditions.implementation.sensors.pend_angle]", "'kind' must be a string")


@pytest.mark.parametrize(("base", "sensor", "instrument", "field", "value"), [
    ("p97_ballbeam_fuzzy.toml", "ball_diode", {"kind": "photodiode_array"}, "spike_rate_hz", math.inf),
    ("p97_rip_lqr.toml", "pend_angle", {"kind": "sample_hold"}, "period_s", 1e300),
    ("p97_tank_fl.toml", "volume", {"kind": "adc", "lo": 0.0, "hi": 10.0}, "noise_sigma", 2**63 - 1),
    ("p97_rip_lqr.toml", "pend_angle", {"kind": "gaussian_noise"}, "sigma", 1e300),
    ("p97_rip_lqr.toml", "pend_angle", {"kind": "delay"}, "samples", 2**62),
])
def test_instrument_values_beyond_any_lab_are_refused(tmp_path, capsys, base, sensor, instrument, field, value):
    chain = [{**instrument, field: value}]
    path = experiment(tmp_path, base, {("conditions", "implementation", "sensors", sensor): chain})
    refused(tmp_path, capsys, path, f"sensors.{sensor}]", field)


# --- name ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["../../x", "a/b", "..", "a\\b", "a\x00b", " x", "x\n"])
def test_name_is_a_name_not_a_path(tmp_path, capsys, monkeypatch, name):
    work = tmp_path / "w1" / "w2"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    path = experiment(work, "p97_rip_lqr.toml", {("name",): name}, drop=("logging",))
    assert main(["run", str(path)]) == 2
    err = one_line_error(capsys)
    assert "'name'" in err, err
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["experiment.toml", "w1", "w2"]


def test_an_absolute_name_writes_nothing_there(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    target = tmp_path / "elsewhere" / "x"
    path = experiment(tmp_path, "p97_rip_lqr.toml", {("name",): str(target)}, drop=("logging",))
    assert main(["run", str(path)]) == 2
    assert "'name'" in one_line_error(capsys)
    assert not (tmp_path / "elsewhere").exists() and not (tmp_path / "runs").exists()


def test_a_nul_anywhere_names_where(tmp_path, capsys):
    path = experiment(tmp_path, "p97_rip_lqr.toml", {("controller", "python_path"): "a\x00b"})
    refused(tmp_path, capsys, path, "controller.python_path", "NUL")


# --- values that passed and should not ---------------------------------------------------------------
@pytest.mark.parametrize("value", [1.797e308, -1e300, 2**63])
def test_a_reference_beyond_any_plant_output_is_refused(tmp_path, capsys, value):
    path = experiment(tmp_path, "p97_rip_lqr.toml", {("reference", "value"): value})
    refused(tmp_path, capsys, path, "[reference]", "'value'", "beyond the bound of 1e+09")


@pytest.mark.parametrize("where", [("reference", "kind"), ("reference", "segments", 0, "kind")])
def test_a_table_where_a_reference_kind_goes_names_kind(tmp_path, capsys, where):
    path = experiment(tmp_path, "p97_tank_iafc.toml", {where: {}})
    refused(tmp_path, capsys, path, "[reference]", "kind", "must be a string")


@pytest.mark.parametrize("value", [2**63, -(2**63)])
def test_an_initial_value_beyond_the_state_bound_is_refused(tmp_path, capsys, value):
    path = experiment(tmp_path, "p97_rip_lqr.toml", {("plant", "initial", "base_rate"): value})
    refused(tmp_path, capsys, path, "[plant.initial]", "base_rate", "beyond the bound")


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
def test_a_disturbance_at_a_non_finite_time_is_refused(tmp_path, capsys, value):
    path = experiment(tmp_path, "p97_rip_lqr.toml", {("disturbances", "bolts", "at_s"): value})
    refused(tmp_path, capsys, path, "[disturbances.bolts]", "'at_s' must be a", "number", extra=("--disturbance", "bolts"))


def test_a_disturbance_later_than_any_run_holds_is_refused(tmp_path, capsys):
    """1e308 s is finite, but in ticks it is not (found by the 1000-file run: an OverflowError)."""
    path = experiment(tmp_path, "p97_tank_fl.toml", {("disturbances", "pump", "at_s"): 1e308})
    refused(tmp_path, capsys, path, "[disturbances.pump]", "'at_s' must be <=", extra=("--disturbance", "pump"))


@pytest.mark.parametrize("key", [("plant", "fmu"), ("controller", "python_path"), ("logging", "out_dir")])
def test_a_path_with_a_newline_is_refused_in_one_line(tmp_path, capsys, key):
    """A path holding a newline made the message naming it two lines (the 1000-file run)."""
    path = experiment(tmp_path, "p97_tank_fl.toml", {key: "x\n"})
    refused(tmp_path, capsys, path, f"'{key[1]}'", "is a path and holds a control character")


@pytest.mark.parametrize("backend", ["python", "fmu2"])
def test_a_substep_too_small_for_a_tick_is_refused_on_both_back_ends(tmp_path, capsys, backend):
    path = experiment(tmp_path, "p97_rip_lqr.toml", {("plant", "params", "substep"): 1e-12, ("plant", "backend"): backend})
    refused(tmp_path, capsys, path, "[plant.params]", "'substep'", "substeps per", extra=("--conditions", "ideal"))


@pytest.mark.parametrize("seed", [2**31, -(2**31) - 1, 2**40])
def test_a_plant_seed_beyond_int32_is_refused(tmp_path, capsys, seed):
    path = experiment(tmp_path, "p97_rip_lqr.toml", {("plant", "params", "seed"): seed})
    refused(tmp_path, capsys, path, "[plant.params]", "'seed'", "Int32")


def test_a_plant_seed_at_the_int32_ends_runs(tmp_path):
    path = experiment(tmp_path, "p97_rip_lqr.toml", {("plant", "params", "seed"): 2**31 - 1})
    assert run(path, tmp_path / "out", "--disturbance", "bolts") == 0
