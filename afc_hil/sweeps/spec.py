"""Sweep files (TOML): load and validate them like an experiment file.

``load_sweep(path)`` returns a frozen :class:`Sweep` or raises :class:`SweepError` with one
line naming the file, the table and the key::

    SweepError: sweeps/x.toml: [[axes]] #1 unknown key 'valus' (did you mean 'values'?)

Every key is described in docs/sweeps.md. Experiment paths are relative to the sweep file.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from afc_hil.experiment.loading import Experiment, ExperimentError, load_experiment, make_controller
from afc_hil.experiment.schema import SchemaError, check_keys, get_int, get_number, get_str, get_table
from afc_hil.sweeps.axes import Axis, grid_values
from afc_hil.sweeps.paths import PathError, apply_all, parse_path
from afc_hil.sweeps.rules import Rule, RuleError, parse_rule

_TOP = ("name", "description", "experiments", "conditions", "disturbance", "duration_s", "seeds",
        "axes", "sample", "rules", "success", "figures")
_AXIS = ("path", "name", "unit", "values", "grid", "random", "integer")
_KINDS = ("values", "grid", "random")


class SweepError(ValueError):
    """A sweep file is missing or wrong; ``str()`` is one line naming file, key and problem."""


@dataclass(frozen=True)
class Figures:
    """``[figures]``: the metrics drawn as heatmaps or lines, and the two axes of the maps."""

    metrics: tuple[str, ...] = ()
    axes: tuple[str, ...] = ()


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file. Use :func:`load_sweep` to make one.

    Attributes
    ----------
    path : Path
    name, description : str
    experiments : tuple of Path
        The experiment files (one per controller, typically).
    conditions, disturbance : str
    duration_s : float or None
        Overrides every experiment's ``duration_s`` (None: the files').
    seeds : int or tuple of int
        Seeds per point: a count (the experiment's seed and ones derived from it) or the seeds.
    axes : tuple of Axis
    sample_points, sample_seed : int
        The Latin hypercube of the random axes.
    rules : tuple of Rule
    success : str
        The rule the success maps show (the first rule when the file names none).
    figures : Figures
    """

    path: Path
    name: str
    description: str
    experiments: tuple[Path, ...]
    conditions: str
    disturbance: str
    duration_s: float | None
    seeds: int | tuple[int, ...]
    axes: tuple[Axis, ...]
    sample_points: int
    sample_seed: int
    rules: tuple[Rule, ...]
    success: str
    figures: Figures


