"""``afc-hil hil EXPERIMENT.toml``: the experiment on the emulated rig, over a bus, in real time.

Starts the rig node and the controller node as child processes (:mod:`afc_hil.rig.hil`), merges
their sessions into ``DIR/session.mcap`` (the usual channels plus ``/timing``, ``/can/rx``,
``/can/tx``), then writes ``metrics.json`` and the figure as ``afc-hil run`` does. Exit codes:
0 done, 2 a user's mistake, 3 the controller node stopped, 4 the rig node stopped, 130 Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rich.console import Console

from afc_hil.cli import COMMANDS, UserError
from afc_hil.commands.faults import add_fault_option, record_rig_faults, rig_faults
from afc_hil.commands.rig import (add_rearm_option, add_spec_arguments, add_start_timeout_option, safe_state_warning,
                                 waiting_note)
from afc_hil.commands.run import RUN_OUTPUTS, FreshFolder, _write_outputs, add_live_arguments, bench_errors, check_output_folder


@COMMANDS.register("hil")
def add_hil(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("hil", help="hardware in the loop: rig and controller as processes over CAN (or Modbus)")
    add_spec_arguments(p)
    p.add_argument("--lockstep", action="store_true", help="no wall clock: the rig steps when the command has come")
    p.add_argument("--out", type=Path, default=None, help="output folder (default runs/<name>-hil-<conditions>-<disturbance>)")
    p.add_argument("--max-overruns", type=int, default=5, help="consecutive overruns after the grace period that halt")
    p.add_argument("--watchdog-ticks", type=int, default=3,
                   help="ticks without a valid command, once the first has armed it, before the safe state")
    add_start_timeout_option(p)
    add_rearm_option(p)
    add_live_arguments(p)
    add_fault_option(p)
    p.set_defaults(func=hil_command)


def hil_command(args: argparse.Namespace) -> int:
    from afc_hil.experiment.loading import load_experiment
    from afc_hil.experiment.runner import prepared_run
    from afc_hil.rig.controller_node import ControllerConfig
    from afc_hil.rig.hil import EXIT_INTERRUPTED, HilPaths, NodeFailed, run_nodes
    from afc_hil.rig.link import LinkError
    from afc_hil.rig.merge import merge_sessions
    from afc_hil.rig.rig_node import RigConfig
    from afc_hil.rig.setup import check_fits_bus
    from afc_hil.commands.rig import _link, _spec, check_start_timeout
    from afc_hil.sessions.mcap_log import read_session
    from afc_hil.live.cosim import live_errors
    from afc_hil.live.hil_view import hil_live
    from afc_hil.sessions.out_lock import OutputLock

    console = Console()
    spec, link = _spec(args), _link(args)
    try:
        exp = load_experiment(args.experiment)
        out = args.out or Path("runs") / f"{exp.name}-hil-{args.conditions}-{args.disturbance}"
        check_output_folder(out, "--out")
        exp, spec = rig_faults(exp, args.fault, spec, out)
        with OutputLock(out, "--out") as lock, \
                prepared_run(exp, args.conditions, args.disturbance, args.duration, args.seed, args.backend) as (loop, meta):
            check_fits_bus(loop, spec)
            loop.controller.reset()
            FreshFolder(out, RUN_OUTPUTS, lock).start({}, {})
            paths = HilPaths(out)
            rig = RigConfig(lockstep=args.lockstep, watchdog_ticks=args.watchdog_ticks,
                            start_timeout_s=check_start_timeout(args), max_consecutive_overruns=args.max_overruns)
            restarts = restart_plan(exp.faults, loop, args)
            console.print(f"{exp.name}: {args.conditions}, {args.disturbance} on the {args.transport} link"
                          f"{', lockstep' if args.lockstep else ', real time'} ({loop.n_ticks} ticks of {loop.period_s:g} s)")
            failure = None
            with hil_live(args.live, loop, console.print) as live:
                try:
                    summaries = run_nodes(spec, link, rig, ControllerConfig(rearm=args.rearm), paths, restarts,
                                          loop.n_ticks * loop.period_s)
                except NodeFailed as exc:
                    failure, summaries = exc, {}
                except KeyboardInterrupt:
                    console.print("afc-hil: interrupted; merging what both nodes recorded")
                    failure = NodeFailed("hil", EXIT_INTERRUPTED, "interrupted")
                    summaries = {}
            if live is not None:
                console.print(live.summary())
            hil_meta = {**meta, "mode": "hil", "transport": args.transport, "lockstep": str(args.lockstep),
                        "node_summaries": json.dumps(summaries, sort_keys=True)}
            session = out / "session.mcap"
            controllers = paths.controller_sessions(wait_s=10.0 if restarts.controller else 0.0)
            if paths.session("rig").exists() and controllers:
                ticks = merge_sessions(paths.session("rig"), controllers, session, loop, hil_meta)
                console.print(f"merged {ticks} ticks into {session}"
                              + (f" from {len(controllers)} controller sessions" if len(controllers) > 1 else ""))
            if failure is not None:
                raise SystemExit(_fail(console, failure))
            data = read_session(session)
            happened = measured_restarts(exp.faults, summaries, loop.period_s)
            record_rig_faults(data, session, exp.faults, happened)  # the /faults channel (docs/faults.md)
            metrics, metrics_path, figure_path = _write_outputs(data, out)
    except (*bench_errors(), *live_errors(), LinkError) as exc:
        raise UserError(str(exc)) from exc
    from afc_hil.review.outputs import metrics_table

    console.print(metrics_table(metrics, data.metadata, f"{exp.name} (hil): {args.conditions}, {args.disturbance}"))
    for side, summary in summaries.items():
        console.print(f"{side}: {json.dumps(summary)}")
    rig_summary = summaries.get("rig", {})
    if note := waiting_note(rig_summary):
        console.print(note, highlight=False)
    if warning := safe_state_warning(rig_summary):
        console.print(f"[bold yellow]{warning}[/]", highlight=False)
    for path in (session, metrics_path, figure_path):
        console.print(f"wrote {path}")
    return 0


def restart_plan(faults, loop, args):
    """The run's process faults as tick windows, checked for this run (one line: UserError)."""
    from afc_hil.faults import FaultError
    from afc_hil.rig.can_link import CanLinks
    from afc_hil.rig.controller_node import ControllerConfig
    from afc_hil.rig.link import find_link
    from afc_hil.rig.restarts import RestartPlan, check_plan

    try:
        plan = RestartPlan.of(faults, loop.period_s)
        check_plan(plan, loop.n_ticks, loop.period_s, lockstep=args.lockstep,
                   power_cycles=isinstance(find_link(args.transport), CanLinks),
                   frame_timeout_s=ControllerConfig().frame_timeout_s)
    except FaultError as exc:
        raise UserError(str(exc)) from None
    return plan


def measured_restarts(faults, summaries: dict, period_s: float) -> dict[int, tuple[float, float]]:
    """Real time: the (start, end) ticks of each controller restart as the hil parent carried it
    out (the first tick at or after the kill, and after the new controller's start; end inf if
    none was started), by the fault's index in ``faults``; lockstep: {} (the windows' ticks)."""
    import math

    from afc_hil.faults.record import first_tick

    done = {r["start_s"]: r for r in summaries.get("controller_restarts", []) if "killed_s" in r}
    out = {}
    for i, fault in enumerate(faults):
        row = done.get(fault.start_s) if fault.kind == "controller_restart" else None
        if row is not None and row["killed_s"] is not None:
            end = math.inf if row["started_s"] is None else first_tick(row["started_s"], period_s)
            out[i] = (first_tick(row["killed_s"], period_s), end)
    return out


def _fail(console: Console, failure) -> int:
    print(f"afc-hil: error: {failure}", file=sys.stderr)
    return failure.code
