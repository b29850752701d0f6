"""Where a tick's rows are assembled: from the rig's record and the controller's record.

The observers get one row per channel per tick, in :func:`~afc_hil.loop.wiring.channel_fields`
order::

    /plant/state            y                                  rig
    /sensors                the converted sensor values        controller
    /reference              value, rate, accel                 controller
                            y = to_reference_units(y[i_ref]),  merged from the rig's y
                            error = value − y
    /control                u, mode                            controller
                            u_applied                          rig
                            (several inputs: u.<input> each, u_applied.<input> each, mode)
    /controller/diagnostics the controller's diagnostics       controller

So each side records its own part (a rig process: ``(k, y, u_applied)``; a controller process:
``(k, ControllerRecord)``) and :func:`row_merger` rebuilds the rows, tick by tick, the same
function co-simulation calls in its tick.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

#: The controller's part of tick k: (sensor values, (value, rate, accel), u, mode, diagnostics row);
#: u is a tuple in input order for a plant with several inputs.
ControllerRecord = tuple[tuple[float, ...], Sequence[float], float | tuple[float, ...], str, tuple[float, ...]]

#: The rows of one tick, one tuple per channel.
Rows = tuple[tuple, tuple, tuple, tuple, tuple]


def row_merger(reference_output_index: int, to_reference_units: Callable[[float], float],
               several_inputs: bool = False) -> Callable[[Sequence[float], float, ControllerRecord], Rows]:
    """``(y, u_applied, controller_record) -> rows`` of one tick.

    Parameters
    ----------
    reference_output_index : int
        The plant output the reference tracks (``Loop.reference_output_index``).
    to_reference_units : callable
        True output -> the reference's units (``Loop.to_reference_units``).
    several_inputs : bool
        u and u_applied are tuples in input order (a plant with several inputs).
    """
    ref_idx, to_units = reference_output_index, to_reference_units
    if several_inputs:
        def rows_of_inputs(y: Sequence[float], u_applied: tuple, record: ControllerRecord) -> Rows:
            sensors, (r_value, r_rate, r_accel), u, mode, diag = record
            y_ref = to_units(y[ref_idx])
            return (y if type(y) is tuple else tuple(y), sensors,
                    (r_value, r_rate, r_accel, y_ref, r_value - y_ref), (*u, *u_applied, mode), diag)

        return rows_of_inputs

    def rows(y: Sequence[float], u_applied: float, record: ControllerRecord) -> Rows:
        sensors, (r_value, r_rate, r_accel), u, mode, diag = record
        y_ref = to_units(y[ref_idx])
        return (y if type(y) is tuple else tuple(y), sensors,
                (r_value, r_rate, r_accel, y_ref, r_value - y_ref), (u, u_applied, mode), diag)

    return rows
