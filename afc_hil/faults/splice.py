"""Sensor and actuator faults spliced into an experiment's instrument chains, at load time.

A sensor fault is a stage at the front of its sensor's chain (on the physical value, before
the converter: the rig runs it and its raw reading shows it); an actuator fault is a stage at
the end of its actuator chain (after the amplifier: ``u_applied`` shows it). The chains are
configurations (what ``[conditions.*]`` holds), so the run builds the stages with the other
instruments and the tick's code is the same with faults as without: a run with no faults has
chains, streams and numbers exactly as before.

Parameters a stage takes from its chain: ``encoder_missed_counts`` the encoder's
``counts_per_rev``, ``actuator_limited`` the tightest ``hi`` of the chain's saturation and DAC.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

from afc_hil.faults.kinds import FaultError
from afc_hil.faults.spec import FaultSpec

#: Targets that mean "the plant's one actuator chain".
ACTUATOR_TARGET = "actuator"


def stage_config(fault: FaultSpec, chain: Sequence[Mapping[str, Any]]) -> Mapping[str, Any]:
    """The instrument configuration of ``fault``'s stage in ``chain`` (a sensor's or actuator's)."""
    config = {"kind": fault.kind, "start_s": fault.start_s, "duration_s": fault.duration_s, **fault.params}
    # for ever (and any other infinite value) is the stage's default: an instrument's fields are finite
    config = {k: v for k, v in config.items() if not (isinstance(v, float) and math.isinf(v))}
    for key, source_kind, source_key in _FROM_CHAIN.get(fault.kind, ()):
        found = [c[source_key] for c in chain if c.get("kind") in source_kind and source_key in c]
        if found:  # the tightest range; the (one) encoder's counts
            config[key] = min(abs(v) for v in found) if key == "range_abs" else found[0]
    return MappingProxyType(config)


#: kind -> (its parameter, the chain's instrument kinds that give it, their field).
_FROM_CHAIN = {
    "encoder_missed_counts": (("counts_per_rev", ("encoder",), "counts_per_rev"),),
    "actuator_limited": (("range_abs", ("saturation", "dac"), "hi"),),
}


def splice_conditions(conditions: Mapping[str, Any], faults: Sequence[FaultSpec], where: str = "[[faults]]"):
    """Each condition of ``conditions`` (name -> Condition) with the sensor and actuator faults
    spliced in (bus and process faults are not in a chain); a fault whose target is in no
    condition is an error."""
    out = dict(conditions)
    for i, fault in enumerate(faults):
        if fault.family not in ("sensor", "actuator"):
            continue
        hit = False
        for name, cond in out.items():
            spliced = _splice_one(cond, fault)
            hit = hit or spliced is not cond
            out[name] = spliced
        if not hit:
            known = _targets(conditions.values(), fault.family)
            raise FaultError(f"{where} #{i + 1} {fault.kind!r}: unknown {fault.family} target {fault.target!r} "
                             f"(known: {', '.join(known)})")
    return MappingProxyType(out)


def _splice_one(cond, fault: FaultSpec):
    if fault.family == "sensor":
        sensors = list(cond.sensors)
        for j, sensor in enumerate(sensors):
            if sensor.name == fault.target:
                stage = stage_config(fault, sensor.instruments)
                sensors[j] = dataclasses.replace(sensor, instruments=(stage, *sensor.instruments))
                return dataclasses.replace(cond, sensors=tuple(sensors))
        return cond
    if fault.target == ACTUATOR_TARGET:
        return dataclasses.replace(cond, actuator=(*cond.actuator, stage_config(fault, cond.actuator)))
    if fault.target in cond.actuators:
        chain = cond.actuators[fault.target]
        actuators = {**cond.actuators, fault.target: (*chain, stage_config(fault, chain))}
        return dataclasses.replace(cond, actuators=MappingProxyType(actuators))
    return cond


def _targets(conditions, family: str) -> list[str]:
    names: set[str] = set()
    for cond in conditions:
        if family == "sensor":
            names.update(s.name for s in cond.sensors)
        else:
            names.update((ACTUATOR_TARGET, *cond.actuators))
    return sorted(names)
