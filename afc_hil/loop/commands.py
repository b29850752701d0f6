"""A controller's commands for a plant with several inputs, in the plant's input order."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def commands_in_order(u: Any, inputs: tuple[str, ...]) -> tuple[float, ...]:
    """A controller's commands as a tuple in the plant's input order.

    ``u`` is a number (one input), a sequence of ``len(inputs)`` numbers in input order, or a
    mapping with exactly the input names as keys.

    Raises
    ------
    ValueError
        Naming the inputs expected and what came (a controller bug: the loop shows it as one).
    """
    if isinstance(u, Mapping):
        if set(u) != set(inputs):
            raise ValueError(f"the controller returned commands for {sorted(u)}, the plant's inputs are {list(inputs)}")
        return tuple(float(u[name]) for name in inputs)
    if isinstance(u, (tuple, list)):
        if len(u) != len(inputs):
            raise ValueError(f"the controller returned {len(u)} commands, the plant has {len(inputs)} inputs {list(inputs)}")
        return tuple(float(v) for v in u)
    if len(inputs) != 1:
        raise ValueError(f"the controller returned one command {u!r}, the plant has inputs {list(inputs)}")
    return (float(u),)
