"""What a sweep worker keeps from one point to the next: loaded experiments and FMU instances.

A point's own work is a ten-second run of a few tens of milliseconds; loading and validating
its experiment file (building its controller for every condition) and unpacking, loading and
instantiating its FMU cost as much again. :class:`PointCache` does them once per worker:

* **experiments** by (file, the sha-256 of its text now, the point's overrides): an
  :class:`~afc_hil.experiment.loading.Experiment` is frozen, so the same object serves every
  seed of a point; an edited file is loaded again. The last :data:`EXPERIMENTS_KEPT` are kept.
* **plants** by (plant, back end, ``.fmu`` path and its modification time), for the bench's
  own FMUs (``fmu2``/``fmu3``): the loop resets the instance at the start of every run, and
  the FMU's ``fmi2Reset``/``fmi3Reset`` is its ``instantiate`` minus the allocation
  (``fmus/framework/framework.c``: both end in ``fw_reset``), so a run on a reused instance is
  the run on a new one, bit for bit (tests/sweeps/test_point_cache.py). A run that raises
  drops its instance (closed). The Python emulators and users' FMUs are built every run.
  Where a plant's ``.fmu`` is (found, or built if stale, from the sources) is looked up once
  per cache: a worker serves one sweep, and hashing the FMU's sources per point cost ~0.6 ms.

The cache is a plain object passed to :func:`~afc_hil.sweeps.point_run.run_point`; a worker
process's own one is :func:`~afc_hil.sweeps.worker.worker_cache`.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

#: How many (file, overrides) experiments a worker keeps (a sweep runs a point's seeds in a row).
EXPERIMENTS_KEPT = 32

#: The back ends whose instances are reused (the bench's FMUs; their reset is FMI's).
REUSED_BACKENDS = ("fmu2", "fmu3")

PlantKey = tuple[str, str, str, int]


@dataclass
class PointCache:
    """A worker's loaded experiments and open plants (see the module docstring).

    ``hits`` and ``misses`` count the look-ups of each kind (``"experiment"``, ``"plant"``).
    """

    experiments: OrderedDict = field(default_factory=OrderedDict)
    plants: dict[PlantKey, tuple[object, Path | None]] = field(default_factory=dict)
    #: (plant, back end) -> its built ``.fmu`` (located once; its modification time is read each time).
    fmu_paths: dict[tuple[str, str], Path] = field(default_factory=dict)
    hits: dict[str, int] = field(default_factory=lambda: {"experiment": 0, "plant": 0})
    misses: dict[str, int] = field(default_factory=lambda: {"experiment": 0, "plant": 0})

    def experiment(self, path: str, overrides: tuple[tuple[str, object], ...]):
        """The experiment in ``path`` with ``overrides`` set (loaded once per text and overrides).

        Raises what :func:`~afc_hil.sweeps.point_run.point_experiment` raises (nothing is kept then).
        """
        from afc_hil.sweeps.point_run import point_experiment

        key = (path, _text_sha256(path), repr(overrides))
        if key in self.experiments:
            self.hits["experiment"] += 1
            self.experiments.move_to_end(key)
            return self.experiments[key]
        self.misses["experiment"] += 1
        exp = point_experiment(path, overrides)
        self.experiments[key] = exp
        if len(self.experiments) > EXPERIMENTS_KEPT:
            self.experiments.popitem(last=False)
        return exp

    @contextmanager
    def plant(self, exp, backend: str | None = None) -> Iterator[tuple[object, Path | None] | None]:
        """The kept (plant, ``.fmu``) for ``exp`` on ``backend`` (default: the file's), made on
        first use; None where instances are not reused (the run then makes its own). If the
        block raises, the instance is closed and forgotten."""
        key = self._plant_key(exp, backend or exp.plant_config.backend)
        if key is None:
            yield None
            return
        reused = self.plants.get(key)
        if reused is not None:
            self.hits["plant"] += 1
        else:
            from afc_hil.experiment.runner import make_run_plant

            self.misses["plant"] += 1
            reused = self.plants[key] = make_run_plant(exp, key[1])
        try:
            yield reused
        except BaseException:
            self._drop(key)
            raise

    def close(self) -> None:
        """Close every kept plant (its instance freed, its unpacked folder deleted) and forget all."""
        for key in list(self.plants):
            self._drop(key)
        self.experiments.clear()
        self.fmu_paths.clear()

    def _drop(self, key: PlantKey) -> None:
        plant, _ = self.plants.pop(key)
        try:
            plant.close()
        except Exception:  # a refused terminate: the instance is freed anyway
            pass

    def _plant_key(self, exp, backend: str) -> PlantKey | None:
        if exp.plant_config.fmu is not None or backend not in REUSED_BACKENDS:
            return None
        path = self.fmu_paths.get((exp.plant, backend))
        if path is None:
            from plant_emulators.fmu.locate import fmu_path

            path = self.fmu_paths[exp.plant, backend] = fmu_path(exp.plant, int(backend[-1]))  # built if stale
        return exp.plant, backend, str(path), path.stat().st_mtime_ns


def _text_sha256(path: str) -> str:
    """sha-256 of the file's bytes ("" if it cannot be read: loading it then says why)."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return ""


__all__ = ["EXPERIMENTS_KEPT", "PointCache", "REUSED_BACKENDS"]
