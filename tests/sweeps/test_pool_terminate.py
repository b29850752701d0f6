"""A pool worker terminated in the middle of a run exits (the pool waits for it): its SIGTERM's
SystemExit is the bench's own stop, which the run's guard against a user's ``sys.exit`` (a
RunError naming the caller) must let through. Taken for a user's exit, the worker recorded the
point as failed, went back for the next one and the interrupted sweep never ended."""

from __future__ import annotations

import os
import signal

import pytest

from afc_hil.experiment.loading import load_experiment
from afc_hil.experiment.runner import run_experiment
from afc_hil.loop.errors import RunError
from afc_hil.sweeps import pool
from tests.sweeps.helpers import EXPERIMENTS


class _TerminateAt:
    """An observer that sends this process a SIGTERM at tick ``tick`` (as ``pool.terminate()`` does)."""

    def __init__(self, tick: int) -> None:
        self.tick, self.seen = tick, 0

    def start(self, metadata, fields) -> None:
        pass

    def record(self, t, messages) -> None:
        self.seen += 1
        if self.seen == self.tick:
            os.kill(os.getpid(), signal.SIGTERM)

    def finish(self) -> None:
        pass


@pytest.fixture
def worker_signals():
    """This process's signal handlers as a pool worker's, put back after."""
    saved = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    pool._worker_signals()
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)


def test_a_sigterm_in_the_middle_of_a_run_ends_the_worker_not_just_the_run(worker_signals):
    exp = load_experiment(EXPERIMENTS / "p97_rip_lqr.toml")
    observer = _TerminateAt(50)
    with pytest.raises(SystemExit) as stopped:
        run_experiment(exp, observers=[observer], duration=1.0)
    assert not isinstance(stopped.value, RunError) and stopped.value.code == 128 + signal.SIGTERM
    assert observer.seen == 50  # it stopped at the signal, not at the end of the run


def test_a_users_sys_exit_in_a_run_is_still_a_run_error_naming_the_caller():
    exp = load_experiment(EXPERIMENTS / "p97_rip_lqr.toml")

    class _ExitAt(_TerminateAt):
        def record(self, t, messages) -> None:
            self.seen += 1
            if self.seen == self.tick:
                raise SystemExit(3)

    with pytest.raises(RunError, match=r"sys.exit\(3\) called in .*record"):
        run_experiment(exp, observers=[_ExitAt(5)], duration=0.5)


STUBBORN = """
import signal, time

def stubborn(item):
    if item == 0:
        return 0
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a worker that does not stop on SIGTERM
    time.sleep(300)
"""


def test_a_worker_that_does_not_stop_on_sigterm_is_killed_with_its_stacks_on_stderr(tmp_path):
    """The stop does not wait for ever on a worker that ignores its SIGTERM: after the grace
    time its stacks are written and it is killed, and the interruption goes on up."""
    import subprocess
    import sys
    import textwrap
    from pathlib import Path

    (tmp_path / "stubborn_mod.py").write_text(STUBBORN)
    root = Path(__file__).resolve().parents[2]
    script = textwrap.dedent("""
        import time
        from afc_hil.sweeps.pool import run_in_pool
        from stubborn_mod import stubborn

        def stop(i, result):
            time.sleep(0.5)  # the other worker is in its sleep by now
            raise KeyboardInterrupt

        try:
            run_in_pool(stubborn, [0, 1], stop, workers=2)
        except KeyboardInterrupt:
            print("interrupted")
    """)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), str(tmp_path)])}
    done = subprocess.run([sys.executable, "-c", script], env=env, cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)  # the worker's sleep is 300 s: only the kill ends this in time
    assert done.returncode == 0 and done.stdout.strip() == "interrupted", done.stderr
    assert "had not exited 2 s after SIGTERM and were killed" in done.stderr
    assert "in stubborn" in done.stderr  # the stuck worker's stack, from faulthandler
