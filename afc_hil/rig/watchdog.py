"""The rig's command watchdog: it arms at the controller's first valid command; after that, no
valid command for ``limit_ticks`` ticks in a row puts the actuator in its safe state, and only an
explicit re-arm from the controller takes it out.

Per tick, after the command window (:meth:`Watchdog.decide`)::

    not armed, no command          ->  waiting: apply the safe command (nothing has come yet)
    not armed, a command           ->  armed from this tick on; apply it
    command for this tick arrived  ->  missing = 0; a re-arm flag clears a trip
    no command                     ->  missing += 1; missing >= limit_ticks trips the watchdog
    tripped                        ->  apply the safe command (the controller's safe_output)
    not tripped, no command        ->  hold the last command (the DAC holds its output)

Waiting is not a trip: a controller that is slow to start (loading, its session, its real-time
setup) leaves the rig safe in its own recorded mode until its first command, and the rig node
gives up with an error after its start timeout (:class:`afc_hil.rig.rig_node.RigConfig`).
"""

from __future__ import annotations

from dataclasses import dataclass

#: Ticks without a valid command before the actuator goes safe [source: the rig issue].
WATCHDOG_TICKS = 3


@dataclass
class Watchdog:
    """State of the watchdog; ``safe_command`` is the raw command of the controller's safe output.

    Attributes
    ----------
    limit_ticks : int
        Ticks in a row without a valid command that trip it (>= 1), counted once armed.
    safe_command : int or float
        What the actuator gets while waiting or tripped.
    armed : bool
        A valid command has come (the watchdog counts from then on).
    missing, tripped, trips, last_command
        The state: ticks in a row without a command, the trip, the trips so far, the command held.
    """

    safe_command: int | float
    limit_ticks: int = WATCHDOG_TICKS
    armed: bool = False
    missing: int = 0
    tripped: bool = False
    trips: int = 0
    last_command: int | float | None = None

    def __post_init__(self) -> None:
        if self.limit_ticks < 1:
            raise ValueError(f"watchdog limit_ticks must be >= 1, got {self.limit_ticks}")
        if self.last_command is None:
            self.last_command = self.safe_command

    def power_cycle(self) -> None:
        """The rig's electronics rebooted: unarmed, not tripped, nothing held, as at power-on
        (``trips`` is the bench's count over the run and is kept)."""
        self.armed, self.missing, self.tripped, self.last_command = False, 0, False, self.safe_command

    @property
    def safe(self) -> bool:
        """The actuator gets the safe command this tick (waiting or tripped)."""
        return self.tripped or not self.armed

    def decide(self, command: int | float | None, rearm: bool = False) -> int | float:
        """The raw command to apply this tick, given the valid command that arrived for it (or None)."""
        if command is not None:
            self.armed = True
            self.missing = 0
            if rearm:
                self.tripped = False
            self.last_command = command
        elif self.armed:
            self.missing += 1
            if self.missing >= self.limit_ticks and not self.tripped:
                self.tripped = True
                self.trips += 1
        return self.safe_command if self.safe else self.last_command
