"""Lockstep: the rig's side here and the controller's side in another process, joined by a pipe
that carries plain tuples, give the co-simulation's rows bit for bit."""

from __future__ import annotations

import multiprocessing

import pytest

from afc_hil.loop.rig import RigSide
from afc_hil.loop.rows import row_merger

from tick_peer import serve_controller
from tick_wiring import LOOPS, bits, direct_rows

DURATION = 2.0


def _plain(value) -> bool:
    if isinstance(value, tuple):
        return all(_plain(v) for v in value)
    return value is None or type(value) in (int, float, str)


def lockstep_rows(loop_name: str) -> list[tuple[float, tuple]]:
    loop = LOOPS[loop_name](DURATION)
    rig = RigSide.of(loop)
    rig.reset()
    merge = row_merger(loop.reference_output_index, loop.to_reference_units)
    ctx = multiprocessing.get_context("spawn")
    here, there = ctx.Pipe()
    peer = ctx.Process(target=serve_controller, args=(there, loop_name, DURATION), daemon=True)
    peer.start()
    out = []
    try:
        for k in range(loop.n_ticks):
            message = tuple(rig.measurement(k))
            assert _plain(message)
            here.send(message)
            k_back, command, record = here.recv()
            assert k_back == k and _plain((command, record))
            u_applied = rig.apply(k, command)
            out.append((k * loop.period_s, merge(rig.outputs, u_applied, record)))
            rig.step()
        here.send(None)
        peer.join(30)
    finally:
        if peer.is_alive():
            peer.kill()
    assert peer.exitcode == 0
    return out


@pytest.mark.parametrize("loop_name", ["pendulum_implementation", "pendulum_mixed"])
def test_controller_in_another_process_gives_the_direct_calls_rows_bit_for_bit(loop_name):
    over_the_pipe = lockstep_rows(loop_name)
    direct = direct_rows(LOOPS[loop_name](DURATION))
    assert len(over_the_pipe) == len(direct) == round(DURATION / 0.01)
    assert bits(over_the_pipe) == bits(direct)
    assert [rows[0] for _, rows in over_the_pipe] == [rows[0] for _, rows in direct]  # and exactly equal
