"""Faults on an experiment: its ``[[faults]]`` tables and the CLI's ``--fault`` options, put
into the experiment's instrument chains (:mod:`afc_hil.faults.splice`) and kept on it as
``exp.faults`` (the bus and process faults, the ``/faults`` channel and the metrics read them
there).

This module only handles the experiment object by its fields (``plant_conditions``,
``faults``), so it sits below :mod:`afc_hil.experiment` in the import layers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

from afc_hil.faults.spec import FaultSpec, parse_fault_option, parse_fault_tables
from afc_hil.faults.splice import splice_conditions


def with_faults(exp, faults: Sequence[FaultSpec], where: str = "[[faults]]"):
    """``exp`` with ``faults`` added: spliced into its chains, appended to ``exp.faults``."""
    if not faults:
        return exp
    pc = exp.plant_conditions
    conditions = splice_conditions(pc.conditions, faults, where)
    return dataclasses.replace(exp, plant_conditions=dataclasses.replace(pc, conditions=conditions),
                               faults=(*exp.faults, *faults))


def with_file_faults(exp, data: Mapping[str, Any]):
    """``exp`` with its file's ``[[faults]]`` tables (none: ``exp`` itself)."""
    if "faults" not in data:
        return exp
    return with_faults(exp, parse_fault_tables(data["faults"]))


def with_cli_faults(exp, options: Sequence[str]):
    """``exp`` with the ``--fault`` options' faults."""
    return with_faults(exp, [parse_fault_option(text) for text in options], "--fault")
