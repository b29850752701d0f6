"""``afc-hil run --live [PORT] --pace P``: the observers that serve and pace a co-simulation."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from afc_hil.live.observer import LiveObserver
from afc_hil.live.pace import PaceObserver
from afc_hil.live.server import LiveConfig, LiveServer

#: ``--live`` without ``--pace`` runs in real time (a run at full speed is over before one looks).
LIVE_DEFAULT_PACE = 1.0


@dataclass
class LiveRun:
    """The observers to put before the session writer (the pace) and after it (the server's)."""

    before: tuple = ()
    after: tuple = ()
    server: LiveServer | None = None
    pace: PaceObserver | None = None

    def summary(self) -> str:
        """One line for the end of the run: messages published, ticks released late."""
        parts = []
        if self.server is not None:
            parts.append(f"live: {self.server.published} messages published on ws://127.0.0.1:{self.server.port}")
        if self.pace is not None:
            parts.append(f"pace {self.pace.pace:g}: {self.pace.late_ticks} ticks released late "
                         f"(max {self.pace.max_lateness_us / 1e3:.1f} ms)")
        return "; ".join(parts)


@contextmanager
def cosim_live(port: int | None, pace: float | None, say: Callable[[str], None] = print) -> Iterator[LiveRun]:
    """Start the live server on ``port`` (None: no server) and pace at ``pace`` (None: no pacing,
    or real time with a server); stop the server at the end."""
    if port is not None and pace is None:
        pace = LIVE_DEFAULT_PACE
    pacer = PaceObserver(pace) if pace is not None else None
    server = LiveServer(LiveConfig(port=port)) if port is not None else None
    try:
        if pacer is not None:
            pacer.server = server
        run = LiveRun(before=(pacer,) if pacer else (), after=(LiveObserver(server),) if server else (),
                      server=server, pace=pacer)
        if server is not None:
            say(f"live: serving on ws://127.0.0.1:{server.port} (Foxglove: open connection, "
                f"layout docs/foxglove/afc-hil.json)")
        yield run
    finally:
        if server is not None:
            server.stop()


def live_errors() -> tuple[type[BaseException], ...]:
    """The errors a user's ``--live``/``--pace`` can cause (one line, not a traceback)."""
    from afc_hil.live.pace import PaceError
    from afc_hil.live.server import LiveServerError

    return (LiveServerError, PaceError)