def load_sweep(path: str | Path, *, check_experiments: bool = True) -> Sweep:
    """Read and validate a sweep file, its experiment files and every axis path against them
    (``check_experiments=False``: the file alone, e.g. when its experiments are replaced).

    Raises
    ------
    SweepError
        One line: ``<path>: <where> <what is wrong>``.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{path}: no such sweep file") from None
    except OSError as exc:
        raise SweepError(f"{path}: cannot read it ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{path}: not valid TOML: {exc}") from None
    try:
        sweep = _parse(path, data)
        for exp_path in sweep.experiments if check_experiments else ():
            check_experiment(sweep, load_experiment(exp_path))
        return sweep
    except (SchemaError, RuleError, ExperimentError) as exc:
        raise SweepError(f"{path}: {exc}") from None


def _parse(path: Path, data: Mapping[str, Any]) -> Sweep:
    check_keys(data, "[top level]", _TOP, required=("name", "experiments"))
    experiments = data["experiments"]
    if not isinstance(experiments, list) or not experiments or not all(isinstance(e, str) for e in experiments):
        raise SchemaError(f"[top level] 'experiments' must be a non-empty list of experiment files, got {experiments!r}")
    sample = get_table(data, "sample", "[top level]")
    check_keys(sample, "[sample]", ("points", "seed"))
    axes = tuple(_axis(t, f"[[axes]] #{i + 1}") for i, t in enumerate(_array(data, "axes")))
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise SchemaError(f"[[axes]] two axes are named {next(n for n in names if names.count(n) > 1)!r}: give one a 'name'")
    rules = _rules(get_table(data, "rules", "[top level]"))
    success = get_str(data, "success", "[top level]", rules[0].name if rules else "")
    if rules and success not in {r.name for r in rules}:
        raise SchemaError(f"[top level] success {success!r} is not a rule of [rules] (known: {', '.join(r.name for r in rules)})")
    if not rules and "success" in data:
        raise SchemaError("[top level] success names a rule, but the file has no [rules]")
    points = get_int(sample, "points", "[sample]", 0)
    if any(a.random for a in axes) and not points > 0:
        raise SchemaError("[sample] points must be > 0 for the random axes")
    return Sweep(
        path=path, name=get_str(data, "name", "[top level]"), description=get_str(data, "description", "[top level]", ""),
        experiments=tuple(path.parent / e for e in experiments),
        conditions=get_str(data, "conditions", "[top level]", "implementation"),
        disturbance=get_str(data, "disturbance", "[top level]", "nominal"),
        duration_s=get_number(data, "duration_s", "[top level]", positive=True),
        seeds=_seeds(data.get("seeds", 1)), axes=axes, sample_points=points,
        sample_seed=get_int(sample, "seed", "[sample]", 0), rules=rules, success=success,
        figures=_figures(get_table(data, "figures", "[top level]"), names),
    )


def _array(data: Mapping[str, Any], key: str) -> list:
    rows = data.get(key, [])
    if not isinstance(rows, list):
        raise SchemaError(f"[[{key}]] must be an array of tables, got {rows!r}")
    return rows


def _axis(table: Mapping[str, Any], where: str) -> Axis:
    check_keys(table, where, _AXIS, required=("path",))
    kinds = [k for k in _KINDS if k in table]
    if len(kinds) != 1:
        raise SchemaError(f"{where} needs exactly one of {', '.join(_KINDS)}, got {', '.join(kinds) or 'none'}")
    text = get_str(table, "path", where)
    integer = table.get("integer", False)
    if not isinstance(integer, bool):
        raise SchemaError(f"{where} 'integer' must be true or false, got {integer!r}")
    from afc_hil.sweeps.paths import ParameterPath

    path = ParameterPath(text, tuple(text.split(".")))  # checked against the experiments later
    common = dict(path=path, name=get_str(table, "name", where, path.name if text else ""),
                  unit=get_str(table, "unit", where, ""), integer=integer)
    kind = kinds[0]
    if kind == "values":
        values = table["values"]
        if not isinstance(values, list) or not values or not all(_scalar(v) for v in values):
            raise SchemaError(f"{where} 'values' must be a non-empty list of numbers, got {values!r}")
        return Axis(values=tuple(values), **common)
    sub = get_table(table, kind, where)
    if kind == "grid":
        check_keys(sub, f"{where} grid", ("start", "stop", "num"), required=("start", "stop", "num"))
        num = get_int(sub, "num", f"{where} grid")
        if num < 1:
            raise SchemaError(f"{where} grid 'num' must be >= 1, got {num!r}")
        return Axis(values=grid_values(get_number(sub, "start", f"{where} grid"), get_number(sub, "stop", f"{where} grid"),
                                       num, integer), **common)
    check_keys(sub, f"{where} random", ("low", "high"), required=("low", "high"))
    low, high = get_number(sub, "low", f"{where} random"), get_number(sub, "high", f"{where} random")
    if not low < high:
        raise SchemaError(f"{where} random needs low < high, got {low!r} and {high!r}")
    return Axis(low=low, high=high, **common)


def _scalar(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _seeds(value: object) -> int | tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise SchemaError(f"[top level] 'seeds' must be >= 1, got {value!r}")
        return value
    if (isinstance(value, list) and value
            and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value)):
        if len(set(value)) != len(value):
            raise SchemaError(f"[top level] 'seeds' lists a seed twice: {value!r}")
        return tuple(value)
    raise SchemaError(f"[top level] 'seeds' must be a count >= 1 or a list of seeds >= 0, got {value!r}")


def _rules(table: Mapping[str, Any]) -> tuple[Rule, ...]:
    rules = []
    for name, text in table.items():
        try:
            rules.append(parse_rule(name, text))
        except RuleError as exc:
            raise SchemaError(f"[rules] {exc}") from None
    return tuple(rules)


def _figures(table: Mapping[str, Any], axis_names: list[str]) -> Figures:
    check_keys(table, "[figures]", ("metrics", "axes"))
    out = {}
    for key in ("metrics", "axes"):
        value = table.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise SchemaError(f"[figures] {key!r} must be a list of names, got {value!r}")
        out[key] = tuple(value)
    unknown = [a for a in out["axes"] if a not in axis_names]
    if unknown:
        raise SchemaError(f"[figures] axes: no axis named {unknown[0]!r} (known: {', '.join(axis_names)})")
    if out["axes"] and len(out["axes"]) not in (1, 2):
        raise SchemaError(f"[figures] axes must name one or two axes, got {len(out['axes'])}")
    return Figures(**out)


def probe(axis: Axis) -> object:
    """The value an axis is checked with: its first value, or a random axis' low end."""
    if axis.random:
        return int(round(axis.low)) if axis.integer else axis.low
    return axis.values[0]


def check_experiment(sweep: Sweep, exp: Experiment) -> Experiment:
    """Check the sweep's axes, conditions and disturbance against one experiment: each path
    names something (set to its first value), and the experiment so changed still builds its
    controller and its instruments. Returns the experiment with the first values set.

    Raises
    ------
    SchemaError
        Naming the axis and what is wrong.
    """
    exp.disturbance(sweep.disturbance, sweep.conditions)
    overrides = []
    for i, axis in enumerate(sweep.axes):
        try:
            overrides.append((parse_path(axis.path.text, exp, probe(axis)), probe(axis)))
        except PathError as exc:
            raise SchemaError(f"[[axes]] #{i + 1} path {axis.path.text!r} in {exp.path.name}: {exc}") from None
    changed = apply_all(exp, overrides)
    try:
        make_controller(changed, sweep.conditions)
        _build_chains(changed, sweep.conditions)
    except Exception as exc:  # a controller's or an instrument's refusal of the first values
        raise SchemaError(f"[[axes]] in {exp.path.name}, at the first values: {exc}") from None
    return changed


def _build_chains(exp: Experiment, conditions: str) -> None:
    from plant_emulators.instruments import build_instrument

    cond = exp.condition(conditions)
    for s in cond.sensors:
        for c in s.instruments:
            build_instrument(c, f"sensor {s.name}")
    for c in cond.actuator:
        build_instrument(c, "actuator")


__all__ = ["Figures", "Sweep", "SweepError", "check_experiment", "load_sweep", "probe"]
