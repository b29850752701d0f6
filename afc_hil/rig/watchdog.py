"""The rig's command watchdog: no valid command for ``limit_ticks`` ticks in a row puts the
actuator in its safe state, and only an explicit re-arm from the controller takes it out.

Per tick, after the command window (:meth:`Watchdog.decide`)::

    command for this tick arrived  ->  missing = 0; a re-arm flag clears a trip
    no command                     ->  missing += 1; missing >= limit_ticks trips the watchdog
    tripped                        ->  apply the safe command (the controller's safe_output)
    not tripped, no command        ->  hold the last command (the DAC holds its output)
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
        Ticks in a row without a valid command that trip it (>= 1).
    safe_command : int or float
        What the actuator gets while tripped.
    missing, tripped, last_command
        The state: ticks in a row without a command, the trip, the command held.
    """

    safe_command: int | float
    limit_ticks: int = WATCHDOG_TICKS
    missing: int = 0
    tripped: bool = False
    trips: int = 0
    last_command: int | float | None = None

    def __post_init__(self) -> None:
        if self.limit_ticks < 1:
            raise ValueError(f"watchdog limit_ticks must be >= 1, got {self.limit_ticks}")
        if self.last_command is None:
            self.last_command = self.safe_command

    def decide(self, command: int | float | None, rearm: bool = False) -> int | float:
        """The raw command to apply this tick, given the valid command that arrived for it (or None)."""
        if command is None:
            self.missing += 1
            if self.missing >= self.limit_ticks and not self.tripped:
                self.tripped = True
                self.trips += 1
        else:
            self.missing = 0
            if rearm:
                self.tripped = False
            self.last_command = command
        return self.safe_command if self.tripped else self.last_command
