"""The rig node: the rig side of the tick in its own process, paced by the wall clock or in lockstep.

One tick k::

    wait for the deadline t0 + k·T            (real time; lockstep: no clock)
    readings = rig.measure(k)                 events, y, raw readings
    tick 0 (and after a restart, or a         send the Join and the calibration frames
      controller's boot-up)
    send the Sensors frame
    wait for the Command answering it         until t0 + k·T + window (real time);
                                              until it comes (lockstep)
    raw = watchdog.decide(command)            waiting (safe) until the first command arms it;
                                              safe after 3 ticks without one once armed
    u_applied = rig.apply(k, raw); rig.step() the plant over [kT, (k+1)T]
    send the Status frame; hand the tick's record to the writer thread

A rig restart (``rig_restart``, :mod:`afc_hil.rig.restarts`) replaces the ticks of its window by
ticks of a rebooting rig: the plant measured and stepped with the safe command (the amplifier
off), nothing sent or taken, mode ``rebooting``; the first tick after it powers the interface
on again (a fresh link codec, the watchdog unarmed, the encoders' counters restarted if their
counts are lost) and opens with a Join, as tick 0 does.

Everything is set up (:meth:`RigNode.prepare`: the plant reset, real-time scheduling, the writer
thread) before the node says it is ready. Until the controller's first valid command the rig is
in mode ``waiting`` (safe command, not a trip); no command within ``start_timeout_s`` of the
start is a :class:`LinkError` naming the controller node.

The real-time thread never writes a file: each tick's record goes into a bounded
:class:`~afc_hil.realtime.DropNewestQueue` (a full queue drops the record and counts it), and a
writer thread, one real-time priority below the tick, drains it into the node's MCAP session.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

from afc_hil.faults.rig import lockstep_losses
from afc_hil.loop.rig import RigSide
from afc_hil.realtime import DropNewestQueue, Pacer, PacerConfig, collect_if_idle, realtime_setup
from afc_hil.realtime.stop_flag import StopFlag
from afc_hil.rig.link import (MODE_HALTED, MODE_REBOOTING, MODE_RUN, MODE_SAFE, MODE_WAITING, LinkError, ReceivedCommand,
                              RigStatus)
from afc_hil.rig.restarts import DownWindow, RestartPlan
from afc_hil.rig.watchdog import WATCHDOG_TICKS, Watchdog
from afc_hil.rig.writer_thread import WriterThread

#: Fault codes in the Status frame.
FAULT_NONE, FAULT_OVERRUNS = 0, 1


@dataclass(frozen=True)
class RigConfig:
    """How the rig node paces and guards its tick.

    Attributes
    ----------
    lockstep : bool
        No wall clock: the rig steps only when the command for the current tick has arrived.
    command_window : float
        Fraction of the period the rig waits for tick k's command before it holds the last one
        (real time): 0.5 [proposed]; the command is applied over the whole period, as the 1997
        implementations' computation delay was negligible next to T.
    lockstep_timeout_s : float
        Lockstep: how long a missing command may take before the run stops with an error.
    watchdog_ticks : int
        Ticks without a valid command before the safe state (3, the rig issue), counted from the
        first valid command (the watchdog arms there); also the codec's alive window.
    start_timeout_s : float
        Real time: how long after the start the controller's first valid command may take before
        the run stops with an error naming the controller node (10 s [proposed]: far above a
        loaded machine's ~0.5 s, far below a forgotten controller).
    grace_ticks, max_consecutive_overruns : int
        Overruns at start are counted, not acted on; after the grace period, this many in a
        row halt the rig (safe command, mode halted).
    cpu : int or None
        Core to pin the tick to (None: the last core).
    """

    lockstep: bool = False
    command_window: float = 0.5
    lockstep_timeout_s: float = 30.0
    watchdog_ticks: int = WATCHDOG_TICKS
    start_timeout_s: float = 10.0
    grace_ticks: int = 100
    max_consecutive_overruns: int = 5
    cpu: int | None = None
    queue_size: int = 8192


@dataclass
class RigTickRecord:
    """One tick as the rig saw it (a plain record for the writer thread)."""

    k: int
    y: tuple
    command: int | float
    u_applied: float
    watchdog_tripped: bool
    mode: int
    command_arrived: bool
    timing: tuple
    latency_ns: int
    frames: list = field(default_factory=list)


class RigNode:
    """Runs ``rig`` for ``n_ticks`` over ``link`` and hands every tick to ``sink(record)`` from a
    writer thread. ``safe_command`` is the controller's safe output as a raw command."""

    def __init__(self, rig: RigSide, link, n_ticks: int, safe_command: int | float, config: RigConfig,
                 sink, t0_ns: int | None = None, restarts: RestartPlan = RestartPlan()) -> None:
        self.rig, self.link, self.n_ticks, self.config = rig, link, n_ticks, config
        self.restarts = restarts
        #: The tick the rig's interface last came up (0; the first tick after a restart).
        self.booted_at = 0
        self.reboots = 0
        self.watchdog = Watchdog(safe_command, config.watchdog_ticks)
        self.pacer = Pacer(PacerConfig(period_s=rig.period_s, grace_ticks=config.grace_ticks,
                                       max_consecutive_overruns=config.max_consecutive_overruns))
        self.records = DropNewestQueue(config.queue_size)
        self.sink = sink
        self.t0_ns = t0_ns
        self.halted_at: int | None = None
        self.realtime_report = None
        self._stop = StopFlag()  # a signal handler sets it: no lock (afc_hil/realtime/stop_flag.py)
        self._late_commands = 0
        self._losses = lockstep_losses(link) if config.lockstep else None  # bus faults only (docs/faults.md)
        self._writer: WriterThread | None = None
        #: The tick of the first valid command (the watchdog armed), of the first trip, and the
        #: ticks spent tripped after arming (None, None, 0 when none).
        self.armed_at: int | None = None
        self.first_trip_at: int | None = None
        self.safe_ticks = 0
        set_window = getattr(link, "set_alive_window", None)
        if set_window is not None:  # N < watchdog_ticks lost frames cost only themselves
            set_window(config.watchdog_ticks)

    def stop(self) -> None:
        """Ask the loop to end after the current tick (a signal handler may call it)."""
        self._stop.set()

    def prepare(self) -> None:
        """Everything before the first tick: the plant reset, real-time scheduling, the writer."""
        if self._writer is not None:
            return
        self.rig.reset()
        if self.restarts.rig:  # a CAN link's codecs for the restarts, loaded now rather than in a tick
            self.link.prepare_power_cycles(len(self.restarts.rig))
        self._writer = WriterThread(self.records, self.sink, "rig-writer")
        if not self.config.lockstep:
            self.realtime_report = realtime_setup(cpu=self.config.cpu)
            sys.setswitchinterval(0.0002)  # the writer thread gives the GIL back within 0.2 ms
        self._writer.start(self.realtime_report)

    def run(self, t0_ns: int | None = None) -> int:
        """Run the ticks from ``t0_ns`` (default: the one given at construction); returns the
        number run. Raises :class:`LinkError` in lockstep when the controller does not answer, and
        in real time when its first command does not come within ``start_timeout_s``."""
        self.prepare()
        self.pacer.start(self.t0_ns if t0_ns is None else t0_ns)
        k = 0
        try:
            for k in range(self.n_ticks):
                if self._stop.is_set():
                    break
                self._tick(k)
                if self.pacer.halt is not None and self.halted_at is None:
                    self.halted_at = k
            else:
                k = self.n_ticks
                self._check_started(k - 1, at_end=True)
        finally:
            self.finish()
        return k

    def finish(self) -> None:
        """Drain and stop the writer thread (if :meth:`prepare` started it); safe to call twice."""
        if self._writer is not None:
            self._writer.stop()

    def _tick(self, k: int) -> None:
        rig, link, pacer = self.rig, self.link, self.pacer
        if not self.config.lockstep:
            pacer.wait(k)
        if self.restarts.rig and self._rebooting(k):
            return
        readings = rig.measure(k)
        if self._join_due(k):
            self._send_join(k)
        link.send_measurement(k, readings)
        sent_ns = time.monotonic_ns()
        command = self._command_for(k)
        raw, mode = self._decide(k, command)
        u_applied = rig.apply(k, raw)
        rig.step()
        timing = pacer.finish(k) if not self.config.lockstep else (k, 0, 0, 0, 0, 0)
        link.send_status(self._status(mode))
        latency = command.received_ns - sent_ns if command else -1
        self.records.put(RigTickRecord(k, rig.outputs, raw, u_applied, self.watchdog.tripped, mode, command is not None,
                                       tuple(timing), latency, link.take_frames()))
        if not self.config.lockstep:
            collect_if_idle(pacer, budget_s=0.002)
            self._check_started(k)

    def _rebooting(self, k: int) -> bool:
        """A rig restart: tick ``k`` run as a rebooting rig's (True), or the interface powered on
        at the restart's end (then the tick goes on as usual, False)."""
        down = self.restarts.rig_down(k)
        if down is not None:
            self._down_tick(k, down)
            return True
        back = self.restarts.rig_back(k)
        if back is not None:
            self._power_on(k, back)
        return False

    def _down_tick(self, k: int, window: DownWindow) -> None:
        """The electronics are off: the plant measured (its events) and stepped with the safe
        command; nothing sent, nothing taken."""
        rig, safe = self.rig, self.watchdog.safe_command
        rig.measure(k)
        u_applied = rig.apply(k, safe)
        rig.step()
        timing = self.pacer.finish(k) if not self.config.lockstep else (k, 0, 0, 0, 0, 0)
        if self.armed_at is not None:
            self.safe_ticks += 1
        self.records.put(RigTickRecord(k, rig.outputs, safe, u_applied, False, MODE_REBOOTING, False, tuple(timing), -1,
                                       self.link.take_frames()))

    def _power_on(self, k: int, window: DownWindow) -> None:
        """The interface is back at tick ``k``: counters (if lost), link, watchdog as at power-on."""
        if window.counts_lost:
            self.rig.power_cycle()
        self.link.power_cycle(k)  # a CAN link (afc_hil.rig.nodes.rig_restart_plan refuses others)
        self.watchdog.power_cycle()
        self.booted_at = k
        self.reboots += 1

    def _join_due(self, k: int) -> bool:
        """Open tick ``k`` with a Join: at power-on, and when a controller asked to join (in
        lockstep only at a controller restart's end, where the rig waits for the new one)."""
        if k == self.booted_at:
            return True
        join_due = getattr(self.link, "join_due", None)
        if join_due is None:
            return False
        if self.config.lockstep and self.restarts.controller_back(k):
            self.link.wait_join(self.config.lockstep_timeout_s)
            return True
        if self.config.lockstep and self.restarts.controller_down(k):
            return False
        return join_due()

    def _send_join(self, k: int) -> None:
        send_join = getattr(self.link, "send_join", None)
        if send_join is not None:
            send_join(k, self.rig.calibration(), self._status(self._mode()))
        else:  # a link whose calibration stays readable (Modbus registers): once
            self.link.send_calibration(self.rig.calibration())

    def _mode(self) -> int:
        """The mode the rig is in before this tick's command is decided."""
        wd = self.watchdog
        if self.halted_at is not None:
            return MODE_HALTED
        return MODE_WAITING if not wd.armed else MODE_SAFE if wd.tripped else MODE_RUN

    def _status(self, mode: int) -> RigStatus:
        return RigStatus(mode, self.watchdog.tripped, FAULT_OVERRUNS if self.halted_at is not None else FAULT_NONE,
                         self.pacer.overruns, self.link.rejected)

    def _decide(self, k: int, command: ReceivedCommand | None) -> tuple[int | float, int]:
        """The raw command and the mode of tick k; the arming and trip ticks as they happen."""
        wd = self.watchdog
        if self.halted_at is not None:
            return wd.safe_command, MODE_HALTED
        raw = wd.decide(command.value if command else None, bool(command and command.rearm))
        if wd.armed and self.armed_at is None:
            self.armed_at = k
        if self.armed_at is not None and wd.safe:  # tripped, or unarmed again after a rig restart
            self.safe_ticks += 1
        if wd.tripped and self.first_trip_at is None:
            self.first_trip_at = k
        return raw, MODE_WAITING if not wd.armed else MODE_SAFE if wd.tripped else MODE_RUN

    def _check_started(self, k: int, at_end: bool = False) -> None:
        """Real time: stop with an error when the controller's first command is overdue (or the
        run ended, shorter than the start timeout, without one)."""
        if self.config.lockstep or self.watchdog.armed or (at_end and self.armed_at is not None):
            return
        since = k + 1 - self.booted_at
        if at_end or since * self.rig.period_s >= self.config.start_timeout_s:
            start = "the start" if not self.booted_at else f"the rig's restart at tick {self.booted_at}"
            when = (f"in the whole run ({k + 1} ticks)" if at_end else
                    f"within {self.config.start_timeout_s:g} s of {start} ({since} ticks)")
            raise LinkError(f"no valid command from the controller node {when}; the rig stayed in the safe state, "
                            "waiting: is the controller node running on this bus?")

    def safe_state_summary(self) -> dict:
        """The safe state after arming: ticks, seconds, the first trip's tick and time; the arming tick."""
        dt = self.rig.period_s
        return {"armed_at_tick": self.armed_at, "safe_ticks_after_arming": self.safe_ticks,
                "safe_s_after_arming": round(self.safe_ticks * dt, 9), "first_trip_tick": self.first_trip_at,
                "first_trip_s": None if self.first_trip_at is None else round(self.first_trip_at * dt, 9)}

    def _command_for(self, k: int) -> ReceivedCommand | None:
        """The valid command answering tick k's Sensors frame, waited for as the mode says."""
        want = k % self.link.tick_modulus
        if self.config.lockstep and self.restarts.controller_down(k):
            self.link.poll_commands()  # the controller is down: nothing answers this tick
            return None
        if self.config.lockstep:
            deadline = time.monotonic() + self.config.lockstep_timeout_s
            lost = self._losses() if self._losses is not None else None
        else:
            deadline_ns = self.pacer.deadline_ns(k) + int(self.config.command_window * self.rig.period_s * 1e9)
            deadline = deadline_ns / 1e9
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                if self.config.lockstep:
                    raise LinkError(f"lockstep: no command for tick {k} within {self.config.lockstep_timeout_s:g} s "
                                    "(the controller node stopped or is stuck)")
                return None
            for command in self.link.wait_command(min(left, 0.05)):
                if command.tick == want:
                    return command
                self._late_commands += 1
            if self._losses is not None and self._losses() != lost:
                return None  # lockstep under a bus fault: this tick's command was lost on the bus

    @property
    def queue_drops(self) -> int:
        return self.records.dropped

    @property
    def late_commands(self) -> int:
        return self._late_commands
