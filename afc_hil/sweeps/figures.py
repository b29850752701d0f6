"""Figures of a sweep's table: success maps, metric heatmaps, one-axis lines with the seeds' spread.

* ``success_map.png``: per controller, the fraction of a point's seeds under which the
  sweep's success rule holds (a failed point counts as not holding), over the two map axes
  (one panel per controller; a cell per grid value, a dot per sample on random axes); for a
  one-axis sweep, one line per controller over the axis;
* ``heatmap_<metric>.png`` (two axes): the metric's mean over the seeds, per controller;
* ``line_<metric>.png`` (one axis): per controller the mean over the seeds, the band from
  the lowest to the highest seed, and each seed's value as a dot.

The map axes are ``[figures] axes``, else the sweep's axes when it has one or two; with more
axes and none named, no figure is drawn. Points whose other axes differ are pooled with
the seeds.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path

from afc_hil.sweeps.spec import Sweep


def map_axes(sweep: Sweep) -> tuple[str, ...]:
    """The axes the figures are drawn over (empty: none can be)."""
    if sweep.figures.axes:
        return sweep.figures.axes
    names = tuple(a.name for a in sweep.axes)
    return names if 1 <= len(names) <= 2 else ()


def cells(rows: Sequence[Mapping[str, object]], axes: Sequence[str]) -> dict[str, dict[tuple, list]]:
    """The rows by controller, then by the values of ``axes`` (each cell its rows in point order)."""
    out: dict[str, dict[tuple, list]] = defaultdict(lambda: defaultdict(list))
    for row in rows:
        out[row["controller"]][tuple(row[a] for a in axes)].append(row)
    return {c: dict(v) for c, v in out.items()}


def success_fraction(rows: Sequence[Mapping[str, object]], rule: str) -> float:
    """The fraction of ``rows`` whose rule holds (a failed point's null verdict does not)."""
    return sum(1 for r in rows if r.get(f"rule_{rule}") is True) / len(rows)


def draw_figures(sweep: Sweep, rows: Sequence[Mapping[str, object]], folder: Path) -> list[Path]:
    """Every figure of the sweep that its axes allow, written into ``folder``."""
    axes = map_axes(sweep)
    if not rows or not axes:
        return []
    import matplotlib

    matplotlib.use("Agg")
    folder.mkdir(parents=True, exist_ok=True)
    by_controller = cells(rows, axes)
    units = {a.name: a.unit for a in sweep.axes}
    written = []
    if sweep.success:
        written.append(success_map(rows, axes, units, sweep.success, folder / "success_map.png"))
    for metric in sweep.figures.metrics:
        if len(axes) == 2:
            fig = _heatmap_figure(by_controller, axes, units, metric)
            written.append(_save(fig, folder / f"heatmap_{metric}.png"))
        else:
            written.append(_save(_line_figure(by_controller, axes[0], units, metric), folder / f"line_{metric}.png"))
    return written


def success_map(rows: Sequence[Mapping[str, object]], axes: Sequence[str], units: Mapping[str, str], rule: str,
                path: Path) -> Path:
    """The success map of ``rows`` (each with ``controller``, the ``axes`` and ``rule_<rule>``)
    over one or two axes, written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    path.parent.mkdir(parents=True, exist_ok=True)
    return _save(_success_figure(cells(rows, axes), tuple(axes), units, rule), path)


def _label(axis: str, units: Mapping[str, str]) -> str:
    return f"{axis} ({units[axis]})" if units.get(axis) else axis


def _panels(n: int):
    import matplotlib.pyplot as plt

    cols = min(n, 4)
    rows = math.ceil(n / cols)
    fig, axs = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.2 * rows), squeeze=False, constrained_layout=True)
    for ax in axs.flat[n:]:
        ax.set_visible(False)
    return fig, list(axs.flat[:n])


def _grid(cell_map: Mapping[tuple, list], value) -> tuple[list, list, list[list[float]]]:
    """The distinct x and y values (sorted) and the matrix value(cell) (NaN where no cell)."""
    xs = sorted({k[0] for k in cell_map})
    ys = sorted({k[1] for k in cell_map})
    z = [[value(cell_map[(x, y)]) if (x, y) in cell_map else math.nan for x in xs] for y in ys]
    return xs, ys, z


def _regular(cell_map: Mapping[tuple, list]) -> bool:
    """Every (x, y) of the distinct values is a cell: a grid, not a random sample."""
    xs, ys = {k[0] for k in cell_map}, {k[1] for k in cell_map}
    return len(cell_map) == len(xs) * len(ys)


def _map_panel(ax, cell_map, axes, units, value, vmin, vmax, cmap, fmt: str):
    if _regular(cell_map):
        xs, ys, z = _grid(cell_map, value)
        image = ax.imshow(z, origin="lower", aspect="auto", vmin=vmin, vmax=vmax, cmap=cmap)
        ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs], rotation=90 if len(xs) > 6 else 0, fontsize=7)
        ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys], fontsize=7)
        if len(xs) * len(ys) <= 64:
            for j, row in enumerate(z):
                for i, v in enumerate(row):
                    if not math.isnan(v):
                        ax.text(i, j, format(v, fmt), ha="center", va="center", fontsize=6)
    else:
        keys = list(cell_map)
        image = ax.scatter([k[0] for k in keys], [k[1] for k in keys], c=[value(cell_map[k]) for k in keys],
                           vmin=vmin, vmax=vmax, cmap=cmap, s=25)
    ax.set_xlabel(_label(axes[0], units))
    ax.set_ylabel(_label(axes[1], units))
    return image


def _success_figure(by_controller, axes, units, rule: str):
    import matplotlib.pyplot as plt

    if len(axes) == 1:
        fig, ax = plt.subplots(figsize=(6, 3.6), constrained_layout=True)
        for controller, cell_map in sorted(by_controller.items()):
            xs = sorted(cell_map)
            ax.plot([x[0] for x in xs], [success_fraction(cell_map[x], rule) for x in xs], marker="o", label=controller)
        ax.set_xlabel(_label(axes[0], units))
        ax.set_ylabel(f"fraction of seeds: {rule}")
        ax.set_ylim(-0.05, 1.05)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        return fig
    fig, panels = _panels(len(by_controller))
    image = None
    for ax, (controller, cell_map) in zip(panels, sorted(by_controller.items())):
        image = _map_panel(ax, cell_map, axes, units, lambda rows: success_fraction(rows, rule), 0.0, 1.0, "RdYlGn", ".2f")
        ax.set_title(controller, fontsize=9)
    fig.colorbar(image, ax=panels, label=f"fraction of seeds: {rule}")
    return fig


def _mean(rows: Sequence[Mapping[str, object]], metric: str) -> float:
    values = [float(r[metric]) for r in rows if isinstance(r.get(metric), float) and not math.isnan(r[metric])]
    return sum(values) / len(values) if values else math.nan


def _heatmap_figure(by_controller, axes, units, metric: str):
    fig, panels = _panels(len(by_controller))
    means = [_mean(rows, metric) for cm in by_controller.values() for rows in cm.values()]
    finite = [m for m in means if not math.isnan(m)]
    lo, hi = (min(finite), max(finite)) if finite else (0.0, 1.0)
    image = None
    for ax, (controller, cell_map) in zip(panels, sorted(by_controller.items())):
        image = _map_panel(ax, cell_map, axes, units, lambda rows: _mean(rows, metric), lo, hi, "viridis", ".3g")
        ax.set_title(controller, fontsize=9)
    fig.colorbar(image, ax=panels, label=f"{metric} (mean over seeds)")
    return fig


def _line_figure(by_controller, axis: str, units, metric: str):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6), constrained_layout=True)
    for controller, cell_map in sorted(by_controller.items()):
        xs = sorted(cell_map)
        x = [k[0] for k in xs]
        seeds = [[float(r[metric]) for r in cell_map[k] if isinstance(r.get(metric), float)] for k in xs]
        finite = [[v for v in s if not math.isnan(v)] for s in seeds]
        line = ax.plot(x, [sum(s) / len(s) if s else math.nan for s in finite], marker="o", label=controller)[0]
        ax.fill_between(x, [min(s) if s else math.nan for s in finite], [max(s) if s else math.nan for s in finite],
                        color=line.get_color(), alpha=0.2)
        for xi, s in zip(x, finite):
            ax.scatter([xi] * len(s), s, color=line.get_color(), s=6)
    ax.set_xlabel(_label(axis, units))
    ax.set_ylabel(f"{metric} (mean, seed range)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return fig


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    from afc_hil.sessions.atomic import atomic_path

    try:
        with atomic_path(path) as temporary:
            fig.savefig(temporary, dpi=110, format=path.suffix.lstrip("."))
    finally:
        plt.close(fig)
    return path


__all__ = ["cells", "draw_figures", "map_axes", "success_fraction", "success_map"]
