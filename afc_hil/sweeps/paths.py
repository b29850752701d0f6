"""Parameter paths: which value of an experiment a sweep axis changes, and changing it.

A path is dotted, in the experiment file's own terms (docs/sweeps.md)::

    plant.params.<name>                              true plant parameter, over the condition's
    plant.initial.<state>                            initial value of a state
    conditions.<cond>.period_s                       controller period (s)
    conditions.<cond>.params.<name>                  the condition's plant parameter
    conditions.<cond>.sensors.<sensor>.<i>.<field>   field of the sensor chain's i-th instrument
    conditions.<cond>.actuator.<i>.<field>           field of the actuator chain's i-th instrument
    controller.params.<name>                         controller parameter (in every condition)
    disturbances.<name>.params.<param>               a disturbance's plant parameter (its strength)
    disturbances.<name>.at_s                         when the disturbance starts (s)
    seed                                             the experiment's seed
    duration_s                                       run length (s)

:func:`parse_path` checks a path's shape against one experiment (the key exists: a plant
parameter the plant has, a sensor of the condition, an instrument field of that kind) and
returns a :class:`ParameterPath`; :meth:`ParameterPath.apply` returns the experiment with the
value set. Both raise :class:`PathError`, one line naming the part that is wrong.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from afc_hil.experiment.conditions import Condition, Sensor
from afc_hil.experiment.loading import Experiment
from afc_hil.registry import Registry


class PathError(ValueError):
    """A parameter path that names nothing in the experiment (one line)."""


#: Setter(exp, parts after the head, value) -> changed experiment; also used with the file's
#: own value to check a path's shape.
Setter = Callable[[Experiment, tuple[str, ...], object], Experiment]
HEADS: Registry[Setter] = Registry("parameter path head")


@dataclass(frozen=True)
class ParameterPath:
    """A checked dotted path (``text``) and its parts."""

    text: str
    parts: tuple[str, ...]

    def apply(self, exp: Experiment, value: object) -> Experiment:
        """``exp`` with this path's value set to ``value``."""
        return HEADS.get(self.parts[0])(exp, self.parts[1:], value)

    @property
    def name(self) -> str:
        """The default column name: the last part that is not an index."""
        return next(p for p in reversed(self.parts) if not p.isdigit())


def parse_path(text: str, exp: Experiment, probe: object) -> ParameterPath:
    """Check ``text`` against ``exp`` by setting it to ``probe`` (an axis value).

    Raises
    ------
    PathError
        For an unknown head, table or name (with a close spelling when there is one).
    """
    if not isinstance(text, str) or not text or any(not p for p in text.split(".")):
        raise PathError(f"path {text!r} must be dotted names, e.g. 'plant.params.tip_mass'")
    parts = tuple(text.split("."))
    _choose(parts[0], HEADS.names(), "path head")
    path = ParameterPath(text, parts)
    path.apply(exp, probe)
    return path


def apply_all(exp: Experiment, overrides: Iterable[tuple[ParameterPath, object]]) -> Experiment:
    """``exp`` with every (path, value) set, in order."""
    for path, value in overrides:
        exp = path.apply(exp, value)
    return exp


# ------------------------------------------------------------------------------------ helpers


def _choose(name: str, known: Iterable[str], what: str) -> str:
    known = list(known)
    if name not in known:
        close = difflib.get_close_matches(name, known, n=1)
        hint = f"did you mean {close[0]!r}?" if close else f"known: {', '.join(known) or 'none'}"
        raise PathError(f"unknown {what} {name!r} ({hint})")
    return name


def _arity(rest: tuple[str, ...], n: int, shape: str) -> None:
    if len(rest) != n:
        raise PathError(f"expected {shape}")


def _over(table: Mapping, key: str, value: object) -> Mapping:
    return MappingProxyType({**table, key: value})


