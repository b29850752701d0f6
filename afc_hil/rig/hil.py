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
   A ``controller_restart`` is the exception: the parent kills the controller itself and starts
   a new one, which rejoins (:mod:`afc_hil.rig.controller_restarts`).
5. The two node sessions are merged into ``session.mcap`` (:mod:`afc_hil.rig.merge`).

The ``virtual`` transport (python-can's in-process bus) runs both nodes as two threads of this
process instead (lockstep only: it is the test transport).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from afc_hil.realtime.stop_flag import StopFlag
from afc_hil.rig.controller_node import ControllerConfig
from afc_hil.rig.controller_restarts import ControllerRestarts, instance_name
from afc_hil.rig.link import LinkError
from afc_hil.rig.nodes import LinkSpec, NodeHooks, run_controller, run_rig
from afc_hil.rig.restarts import RestartPlan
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

    def restarted_controllers(self) -> list[Path]:
        """Every file of a restarted controller instance (``controller.<i>.*``, i >= 1)."""
        return [p for p in self.nodes.glob("controller.*") if p.name.split(".")[1].isdigit()]

    def controller_sessions(self, wait_s: float = 0.0) -> list[Path]:
        """The controller instances' sessions that exist, in start order; ``wait_s``: how long to
        wait for a killed instance's (its writer renames it into place once its pipe closed)."""
        instances = {int(p.name.split(".")[1]) for p in self.restarted_controllers()}
        found, deadline = [], time.monotonic() + wait_s
        for i in (0, *sorted(instances)):
            path = self.session(instance_name(i))
            while not path.exists() and self._partial(path) and time.monotonic() < deadline:
                time.sleep(0.05)
            if path.exists():
                found.append(path)
        return found

    @staticmethod
    def _partial(path: Path) -> bool:
        """A writer is still at work on ``path`` (its temporary name is there)."""
        from afc_hil.sessions.atomic import PARTIAL_MARK

        return any(path.parent.glob(f".{path.stem}{PARTIAL_MARK}*{path.suffix}"))


def run_nodes(spec: RunSpec, link: LinkSpec, rig: RigConfig, controller: ControllerConfig, paths: HilPaths,
              restarts: RestartPlan = RestartPlan(), run_s: float = math.inf) -> dict:
    """Run both nodes to the end; returns their summaries (``controller``: the last controller's;
    with controller restarts also ``controller_instances`` and ``controller_restarts``, what each
    restart did). Raises :class:`NodeFailed`."""
    paths.nodes.mkdir(parents=True, exist_ok=True)
    for stale in paths.restarted_controllers():  # an earlier run's restarted controllers
        stale.unlink(missing_ok=True)
    for side in ("rig", "controller"):
        for p in (paths.ready(side), paths.summary(side)):
            p.unlink(missing_ok=True)
    if link.transport == "virtual":
        return _in_process(spec, link, rig, controller, paths, restarts)
    return _child_processes(spec, link, rig, controller, paths, restarts, run_s)


def _node_argv(command: str, name: str, spec: RunSpec, link: LinkSpec, paths: HilPaths, extra: list[str]) -> list[str]:
    return [sys.executable, "-m", "afc_hil.cli", command, *spec.argv(), "--transport", link.transport,
            "--session", str(paths.session(name)), "--ready-file", str(paths.ready(name)),
            "--summary-file", str(paths.summary(name)), "--parent-pid", str(os.getpid()), *extra]


def _child_processes(spec, link: LinkSpec, rig: RigConfig, controller: ControllerConfig, paths: HilPaths,
                     plan: RestartPlan, run_s: float) -> dict:
    rig_args = ["--t0-from-stdin"] + (["--lockstep"] if rig.lockstep else []) + (["--bus-timing"] if link.bus_timing else [])
    rig_args += ["--max-overruns", str(rig.max_consecutive_overruns), "--watchdog-ticks", str(rig.watchdog_ticks),
                 "--start-timeout", repr(rig.start_timeout_s)]
    if link.transport == "modbus":
        rig_args += ["--port", str(link.port)]
    elif link.channel:
        rig_args += ["--channel", link.channel]
    procs: dict[str, subprocess.Popen] = {}
    stopping = StopFlag()  # set by the signal handler below: no lock (afc_hil/realtime/stop_flag.py)

    def on_signal(signum, frame):
        stopping.set()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    restarts = None
    try:
        procs["rig"] = _start("rig", _node_argv("rig", "rig", spec, link, paths, rig_args), paths, stdin=True)
        address = _wait_ready("rig", procs["rig"], paths, stopping)
        channel = address.get("channel") or link.channel  # the rig's pty (slcan), else the shared bus name
        ctl_args = ["--channel", channel] if channel else []
        ctl_args += ["--port", str(address["port"])] if "port" in address else []
        ctl_args += [] if rig.lockstep else ["--realtime"]
        ctl_args += ["--rearm"] if controller.rearm else []

        def launch(instance: int, exit_at: int | None) -> subprocess.Popen:
            name = instance_name(instance)
            extra = ctl_args + ([] if exit_at is None else ["--exit-at-tick", str(exit_at)])
            return _start(name, _node_argv("controller", name, spec, link, paths, extra), paths)

        restarts = ControllerRestarts(plan.controller, rig.lockstep, launch, run_s)
        procs["controller"] = launch(0, restarts.exit_tick(0))
        _wait_ready("controller", procs["controller"], paths, stopping)
        t0 = time.monotonic_ns() + int(START_DELAY_S * 1e9)
        restarts.start(t0)
        procs["rig"].stdin.write(f"{t0}\n".encode())
        procs["rig"].stdin.flush()
        _watch(procs, paths, stopping, restarts)
    finally:
        for proc in [*procs.values(), *(restarts.dead if restarts else [])]:
            _stop(proc)
        for s, handler in old.items():
            signal.signal(s, handler)
    return _summaries(paths, restarts, plan)


def _summaries(paths: HilPaths, restarts: ControllerRestarts, plan: RestartPlan) -> dict:
    """The nodes' summaries: the rig's, the last controller's (a killed one wrote none)."""
    out = {"rig": json.loads(paths.summary("rig").read_text())}
    last = paths.summary(instance_name(restarts.instance))
    out["controller"] = json.loads(last.read_text()) if last.exists() else {}
    if plan.controller:
        out["controller_instances"] = restarts.instance + 1
        out["controller_restarts"] = restarts.summary()
    return out


def _start(side: str, argv: list[str], paths: HilPaths, stdin: bool = False) -> subprocess.Popen:
    log = open(paths.log(side), "wb")
    try:
        return subprocess.Popen(argv, stdin=subprocess.PIPE if stdin else subprocess.DEVNULL, stdout=log, stderr=log,
                                start_new_session=True)
    finally:
        log.close()


def _wait_ready(side: str, proc: subprocess.Popen, paths: HilPaths, stopping: StopFlag) -> dict:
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


def _watch(procs: dict[str, subprocess.Popen], paths: HilPaths, stopping: StopFlag,
           restarts: ControllerRestarts) -> None:
    """Wait for both; the first to fail names the run's end (a controller killed by a
    ``controller_restart`` is no failure: ``restarts`` takes it out of ``procs``)."""
    failed: tuple[str, int] | None = None
    failed_at = 0.0
    while any(p.poll() is None for p in procs.values()) or restarts.pending(procs):
        if stopping.is_set():
            for p in procs.values():
                _terminate(p)
            _wait_all(procs)
            raise KeyboardInterrupt
        restarts.poll(procs)
        for side, p in procs.items():
            if failed is None and p.poll() is not None and p.returncode != 0 and not restarts.planned(side, p):
                failed, failed_at = (side, p.returncode), time.monotonic()
        if failed is not None and time.monotonic() - failed_at > GRACE_S:
            for p in procs.values():
                _terminate(p)
            _wait_all(procs)
            break
        time.sleep(min(0.02, restarts.next_due_s()))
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


def _in_process(spec, link: LinkSpec, rig: RigConfig, controller: ControllerConfig, paths: HilPaths,
                plan: RestartPlan) -> dict:
    """Both nodes as threads of this process on python-can's virtual bus (lockstep); a
    ``controller_restart``'s controller ends its node at its exit tick and the next one starts
    in the same thread (its session ``controller.<i>.mcap``)."""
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

    def controllers(spec, link, config, session, hooks) -> dict:
        result, restarted = _controller_instances(spec, link, config, paths, plan, hooks)
        results.update(restarted)
        return result

    rig_hooks = NodeHooks(ready=lambda address: ready.set(), t0=after_controller)
    ctl_hooks = NodeHooks(ready=lambda address: controller_ready.set())
    ctl_config = dataclasses.replace(controller, realtime=False)
    ctl = threading.Thread(target=node, args=("controller", controllers, ctl_config, ctl_hooks),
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


def _controller_instances(spec, link: LinkSpec, config: ControllerConfig, paths: HilPaths, plan: RestartPlan,
                          hooks: NodeHooks) -> tuple[dict, dict]:
    """The controller node in this thread, once per instance of a lockstep ``controller_restart``:
    instance i ends its node at the i-th window's first tick and the next starts at once (the rig
    waits for its boot-up at the window's end). Returns the last instance's summary and the
    restarts' (``controller_instances``, ``controller_restarts``; none without restarts)."""
    exits = plan.exit_ticks()
    for i in range(len(exits) + 1):
        at = dataclasses.replace(config, exit_at_tick=exits[i] if i < len(exits) else None)
        result = run_controller(spec, link, at, paths.session(instance_name(i)), hooks if i == 0 else NodeHooks())
        if "killed_at_tick" not in result:
            break
    if not plan.controller:
        return result, {}
    rows = [{"fault": w.spec.label(), "start_s": w.spec.start_s, "down_s": w.spec.params["down_s"],
             "killed_tick": w.first, "started_tick": w.end if j < i else None} for j, w in enumerate(plan.controller)]
    return result, {"controller_instances": i + 1, "controller_restarts": rows}
