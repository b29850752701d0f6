"""``afc-hil hil``: the rig node and the controller node as two child processes, one session.

1. Both nodes load the experiment; the rig opens its end of the link (for slcan: a
   pseudo-terminal it serves as a USB-CAN adapter) and says where it is in a ready file.
   It says so only once everything is set up (session, plant reset, real-time scheduling).
2. The controller joins (python-can's own slcan interface on that pty) and says it is ready,
   again only once it is set up (controller reset, session, real time): just before it waits
   for the rig's first frame.
3. The parent sends both one start time on the machine's monotonic clock (the rig paces from
   it; every frame of both nodes is stamped on that clock, so latency is measured).
4. The parent waits. A node that dies stops the run: the other gets SIGTERM after a grace
   second (so the rig's watchdog has time to show the safe state in its session), and the exit
   code names the side: 3 the controller, 4 the rig. Ctrl-C (SIGINT/SIGTERM to the parent)
   stops both the same way (exit 130). Children die with the parent (PR_SET_PDEATHSIG).
5. The two node sessions are merged into ``session.mcap`` (:mod:`afc_hil.rig.merge`).

The ``virtual`` transport (python-can's in-process bus) runs both nodes as two threads of this
process instead (lockstep only: it is the test transport).
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from afc_hil.rig.controller_node import ControllerConfig
from afc_hil.rig.link import LinkError
from afc_hil.rig.nodes import LinkSpec, NodeHooks, run_controller, run_rig
from afc_hil.rig.rig_node import RigConfig
from afc_hil.rig.setup import RunSpec

EXIT_CONTROLLER, EXIT_RIG, EXIT_INTERRUPTED = 3, 4, 130
#: How long the surviving node runs on after the other died (s).
GRACE_S = 1.0
#: How long a node may take to load and open its link (s).
READY_TIMEOUT_S = 60.0
#: Start of the first tick after both nodes are ready (s).
START_DELAY_S = 0.5


class NodeFailed(RuntimeError):
    """A node stopped before the run's end: ``side`` names it, ``code`` is the exit code to give."""

    def __init__(self, side: str, code: int, message: str) -> None:
        super().__init__(message)
        self.side, self.code = side, code


@dataclass(frozen=True)
class HilPaths:
    """Where the nodes write: ``out/nodes/{rig,controller}.mcap``, their ready files and logs."""

    out: Path

    @property
    def nodes(self) -> Path:
        return self.out / "nodes"

    def session(self, side: str) -> Path:
        return self.nodes / f"{side}.mcap"

    def ready(self, side: str) -> Path:
        return self.nodes / f"{side}.ready.json"

    def log(self, side: str) -> Path:
        return self.nodes / f"{side}.log"

    def summary(self, side: str) -> Path:
        return self.nodes / f"{side}.summary.json"


def run_nodes(spec: RunSpec, link: LinkSpec, rig: RigConfig, controller: ControllerConfig, paths: HilPaths) -> dict:
    """Run both nodes to the end; returns their summaries. Raises :class:`NodeFailed`."""
    paths.nodes.mkdir(parents=True, exist_ok=True)
    for side in ("rig", "controller"):
        for p in (paths.ready(side), paths.summary(side)):
            p.unlink(missing_ok=True)
    if link.transport == "virtual":
        return _in_process(spec, link, rig, controller, paths)
    return _child_processes(spec, link, rig, controller, paths)


def _node_argv(side: str, spec: RunSpec, link: LinkSpec, paths: HilPaths, extra: list[str]) -> list[str]:
    return [sys.executable, "-m", "afc_hil.cli", side, *spec.argv(), "--transport", link.transport,
            "--session", str(paths.session(side)), "--ready-file", str(paths.ready(side)),
            "--summary-file", str(paths.summary(side)), "--parent-pid", str(os.getpid()), *extra]


def _child_processes(spec, link: LinkSpec, rig: RigConfig, controller: ControllerConfig, paths: HilPaths) -> dict:
    rig_args = ["--t0-from-stdin"] + (["--lockstep"] if rig.lockstep else []) + (["--bus-timing"] if link.bus_timing else [])
    rig_args += ["--max-overruns", str(rig.max_consecutive_overruns), "--watchdog-ticks", str(rig.watchdog_ticks),
                 "--start-timeout", repr(rig.start_timeout_s)]
    if link.transport == "modbus":
        rig_args += ["--port", str(link.port)]
    elif link.channel:
        rig_args += ["--channel", link.channel]
    procs: dict[str, subprocess.Popen] = {}
    stopping = threading.Event()

    def on_signal(signum, frame):
        stopping.set()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        procs["rig"] = _start("rig", _node_argv("rig", spec, link, paths, rig_args), paths, stdin=True)
        address = _wait_ready("rig", procs["rig"], paths, stopping)
        channel = address.get("channel") or link.channel  # the rig's pty (slcan), else the shared bus name
        ctl_args = ["--channel", channel] if channel else []
        ctl_args += ["--port", str(address["port"])] if "port" in address else []
        ctl_args += [] if rig.lockstep else ["--realtime"]
        ctl_args += ["--rearm"] if controller.rearm else []
        procs["controller"] = _start("controller", _node_argv("controller", spec, link, paths, ctl_args), paths)
        _wait_ready("controller", procs["controller"], paths, stopping)
        t0 = time.monotonic_ns() + int(START_DELAY_S * 1e9)
        procs["rig"].stdin.write(f"{t0}\n".encode())
        procs["rig"].stdin.flush()
        _watch(procs, paths, stopping)
    finally:
        for proc in procs.values():
            _stop(proc)
        for s, handler in old.items():
            signal.signal(s, handler)
    return {side: json.loads(paths.summary(side).read_text()) for side in ("rig", "controller")}