def _plant_parameters(exp: Experiment) -> tuple[str, ...] | None:
    """The plant's parameter names (None for a user FMU or a plant without a variables table)."""
    if exp.plant_config.fmu is not None:
        return None
    from plant_emulators.variables import plant_spec

    try:
        return tuple(plant_spec(exp.plant).parameter_defaults)
    except KeyError:
        return None


def _plant_parameter(exp: Experiment, name: str) -> str:
    known = _plant_parameters(exp)
    return name if known is None else _choose(name, known, f"{exp.plant} parameter")


def _number(value: object, what: str) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PathError(f"{what} must be a number, got {value!r}")
    return value


def _positive(value: object, what: str) -> float:
    value = _number(value, what)
    if not value > 0:
        raise PathError(f"{what} must be > 0, got {value!r}")
    return float(value)


# ------------------------------------------------------------------------------------ heads


@HEADS.register("plant")
def _set_plant(exp: Experiment, rest: tuple[str, ...], value: object) -> Experiment:
    _arity(rest, 2, "plant.params.<name> or plant.initial.<state>")
    table, name = _choose(rest[0], ("params", "initial"), "[plant] table"), rest[1]
    cfg = exp.plant_config
    value = _number(value, f"plant.{table}.{name}")
    if table == "params":
        cfg = dataclasses.replace(cfg, params=_over(cfg.params, _plant_parameter(exp, name), value))
    else:
        known = _plant_parameters(exp)
        if known is not None:
            _choose(f"{name}_0", known, f"{exp.plant} initial-value parameter")
        cfg = dataclasses.replace(cfg, initial=_over(cfg.initial, name, value))
    return dataclasses.replace(exp, plant_config=cfg)


@HEADS.register("controller")
def _set_controller(exp: Experiment, rest: tuple[str, ...], value: object) -> Experiment:
    """A controller parameter, over the file's in every condition (``[controller.conditions.*]`` too).
    Its name is checked by building the controller (make_controller), not here."""
    _arity(rest, 2, "controller.params.<name>")
    _choose(rest[0], ("params",), "[controller] table")
    c, name = exp.controller, rest[1]
    by_conditions = MappingProxyType({k: _over(t, name, value) for k, t in c.by_conditions.items()})
    return dataclasses.replace(exp, controller=dataclasses.replace(c, params=_over(c.params, name, value),
                                                                   by_conditions=by_conditions))


@HEADS.register("disturbances")
def _set_disturbance(exp: Experiment, rest: tuple[str, ...], value: object) -> Experiment:
    if len(rest) < 2:
        raise PathError("expected disturbances.<name>.params.<param> or disturbances.<name>.at_s")
    pc = exp.plant_conditions
    name = _choose(rest[0], pc.disturbances, "disturbance")
    dist = pc.disturbances[name]
    field = _choose(rest[1], ("params", "at_s"), f"disturbances.{name} key")
    if field == "at_s":
        _arity(rest, 2, f"disturbances.{name}.at_s")
        changed = dataclasses.replace(dist, at_s=float(_number(value, f"disturbances.{name}.at_s")))
    else:
        _arity(rest, 3, f"disturbances.{name}.params.<param>")
        param = _plant_parameter(exp, rest[2])
        changed = dataclasses.replace(dist, params=_over(dist.params, param, _number(value, ".".join(("disturbances", *rest)))))
    disturbances = _over(pc.disturbances, name, changed)
    return dataclasses.replace(exp, plant_conditions=dataclasses.replace(pc, disturbances=disturbances))


@HEADS.register("seed")
def _set_seed(exp: Experiment, rest: tuple[str, ...], value: object) -> Experiment:
    _arity(rest, 0, "seed (no further parts)")
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise PathError(f"seed must be an integer >= 0, got {value!r}")
    return dataclasses.replace(exp, seed=value)


@HEADS.register("duration_s")
def _set_duration(exp: Experiment, rest: tuple[str, ...], value: object) -> Experiment:
    _arity(rest, 0, "duration_s (no further parts)")
    return dataclasses.replace(exp, duration=_positive(value, "duration_s"))


# ------------------------------------------------------------------------------------ conditions

