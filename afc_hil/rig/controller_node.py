"""The controller node: the controller side of the tick in its own process.

It waits for each Sensors frame, converts the raw readings with the instruments' own
conversions, computes, and sends the Command frame answering it::

    calibration = link.receive_calibration(...)     asks to join; the Join's power-on constants
    loop:
        k, readings = link.receive_measurement()   blocks for the next Sensors frame
        (a new Join's calibration: side.calibrate)  after the rig restarted
        command, record = side.control(k, readings)
        link.send_command(k, command, rearm)

A controller started mid-run (``controller_restart``) joins the same way: its link asks for a
Join (CAN: the boot-up frame) and takes k from it, so its first command carries the rig's tick
(docs/rig.md, "Rejoining"). It re-arms a tripped watchdog only with ``rearm``, as any controller.

Before it waits for the first frame it sets everything up (the controller reset, real-time
scheduling, the writer thread) and only then calls ``ready()``: the hil parent starts the rig's
clock from that, so the first Sensors frame finds a controller that answers at once.

It paces nothing itself: the rig's frames are its clock. Each tick's record (the controller's
part of the rows, when the frame came and the command left, the frames) goes to a writer thread
through a bounded queue, as on the rig.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from afc_hil.loop.controller_side import ControllerSide
from afc_hil.realtime import DropNewestQueue, realtime_setup
from afc_hil.realtime.stop_flag import StopFlag
from afc_hil.rig.writer_thread import WriterThread


@dataclass(frozen=True)
class ControllerConfig:
    """How the controller node waits and re-arms.

    Attributes
    ----------
    first_frame_timeout_s : float
        How long to wait for the rig's calibration and first frame.
    frame_timeout_s : float
        A gap between two Sensors frames longer than this ends the node (the rig stopped).
    rearm : bool
        Re-arm the rig's watchdog whenever its Status says tripped (off by default: a trip
        keeps the rig safe until someone decides otherwise; ``afc-hil hil --rearm``,
        ``afc-hil controller --rearm``).
    realtime : bool
        SCHED_FIFO and a pinned core for the node (off in lockstep).
    cpu : int or None
    exit_at_tick : int or None
        Lockstep ``controller_restart``: the node dies on this tick's Sensors frame without
        answering it, as a kill there would have it (``afc-hil hil`` sets it; None: never).
    """

    first_frame_timeout_s: float = 30.0
    frame_timeout_s: float = 2.0
    rearm: bool = False
    realtime: bool = True
    cpu: int | None = 0
    queue_size: int = 8192
    exit_at_tick: int | None = None


@dataclass
class ControllerTickRecord:
    """One tick as the controller saw it."""

    k: int
    record: tuple
    command: int | float
    received_ns: int
    sent_ns: int
    frames: list = field(default_factory=list)


class ControllerNode:
    """Runs ``side`` against ``link`` until the rig stops or ``n_ticks`` are done."""

    def __init__(self, side: ControllerSide, link, n_ticks: int, n_sensors: int, config: ControllerConfig, sink,
                 ready: Callable[[], None] = lambda: None, die: Callable[[], None] = lambda: None) -> None:
        self.side, self.link, self.n_ticks, self.n_sensors, self.config = side, link, n_ticks, n_sensors, config
        self.ready = ready
        self.die = die  # at exit_at_tick: a process kills itself (SIGKILL); a thread just ends
        #: The tick the node died at (exit_at_tick), or None.
        self.killed_at: int | None = None
        self.records = DropNewestQueue(config.queue_size)
        self.sink = sink
        self.realtime_report = None
        self._stop = StopFlag()  # a signal handler sets it: no lock (afc_hil/realtime/stop_flag.py)
        self.ticks = 0

    def stop(self) -> None:
        self._stop.set()

    def run(self) -> int:
        """Answer the rig's frames; returns the number of ticks answered."""
        side, link = self.side, self.link
        side.reset()
        if self.config.realtime:
            self.realtime_report = realtime_setup(cpu=self.config.cpu)
            sys.setswitchinterval(0.0002)
        writer = WriterThread(self.records, self.sink, "controller-writer")
        writer.start(self.realtime_report)
        try:
            self.ready()  # everything is set up: what is left is waiting for the rig's frames
            side.calibrate(link.receive_calibration(self.n_sensors, self.config.first_frame_timeout_s))
            take_calibration = getattr(link, "take_calibration", lambda: None)  # CAN: a link the rig re-joins
            timeout = self.config.first_frame_timeout_s
            while not self._stop.is_set() and self.ticks < self.n_ticks:
                got = link.receive_measurement(timeout)
                if got is None:
                    break
                received = time.monotonic_ns()
                timeout = self.config.frame_timeout_s
                k, readings = got
                if self.config.exit_at_tick is not None and k >= self.config.exit_at_tick:
                    self.killed_at = k
                    self.die()
                    break
                if (calibration := take_calibration()) is not None:  # a Join after the rig restarted
                    side.calibrate(calibration)
                command, record = side.control(k, readings)
                rearm = self.config.rearm and link.status.get("watchdog", 0) == 1
                link.send_command(k, command, rearm)
                self.records.put(ControllerTickRecord(k, record, command, received, time.monotonic_ns(), link.take_frames()))
                self.ticks = k + 1
        finally:
            writer.stop()
        return self.ticks
