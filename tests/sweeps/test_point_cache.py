"""A worker's cache changes no number: the same points with and without the cache (and its
reused FMU instances), in this process and in the pool's workers (one BLAS thread), give every
metric bit for bit, and equal ``afc-hil run``'s ``metrics.json``."""

from __future__ import annotations

import hashlib
import json
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from afc_hil.review.metrics import compute_metrics, metrics_for_json
from afc_hil.sweeps.executors import EXECUTORS, ExecutorOptions
from afc_hil.sweeps.point_cache import PointCache
from afc_hil.sweeps.point_run import PointTask, run_point
from afc_hil.sweeps.points import Point
from afc_hil.sweeps.rules import parse_rule

from tests.sweeps.helpers import EXPERIMENTS, KEEPS_BALANCE

LQR = EXPERIMENTS / "p97_rip_lqr.toml"
AFC_HIL = str(Path(sys.executable).with_name("afc-hil"))


def point(path: Path, seed: int, disturbance: str = "nominal", overrides=(), duration_s: float = 1.5,
          index: int = 0) -> Point:
    exp = load_experiment(path)
    return Point(index, str(path), hashlib.sha256(exp.text.encode()).hexdigest(), exp.controller_id,
                 "implementation", disturbance, duration_s, tuple(overrides), tuple(overrides), seed, 0)


def bits(metrics) -> dict[str, object]:
    """Each metric as its exact bytes (a float's IEEE 754 double: NaN equals NaN, 0.0 is not -0.0)."""
    return {k: struct.pack("<d", v) if isinstance(v, float) else v for k, v in metrics.items()}


def test_points_on_a_reused_instance_equal_points_on_new_ones():
    # A disturbance (set mid-run), a plant parameter override, then points with neither: the
    # reset must bring back every default the previous point changed.
    # 3 s: since every run starts with the seeded release from [plant.initial] (982d5ca), a
    # 1.5 s nominal point has iae 0 whatever its seed, and the points would not differ.
    friction = (("plant.params.coulomb_friction", 0.01),)
    points = [point(LQR, 3, "bolts", duration_s=3.0), point(LQR, 4, overrides=friction, duration_s=3.0),
              point(LQR, 5, duration_s=3.0), point(LQR, 5, "bolts", duration_s=3.0), point(LQR, 6, duration_s=3.0),
              point(LQR, 4, overrides=friction, duration_s=3.0)]
    tasks = [PointTask(p, (parse_rule("keeps_balance", KEEPS_BALANCE),)) for p in points]
    cache = PointCache()
    cached = [run_point(t, cache) for t in tasks]
    fresh = [run_point(t) for t in tasks]
    assert all(r.error == "" for r in cached + fresh)
    assert [bits(r.metrics) for r in cached] == [bits(r.metrics) for r in fresh]
    assert [r.verdicts for r in cached] == [r.verdicts for r in fresh]
    assert bits(cached[1].metrics) == bits(cached[5].metrics)  # the same point twice: the same numbers
    assert len({r.metrics["iae"] for r in cached}) == 5  # the points differ: the comparison means something
    assert cache.misses == {"experiment": 2, "plant": 1} and cache.hits == {"experiment": 4, "plant": 5}


@pytest.mark.parametrize("path", sorted(EXPERIMENTS.glob("*.toml")), ids=lambda p: p.stem)
def test_every_experiment_gives_the_same_metrics_with_the_cache(path):
    tasks = [PointTask(point(path, seed, duration_s=1.0)) for seed in (7, 8, 7)]
    cache = PointCache()
    cached = [run_point(t, cache) for t in tasks]
    fresh = [run_point(t) for t in tasks]
    assert [r.error for r in cached] == [""] * 3
    assert [bits(r.metrics) for r in cached] == [bits(r.metrics) for r in fresh]


def test_an_fmi3_instance_reused_gives_the_numbers_of_a_new_one():
    exp = load_experiment(LQR)
    cache = PointCache()
    for seed in (2, 3, 2):
        with cache.plant(exp, "fmu3") as plant:
            reused = compute_metrics(run_experiment(exp, duration=1.0, seed=seed, backend="fmu3", plant=plant))
        new = compute_metrics(run_experiment(exp, duration=1.0, seed=seed, backend="fmu3"))
        assert bits(reused) == bits(new)
    assert cache.hits["plant"] == 2 and cache.misses["plant"] == 1
    assert plant[0].fmi3