#: Setter of one condition: (condition, parts after ``conditions.<cond>.<key>``, value, exp).
ConditionSetter = Callable[[Condition, tuple[str, ...], object, Experiment], Condition]
CONDITION_KEYS: Registry[ConditionSetter] = Registry("conditions key")


@HEADS.register("conditions")
def _set_condition(exp: Experiment, rest: tuple[str, ...], value: object) -> Experiment:
    if len(rest) < 2:
        raise PathError("expected conditions.<cond>.<period_s|params|sensors|actuator>...")
    pc = exp.plant_conditions
    name = _choose(rest[0], pc.conditions, "condition")
    key = _choose(rest[1], CONDITION_KEYS.names(), f"conditions.{name} key")
    changed = CONDITION_KEYS.get(key)(pc.conditions[name], rest[2:], value, exp)
    conditions = _over(pc.conditions, name, changed)
    return dataclasses.replace(exp, plant_conditions=dataclasses.replace(pc, conditions=conditions))


@CONDITION_KEYS.register("period_s")
def _set_period(cond: Condition, rest: tuple[str, ...], value: object, exp: Experiment) -> Condition:
    _arity(rest, 0, f"conditions.{cond.name}.period_s")
    return dataclasses.replace(cond, period_s=_positive(value, f"conditions.{cond.name}.period_s"))


@CONDITION_KEYS.register("params")
def _set_condition_param(cond: Condition, rest: tuple[str, ...], value: object, exp: Experiment) -> Condition:
    _arity(rest, 1, f"conditions.{cond.name}.params.<name>")
    name = _plant_parameter(exp, rest[0])
    return dataclasses.replace(cond, plant_params=_over(cond.plant_params, name,
                                                        _number(value, f"conditions.{cond.name}.params.{name}")))


@CONDITION_KEYS.register("sensors")
def _set_sensor(cond: Condition, rest: tuple[str, ...], value: object, exp: Experiment) -> Condition:
    if len(rest) != 3:
        raise PathError(f"expected conditions.{cond.name}.sensors.<sensor>.<index>.<field>")
    sensors = {s.name: s for s in cond.sensors}
    name = _choose(rest[0], sensors, f"sensor of conditions.{cond.name}")
    s = sensors[name]
    chain = _set_instrument(s.instruments, rest[1:], value, f"conditions.{cond.name}.sensors.{name}")
    return dataclasses.replace(cond, sensors=tuple(Sensor(s.name, s.output, chain) if s.name == name else s
                                                   for s in cond.sensors))


@CONDITION_KEYS.register("actuator")
def _set_actuator(cond: Condition, rest: tuple[str, ...], value: object, exp: Experiment) -> Condition:
    if len(rest) != 2:
        raise PathError(f"expected conditions.{cond.name}.actuator.<index>.<field>")
    return dataclasses.replace(cond, actuator=_set_instrument(cond.actuator, rest, value,
                                                              f"conditions.{cond.name}.actuator"))


def _set_instrument(chain: tuple, rest: tuple[str, ...], value: object, where: str) -> tuple:
    """The chain with field ``rest[1]`` of instrument ``rest[0]`` set; the field must be one of
    that instrument kind's (its dataclass fields)."""
    from plant_emulators.instruments.base import INSTRUMENTS

    index, field = rest
    if not index.isdigit() or int(index) >= len(chain):
        raise PathError(f"{where}: no instrument #{index} (the chain has {len(chain)}: "
                        f"{', '.join(str(c.get('kind')) for c in chain) or 'none'})")
    config = chain[int(index)]
    cls = INSTRUMENTS.get(config["kind"])
    fields = [f.name for f in dataclasses.fields(cls) if f.init]
    _choose(field, fields, f"field of {where}.{index} ({config['kind']})")
    changed = MappingProxyType({**config, field: value})
    return tuple(changed if i == int(index) else c for i, c in enumerate(chain))


__all__ = ["HEADS", "ParameterPath", "PathError", "apply_all", "parse_path"]
