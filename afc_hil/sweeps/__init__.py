"""Sweeps: many runs of experiments over parameter axes and seeds, on local processes or Dask.

A sweep file (docs/sweeps.md) names experiment files, a condition and a disturbance, the
axes (parameter paths, :mod:`afc_hil.sweeps.paths`) and their values, the seeds per point,
and success rules (:mod:`afc_hil.sweeps.rules`). :func:`afc_hil.sweeps.spec.load_sweep`
validates it; :func:`afc_hil.sweeps.engine.run_sweep` runs it and writes its table;
:mod:`afc_hil.sweeps.figures` draws its maps. ``afc-hil sweep`` is the command.
"""