def test_a_failing_run_drops_its_instance():
    exp = load_experiment(LQR)
    cache = PointCache()
    with pytest.raises(RuntimeError), cache.plant(exp) as plant:
        raise RuntimeError("the run failed")
    assert cache.plants == {}
    with cache.plant(exp) as again:
        assert again[0] is not plant[0]
    cache.close()
    assert cache.plants == {}


def test_an_edited_file_is_loaded_again(tmp_path):
    path = tmp_path / "lqr.toml"
    path.write_text(LQR.read_text())
    cache = PointCache()
    first = cache.experiment(str(path), ())
    assert cache.experiment(str(path), ()) is first
    path.write_text(LQR.read_text().replace("duration_s = 10.0", "duration_s = 4.0"))
    assert cache.experiment(str(path), ()).duration == 4.0


def test_pool_workers_give_afc_hil_runs_metrics_json(tmp_path):
    # One worker: the second point runs on the first one's FMU instance and experiment.
    tasks = [PointTask(point(LQR, seed, duration_s=2.0, index=i)) for i, seed in enumerate((11, 12))]
    results = []
    EXECUTORS.get("processes")(tasks, results.append, ExecutorOptions(workers=1))
    by_seed = {r.key: r for r in results}
    for task in tasks:
        out = tmp_path / str(task.point.seed)
        subprocess.run([AFC_HIL, "run", str(LQR), "--conditions", "implementation", "--duration", "2.0",
                        "--seed", str(task.point.seed), "--out", str(out)], check=True, capture_output=True)
        expected = json.loads((out / "metrics.json").read_text())
        got = by_seed[task.point.key]
        assert got.error == ""
        assert metrics_for_json(got.metrics) == expected


def test_dask_chunks_of_points_give_the_numbers_of_points_run_alone():
    from afc_hil.sweeps.executors import DASK_CHUNK, chunk_sizes

    tasks = [PointTask(point(LQR, seed, "bolts", index=i)) for i, seed in enumerate(range(20, 28))]
    assert chunk_sizes(len(tasks), 1, DASK_CHUNK) == [4, 2, 1, 1]  # tasks of several points first
    results = []
    EXECUTORS.get("dask")(tasks, results.append, ExecutorOptions(workers=1))
    got = {r.key: bits(r.metrics) for r in results}
    assert sorted(got) == sorted(t.point.key for t in tasks)
    assert got == {t.point.key: bits(run_point(t).metrics) for t in tasks}
    assert len({r.metrics["iae"] for r in results}) == len(tasks)


def test_the_fmu_is_located_once_per_cache(monkeypatch):
    """Locating the FMU hashes its sources (and builds it if stale): once per worker's cache, not per point."""
    import plant_emulators.fmu.locate as locate

    calls = []
    real = locate.fmu_path
    monkeypatch.setattr(locate, "fmu_path", lambda *a, **k: calls.append(a) or real(*a, **k))
    cache = PointCache()
    tasks = [PointTask(point(LQR, seed, duration_s=0.2), ()) for seed in (1, 2, 3)]
    assert all(run_point(t, cache).error == "" for t in tasks)
    assert len(calls) == 2, calls  # the key, and the plant made on the first point
    assert calls[0] == ("RotaryPendulum", 2)
    cache.close()
    run_point(tasks[0], cache)
    assert len(calls) == 4  # a closed cache locates it again


def test_chunks_shrink_to_single_points_at_the_end_and_cover_every_point():
    from afc_hil.sweeps.executors import DASK_CHUNK, POOL_CHUNK, _chunks, chunk_sizes

    for n, workers, most in ((200, 2, POOL_CHUNK), (200, 2, DASK_CHUNK), (7, 3, 8), (10_000, 2, 8), (1, 1, 4)):
        sizes = chunk_sizes(n, workers, most)
        assert sum(sizes) == n and max(sizes) <= most and min(sizes) >= 1
        assert sizes == sorted(sizes, reverse=True) and sizes[-1] == 1
    sizes = chunk_sizes(200, 2, DASK_CHUNK)
    assert sizes[:20] == [8] * 20 and len(sizes) == 31  # large tasks while much is left: 31 tasks, not 200
    tasks = list(range(23))
    assert [t for chunk in _chunks(tasks, chunk_sizes(23, 2, 4)) for t in chunk] == tasks