def _start(side: str, argv: list[str], paths: HilPaths, stdin: bool = False) -> subprocess.Popen:
    log = open(paths.log(side), "wb")
    try:
        return subprocess.Popen(argv, stdin=subprocess.PIPE if stdin else subprocess.DEVNULL, stdout=log, stderr=log,
                                start_new_session=True)
    finally:
        log.close()


def _wait_ready(side: str, proc: subprocess.Popen, paths: HilPaths, stopping: threading.Event) -> dict:
    deadline = time.monotonic() + READY_TIMEOUT_S
    while not paths.ready(side).exists():
        if proc.poll() is not None:
            raise NodeFailed(side, _code(side), f"the {side} node stopped before it was ready "
                                                f"(exit {proc.returncode}): {_last_line(paths.log(side))}")
        if stopping.is_set():
            raise KeyboardInterrupt
        if time.monotonic() > deadline:
            raise NodeFailed(side, _code(side), f"the {side} node was not ready within {READY_TIMEOUT_S:g} s")
        time.sleep(0.02)
    return json.loads(paths.ready(side).read_text())


def _watch(procs: dict[str, subprocess.Popen], paths: HilPaths, stopping: threading.Event) -> None:
    """Wait for both; the first to fail names the run's end."""
    failed: tuple[str, int] | None = None
    failed_at = 0.0
    while any(p.poll() is None for p in procs.values()):
        if stopping.is_set():
            for p in procs.values():
                _terminate(p)
            _wait_all(procs)
            raise KeyboardInterrupt
        for side, p in procs.items():
            if failed is None and p.poll() is not None and p.returncode != 0:
                failed, failed_at = (side, p.returncode), time.monotonic()
        if failed is not None and time.monotonic() - failed_at > GRACE_S:
            for p in procs.values():
                _terminate(p)
            _wait_all(procs)
            break
        time.sleep(0.02)
    if failed is None:
        failed = next(((s, p.returncode) for s, p in procs.items() if p.returncode != 0), None)
    if failed is not None:
        side, code = failed
        how = f"killed by signal {-code}" if code < 0 else f"exit {code}"
        raise NodeFailed(side, _code(side), f"the {side} node stopped ({how}): {_last_line(paths.log(side))}")


def _code(side: str) -> int:
    return EXIT_CONTROLLER if side == "controller" else EXIT_RIG


def _terminate(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)


def _wait_all(procs: dict[str, subprocess.Popen], timeout_s: float = 5.0) -> None:
    deadline = time.monotonic() + timeout_s
    for p in procs.values():
        try:
            p.wait(max(deadline - time.monotonic(), 0.01))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def _stop(proc: subprocess.Popen) -> None:
    """Leave no child behind: SIGTERM, then SIGKILL after 5 s."""
    if proc.poll() is None:
        _terminate(proc)
        try:
            proc.wait(5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if proc.stdin:
        proc.stdin.close()


def _last_line(log: Path) -> str:
    try:
        lines = [line for line in log.read_text(errors="replace").splitlines() if line.strip()]
    except OSError:
        return "(no log)"
    return lines[-1].strip() if lines else "(nothing printed)"


def _in_process(spec, link: LinkSpec, rig: RigConfig, controller: ControllerConfig, paths: HilPaths) -> dict:
    """Both nodes as threads of this process on python-can's virtual bus (lockstep)."""
    import uuid

    if not rig.lockstep:
        raise LinkError("the virtual transport runs both nodes in this process: use it with --lockstep")
    link = LinkSpec("virtual", link.channel or f"afc-hil-{uuid.uuid4().hex}", bus_timing=link.bus_timing)
    results: dict[str, dict] = {}
    errors: dict[str, BaseException] = {}
    ready, controller_ready = threading.Event(), threading.Event()

    def node(side, fn, config, hooks):
        try:
            results[side] = fn(spec, link, config, paths.session(side), hooks)
        except BaseException as exc:  # reported below, naming the side
            errors[side] = exc
            ready.set()
            controller_ready.set()

    def after_controller() -> None:
        controller_ready.wait(READY_TIMEOUT_S)

    rig_hooks = NodeHooks(ready=lambda address: ready.set(), t0=after_controller)
    ctl_hooks = NodeHooks(ready=lambda address: controller_ready.set())
    ctl_config = dataclasses.replace(controller, realtime=False)
    ctl = threading.Thread(target=node, args=("controller", run_controller, ctl_config, ctl_hooks),
                           daemon=True)
    threads = [threading.Thread(target=node, args=("rig", run_rig, rig, rig_hooks), daemon=True), ctl]
    threads[0].start()
    ready.wait(READY_TIMEOUT_S)
    ctl.start()
    for t in threads:
        t.join()
    for side in ("rig", "controller"):
        if side in errors:
            raise NodeFailed(side, _code(side), f"the {side} node failed: {type(errors[side]).__name__}: {errors[side]}") \
                from errors[side]
    return results
