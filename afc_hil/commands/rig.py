"""``afc-hil rig`` and ``afc-hil controller``: one node of a hardware-in-the-loop run each.

``afc-hil hil`` starts both; they can also be started by hand, e.g. the rig on one machine with
a real USB-CAN adapter's ``socketcan`` interface and the controller on another (docs/rig.md).
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import signal
import sys
import time
from pathlib import Path

from afc_hil.cli import COMMANDS, UserError
from afc_hil.commands.faults import add_fault_option, node_spec
from afc_hil.commands.run import CONDITIONS

_PR_SET_PDEATHSIG = 1


def add_spec_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments every node and ``hil`` share: the experiment, conditions, overrides, transport."""
    p.add_argument("experiment", type=Path, help="experiment file (TOML)")
    p.add_argument("--conditions", choices=CONDITIONS, default="implementation")
    p.add_argument("--disturbance", default="nominal")
    p.add_argument("--duration", type=float, default=None, help="experiment time in s (default: the file's)")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--backend", default=None, help="plant back end (default: the file's)")
    p.add_argument("--transport", default="slcan",
                   help="slcan (default), socketcan, virtual, remote, modbus: any registered rig link")
    p.add_argument("--channel", default=None, help="CAN channel: the slcan pty (controller), vcan0 (socketcan), ...")
    p.add_argument("--port", type=int, default=0, help="Modbus TCP port on 127.0.0.1 (0: any free one)")
    p.add_argument("--bus-timing", action="store_true", help="delay frames by their transmission time at 500 kbit/s")


def _node_arguments(p: argparse.ArgumentParser) -> None:
    add_spec_arguments(p)
    p.add_argument("--session", type=Path, required=True, help="this node's MCAP session file")
    p.add_argument("--ready-file", type=Path, default=None, help="write the link's address here when it is up")
    p.add_argument("--summary-file", type=Path, default=None, help="write the node's summary (JSON) here at the end")
    p.add_argument("--parent-pid", type=int, default=None, help="die with this process (set by afc-hil hil)")
    p.add_argument("--live-relay", type=int, default=None, metavar="PORT",
                   help="send each tick to the live view of afc-hil hil --live on 127.0.0.1:PORT "
                        "(default: $AFC_HIL_LIVE_RELAY, set by afc-hil hil --live)")


@COMMANDS.register("rig")
def add_rig(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("rig", help="the emulated rig as a node: plant, instruments, watchdog, paced in real time")
    _node_arguments(p)
    p.add_argument("--lockstep", action="store_true", help="no wall clock: step when the tick's command has come")
    p.add_argument("--t0-from-stdin", action="store_true", help="read the start time (monotonic ns) from stdin")
    p.add_argument("--start-delay", type=float, default=3.0, help="without --t0-from-stdin: start this many s after start-up")
    p.add_argument("--watchdog-ticks", type=int, default=3,
                   help="ticks without a valid command, once the first has armed it, before the safe state")
    add_start_timeout_option(p)
    p.add_argument("--max-overruns", type=int, default=5, help="consecutive overruns after the grace period that halt")
    add_fault_option(p)
    p.set_defaults(func=rig_command)


def add_start_timeout_option(p: argparse.ArgumentParser) -> None:
    """``--start-timeout``: how long the rig waits, safe, for the controller's first command."""
    p.add_argument("--start-timeout", type=float, default=10.0, metavar="S",
                   help="real time: stop with an error if the controller's first valid command has not come "
                        "this many s after the start (the rig waits in the safe state until it does; default 10)")


def add_rearm_option(p: argparse.ArgumentParser) -> None:
    """``--rearm``: the controller re-arms the rig's watchdog whenever its Status says tripped."""
    p.add_argument("--rearm", action="store_true",
                   help="re-arm the rig's watchdog whenever it has tripped (default: a trip keeps the rig safe "
                        "to the end of the run)")


def waiting_note(summary: dict) -> str | None:
    """A note when the controller's first command came after tick 0 (the rig waited, safe), or None."""
    armed = summary.get("armed_at_tick")
    if not armed:
        return None
    return (f"note: the rig waited {armed} ticks in the safe state for the controller's first command "
            "(its watchdog armed there)")


def safe_state_warning(summary: dict) -> str | None:
    """The warning line for a rig that spent time in the safe state after arming, or None."""
    ticks = summary.get("safe_ticks_after_arming") or 0
    if not ticks:
        return None
    why = []
    if summary.get("first_trip_tick") is not None:
        why.append(f"first trip at tick {summary.get('first_trip_tick')} (t = {summary.get('first_trip_s'):g} s), "
                   f"{summary.get('watchdog_trips')} trip(s)")
    if summary.get("rig_restarts"):
        why.append(f"{summary['rig_restarts']} rig restart(s)")
    return (f"warning: the rig was in the safe state for {ticks} of {summary.get('ticks')} ticks "
            f"({summary.get('safe_s_after_arming'):g} s) after its watchdog armed at tick {summary.get('armed_at_tick')}; "
            f"{', '.join(why)}: the controller did not control the plant then")


@COMMANDS.register("controller")
def add_controller(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("controller", help="the controller as a node: waits for each sensor frame, sends the command")
    _node_arguments(p)
    p.add_argument("--realtime", action="store_true", help="SCHED_FIFO on its own core")
    add_rearm_option(p)
    p.add_argument("--exit-at-tick", type=int, default=None, metavar="K",
                   help="die (SIGKILL) on tick K's sensor frame without answering it: a lockstep controller_restart "
                        "(set by afc-hil hil)")
    p.set_defaults(func=controller_command)


def _spec(args):
    from afc_hil.rig.setup import RunSpec

    return RunSpec(args.experiment, args.conditions, args.disturbance, args.duration, args.seed, args.backend)


def _link(args):
    from afc_hil.registry import UnknownNameError
    from afc_hil.rig.link import find_link
    from afc_hil.rig.nodes import LinkSpec

    try:
        find_link(args.transport)
    except UnknownNameError as exc:
        raise UserError(f"--transport: {exc}") from None
    return LinkSpec(args.transport, args.channel, args.port, args.bus_timing)


def _die_with_parent(parent: int | None) -> None:
    if parent is None:
        return
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the prctl
        sys.exit(1)


def _hooks(args, t0):
    from afc_hil.rig.nodes import NodeHooks, write_json

    def ready(address: dict) -> None:
        if args.ready_file is not None:
            write_json(args.ready_file, address)
        else:
            print(f"link ready: {json.dumps(address)}", flush=True)

    def started(node) -> None:
        signal.signal(signal.SIGTERM, lambda *_: node.stop())
        signal.signal(signal.SIGINT, lambda *_: node.stop())

    def die() -> None:  # a lockstep controller_restart's kill, at its tick
        os.kill(os.getpid(), signal.SIGKILL)

    live = {} if getattr(args, "live_relay", None) is None else {"live_port": args.live_relay}
    return NodeHooks(ready=ready, t0=t0, started=started, die=die, **live)


def _node_errors():
    from afc_hil.commands.run import bench_errors
    from afc_hil.rig.link import LinkError

    return (*bench_errors(), LinkError)


def _session_lock(args):
    """The node's lock on its session file's name (two nodes may share a folder, not a file)."""
    from afc_hil.sessions.out_lock import OutputLock

    return OutputLock(args.session.parent, "--session", args.session.name)


def _finish(args, summary: dict) -> int:
    from afc_hil.rig.nodes import write_json

    if args.summary_file is not None:
        write_json(args.summary_file, summary)
    print(json.dumps(summary), flush=True)
    return 0


def rig_command(args: argparse.Namespace) -> int:
    from afc_hil.rig.nodes import run_rig
    from afc_hil.rig.rig_node import RigConfig

    _die_with_parent(args.parent_pid)

    def t0() -> int | None:
        if args.t0_from_stdin:
            line = sys.stdin.readline()
            if not line.strip():
                raise UserError("rig: no start time on stdin (the hil parent went away)")
            return int(line)
        return time.monotonic_ns() + int(args.start_delay * 1e9)

    config = RigConfig(lockstep=args.lockstep, watchdog_ticks=args.watchdog_ticks, start_timeout_s=check_start_timeout(args),
                       max_consecutive_overruns=args.max_overruns, cpu=None)
    try:
        with _session_lock(args):
            summary = run_rig(node_spec(_spec(args), args.fault, args.session.parent), _link(args), config, args.session,
                          _hooks(args, t0))
    except _node_errors() as exc:
        raise UserError(f"rig: {exc}") from exc
    for line in (waiting_note(summary), safe_state_warning(summary)):
        if line:
            print(line, file=sys.stderr, flush=True)
    return _finish(args, summary)


def check_start_timeout(args) -> float:
    """``--start-timeout`` in s, > 0, or a UserError naming it."""
    if not args.start_timeout > 0:
        raise UserError(f"--start-timeout must be > 0 s, got {args.start_timeout:g}")
    return args.start_timeout


def controller_command(args: argparse.Namespace) -> int:
    from afc_hil.rig.controller_node import ControllerConfig
    from afc_hil.rig.nodes import run_controller

    _die_with_parent(args.parent_pid)
    if args.transport == "slcan" and not args.channel:
        raise UserError("controller: --channel is the rig's slcan pty (the rig prints it when its link is up)")
    if args.exit_at_tick is not None and args.exit_at_tick < 0:
        raise UserError(f"--exit-at-tick must be a tick >= 0, got {args.exit_at_tick}")
    config = ControllerConfig(rearm=args.rearm, realtime=args.realtime, cpu=0, exit_at_tick=args.exit_at_tick)
    try:
        with _session_lock(args):
            summary = run_controller(_spec(args), _link(args), config, args.session, _hooks(args, lambda: None))
    except _node_errors() as exc:
        raise UserError(f"controller: {exc}") from exc
    return _finish(args, summary)
