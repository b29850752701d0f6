"""From an experiment file to the two sides of its tick, as each node process builds them.

Both nodes load the same experiment file with the same conditions, disturbance, seed and
duration, and build the same :class:`~afc_hil.loop.wiring.Loop` as ``afc-hil run`` does
(:func:`afc_hil.experiment.runner.prepared_run`); the rig keeps its :class:`RigSide`, the
controller its :class:`ControllerSide`. Nothing is shared between the processes but the
file and the link.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from plant_emulators.instruments.converters import Dac
from plant_emulators.instruments.split import SensorSplit

from afc_hil.experiment.loading import ExperimentError, load_experiment
from afc_hil.experiment.runner import prepared_run
from afc_hil.loop.wiring import Loop


@dataclass(frozen=True)
class RunSpec:
    """What both nodes of one run agree on (the CLI passes it to each)."""

    experiment: Path
    conditions: str = "implementation"
    disturbance: str = "nominal"
    duration_s: float | None = None
    seed: int | None = None
    backend: str | None = None

    def argv(self) -> list[str]:
        """The same spec as command-line arguments of ``afc-hil rig`` / ``afc-hil controller``."""
        args = [str(self.experiment), "--conditions", self.conditions, "--disturbance", self.disturbance]
        for flag, value in (("--duration", self.duration_s), ("--seed", self.seed), ("--backend", self.backend)):
            if value is not None:
                args += [flag, str(value)]
        return args


@contextmanager
def node_loop(spec: RunSpec) -> Iterator[tuple[Loop, dict[str, str]]]:
    """The run's loop and metadata, checked to fit on a bus; the plant is closed at the end."""
    exp = load_experiment(spec.experiment)
    with prepared_run(exp, spec.conditions, spec.disturbance, spec.duration_s, spec.seed, spec.backend) as (loop, meta):
        check_fits_bus(loop, spec)
        yield loop, meta


def check_fits_bus(loop: Loop, spec: RunSpec) -> None:
    """A bus carries raw instrument readings and a DAC code: refuse a condition that has neither.

    Raises
    ------
    ExperimentError
        If a sensor has no digital stage (an exact sensor hands the controller a float the
        frames cannot carry) or the actuator chain does not open with a DAC.
    """
    where = f"{spec.experiment} ({spec.conditions})"
    exact = [s.name for s in loop.sensors if SensorSplit.of(s.chain).reader is None]
    if exact:
        raise ExperimentError(f"{where}: sensor(s) {', '.join(exact)} have no digital stage (encoder, photodiode, ADC): "
                              "the bus carries raw readings, not exact states; run this condition with 'afc-hil run'")
    if not loop.actuator.instruments or not isinstance(loop.actuator.instruments[0], Dac):
        raise ExperimentError(f"{where}: the actuator chain does not open with a DAC: the command frame carries a DAC code")
