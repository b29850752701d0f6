"""A user-model experiment file for the tests of user FMUs and controllers (tests/sandbox,
tests/fmu_import): a plant ``Toy`` from a user's ``.fmu`` under a mapped name, period 0.01 s,
a constant reference 0, and by default the example PD controller of tests/bench; and the CLI
run as a user runs it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

__all__ = ["BENCH", "PD_PARAMS", "TOY_MAP", "run_cli", "write_toy_experiment"]

#: The folder of ``user_controller_example`` (the PD controller from outside the package).
BENCH = Path(__file__).resolve().parent / "bench"
#: ``[controller.params]`` of the example PD: a plain proportional law on ``y``.
PD_PARAMS = 'kp = 1.0\nkd = 0.0\nsensor = "y"'
#: ``[plant.map]`` of a two-state toy FMU: input u1 as ``u``, outputs y1, y2 as ``y``, ``v``.
TOY_MAP = 'input = { u = "u1" }\noutputs = { y = "y1", v = "y2" }'


def write_toy_experiment(path: Path, fmu: Path, *, duration_s: float, map_text: str = TOY_MAP,
                         plant_extra: str = "", controller_class: str = "user_controller_example:UserPd",
                         python_path: Path = BENCH, params: str = PD_PARAMS) -> Path:
    """Write the experiment file ``path`` (its name: the file's stem) running ``fmu`` as plant
    ``Toy`` for ``duration_s`` s (seed 1) and return ``path``.

    ``map_text`` is the body of ``[plant.map]`` after ``period_s = 0.01``; ``plant_extra`` follows
    the ``fmu`` line of ``[plant]`` (e.g. a ``[plant.params]`` table); ``controller_class``
    (``module:Class``) is imported from ``python_path`` with ``[controller.params]`` ``params``.
    """
    path.write_text(f'''
name = "{path.stem}"
paper_figure = "none"
duration_s = {duration_s}
seed = 1

[plant]
name = "Toy"
fmu = "{fmu}"
{plant_extra}

[plant.map]
period_s = 0.01
{map_text}

[controller]
class = "{controller_class}"
python_path = "{python_path}"

[controller.params]
{params}

[reference]
kind = "constant"
value = 0.0
''')
    return path


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """``afc-hil <args>`` in a child process (text output captured, 120 s at the most)."""
    return subprocess.run([sys.executable, "-m", "afc_hil.cli", *args], capture_output=True, text=True, timeout=120)
