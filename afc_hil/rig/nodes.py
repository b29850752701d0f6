"""Run one node (rig or controller) of a run: build its side from the experiment, open its link,
run, write its session. The ``afc-hil rig`` and ``afc-hil controller`` commands call these, and
so does :mod:`afc_hil.rig.hil` for the in-process ``virtual`` transport (two threads).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from afc_hil.faults.rig import arm_rig_link, faults_of_metadata
from afc_hil.loop.controller_side import ControllerSide
from afc_hil.loop.rig import RigSide
from afc_hil.rig.controller_node import ControllerConfig, ControllerNode
from afc_hil.rig.link import LinkError, find_link
from afc_hil.rig.node_sessions import ControllerSession, RigSession
from afc_hil.rig.restarts import RestartPlan
from afc_hil.rig.rig_node import RigConfig, RigNode
from afc_hil.rig.setup import RunSpec, node_loop


@dataclass(frozen=True)
class LinkSpec:
    """Which link and where: ``transport`` (slcan, socketcan, virtual, remote, modbus), the CAN
    channel (slcan: the pty path for the controller, an optional symlink for the rig), the Modbus
    port (0: any free one), CAN bus timing."""

    transport: str = "slcan"
    channel: str | None = None
    port: int = 0
    bus_timing: bool = False

    def rig(self, loop, plant: str):
        return self._open("rig", loop, plant)

    def controller(self, loop, plant: str):
        return self._open("controller", loop, plant)

    def _open(self, role: str, loop, plant: str):
        return find_link(self.transport).open(role, self, loop, plant)


def link_address(link) -> dict:
    """What the other node needs to join ``link``: the slcan pty path or the Modbus port."""
    bus = getattr(link, "bus", None)
    if hasattr(bus, "slave_path"):
        return {"channel": bus.slave_path}
    if hasattr(link, "port"):
        return {"port": link.port}
    return {}


@dataclass
class NodeHooks:
    """Where a node reports that its link is up (``ready(address)``) and learns when to start
    (``t0()`` -> monotonic ns or None); the node object is handed to ``started``."""

    ready: Callable[[dict], None] = lambda address: None
    t0: Callable[[], int | None] = lambda: None
    started: Callable[[object], None] = lambda node: None
    extra_metadata: dict = field(default_factory=dict)
    #: What a controller does at its ``exit_at_tick`` (lockstep controller_restart): a process
    #: SIGKILLs itself (``afc-hil controller``); a thread of this process just ends its node.
    die: Callable[[], None] = lambda: None
    #: The hil parent's live-view relay port (``afc-hil hil --live``; None: no live view).
    live_port: int | None = field(default_factory=lambda: _environment_live_port())


def _environment_live_port() -> int | None:
    from afc_hil.live.relay import relay_port_from_environment

    return relay_port_from_environment()


def _live_sender(node: str, hooks: NodeHooks):
    """The node's live relay (:class:`afc_hil.live.relay.RelaySender`) or None."""
    if hooks.live_port is None:
        return None
    from afc_hil.live.relay import RelaySender

    return RelaySender(node, hooks.live_port)


def run_rig(spec: RunSpec, link_spec: LinkSpec, config: RigConfig, session: Path, hooks: NodeHooks) -> dict:
    """The rig node from start to its session's end; returns a summary for the log.

    It says ready (``hooks.ready``) only when everything is set up (link, session, plant reset,
    real-time scheduling, writer thread): what is left is waiting for the start time and ticking.
    """
    with node_loop(spec) as (loop, meta):
        rig = RigSide.of(loop)
        safe = ControllerSide.of(loop).safe_command
        link = link_spec.rig(loop, meta["plant"])
        try:
            arm_rig_link(link, meta, loop.period_s)  # the run's bus faults (docs/faults.md)
            restarts = rig_restart_plan(link, meta, loop.period_s)  # and its process faults
            meta = {**meta, **hooks.extra_metadata, "node": "rig", "lockstep": str(config.lockstep),
                    "transport": link_spec.transport}
            live = _live_sender("rig", hooks)
            sink = RigSession(session, meta, loop, live)
            with _finishing(sink, live):
                node = RigNode(rig, link, loop.n_ticks, safe, config, sink, restarts=restarts)
                try:
                    node.prepare()
                    hooks.ready(link_address(link))
                    t0 = hooks.t0()
                    if hasattr(link, "wait_peer"):
                        link.wait_peer(30.0)
                    hooks.started(node)
                    ticks = node.run(t0)
                finally:
                    node.finish()
            return {**_live_summary(live), "ticks": ticks, "halted_at": node.halted_at, "watchdog_trips": node.watchdog.trips,
                    **node.safe_state_summary(),
                    "overruns": node.pacer.overruns, "missed": node.pacer.missed, "queue_drops": node.queue_drops,
                    "rejected_frames": link.rejected, "late_commands": node.late_commands,
                    **({"rig_restarts": node.reboots} if restarts.rig else {}),
                    "realtime": node.realtime_report.summary() if node.realtime_report else "lockstep: no pacing"}
        finally:
            link.close()


def rig_restart_plan(link, meta: dict, period_s: float) -> RestartPlan:
    """The run's process faults as tick windows; a rig restart needs a link that can power cycle
    (the CAN links; one line naming the transport otherwise)."""
    plan = RestartPlan.of(faults_of_metadata(meta), period_s)
    if plan.rig and not hasattr(link, "power_cycle"):
        raise LinkError(f"rig_restart needs a CAN link (its Join re-sends the calibration), not {type(link).__name__}")
    return plan


def run_controller(spec: RunSpec, link_spec: LinkSpec, config: ControllerConfig, session: Path,
                   hooks: NodeHooks) -> dict:
    """The controller node from start to its session's end; returns a summary for the log.

    It says ready (``hooks.ready``) from :meth:`ControllerNode.run`, once the controller is reset,
    its session open, real time set up and its writer running: just before it waits for the
    rig's first frame.
    """
    with node_loop(spec) as (loop, meta):
        side = ControllerSide.of(loop)
        link = link_spec.controller(loop, meta["plant"])
        try:
            meta = {**meta, **hooks.extra_metadata, "node": "controller", "transport": link_spec.transport}
            loop.controller.reset()
            live = _live_sender("controller", hooks)
            sink = ControllerSession(session, meta, loop, tuple(loop.controller.diagnostics()), live)
            with _finishing(sink, live):
                node = ControllerNode(side, link, loop.n_ticks, len(loop.sensors), config, sink,
                                      ready=lambda: hooks.ready({}), die=hooks.die)
                hooks.started(node)
                ticks = node.run()
            killed = {"killed_at_tick": node.killed_at} if node.killed_at is not None else {}
            return {**_live_summary(live), "ticks": ticks, "rejected_frames": link.rejected,
                    **({"joins": link.joins} if hasattr(link, "joins") else {}), **killed}
        finally:
            link.close()


@contextmanager
def _finishing(sink, live) -> Iterator[None]:
    """Close the node's session (and its live sender) however the run ends."""
    try:
        yield
    finally:
        sink.finish()
        if live is not None:
            live.close()


def _live_summary(live) -> dict:
    return live.summary() if live is not None else {}


def write_json(path: Path, value: dict) -> None:
    """Write ``value`` as JSON under a temporary name, then rename (a reader never sees half)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(value))
    tmp.replace(path)
