"""Every server the bench starts listens on 127.0.0.1 only: the live view (Foxglove WebSocket),
the live relay (UDP), the remote CAN hub, the Modbus TCP rig, the Dask LocalCluster (scheduler,
nanny and workers, dashboards included), and whole ``afc-hil run --live`` / ``afc-hil hil``
commands with every process they start (the session writers, which use pipes and a Unix socket
pair, among them)."""

from __future__ import annotations

import ipaddress
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from tests.process_groups import wait_until

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "experiments"


def _bound(processes) -> list[tuple[int, str, int, str]]:
    """(pid, local ip, port, kind) of every listening TCP socket and bound UDP socket."""
    found = []
    for proc in processes:
        try:
            connections = proc.net_connections(kind="inet")
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
        for c in connections:
            if c.type == 1 and c.status == psutil.CONN_LISTEN:
                found.append((proc.pid, c.laddr.ip, c.laddr.port, "tcp"))
            elif c.type == 2 and c.laddr:
                found.append((proc.pid, c.laddr.ip, c.laddr.port, "udp"))
    return found


def _tree(pid: int) -> list[psutil.Process]:
    try:
        root = psutil.Process(pid)
        return [root, *root.children(recursive=True)]
    except psutil.NoSuchProcess:
        return []


def _all_loopback(bound) -> bool:
    return all(ipaddress.ip_address(ip).is_loopback for _, ip, _, _ in bound)


def _mine() -> list[tuple[int, str, int, str]]:
    return _bound([psutil.Process()])


def _port_bound_on(port: int) -> list[str]:
    return [ip for _, ip, p, _ in _mine() if p == port]


def test_the_live_view_server_listens_on_loopback_only():
    from afc_hil.live.server import LiveConfig, LiveServer

    server = LiveServer(LiveConfig(port=0, linger_s=0))
    try:
        assert _port_bound_on(server.port) == ["127.0.0.1"]
    finally:
        server.stop()


def test_the_live_relay_receiver_binds_loopback_only():
    from afc_hil.live.relay import RelayReceiver

    receiver = RelayReceiver(lambda tick: None).start()
    try:
        assert _port_bound_on(receiver.port) == ["127.0.0.1"]
    finally:
        receiver.stop()


def test_the_remote_can_hub_listens_on_loopback_only():
    from afc_hil.can.transports import RemoteHub

    with RemoteHub() as hub:
        port = int(hub.url.rsplit(":", 1)[1].strip("/"))
        assert hub.url.startswith("ws://127.0.0.1:") and _port_bound_on(port) == ["127.0.0.1"]


def test_the_modbus_rig_listens_on_loopback_only_and_refuses_another_host():
    from afc_hil.rig.link import LinkError
    from afc_hil.rig.modbus_link import ModbusRigLink

    rig = ModbusRigLink()
    try:
        assert _port_bound_on(rig.port) == ["127.0.0.1"]
    finally:
        rig.close()
    with pytest.raises((ValueError, LinkError), match="loopback"):
        ModbusRigLink(host="0.0.0.0")


def test_the_dask_local_cluster_and_its_workers_listen_on_loopback_only():
    pytest.importorskip("distributed")
    from afc_hil.sweeps.executors import ExecutorOptions, dask_client

    with dask_client(ExecutorOptions(workers=1, scheduler=None)) as client:
        assert wait_until(lambda: len(client.scheduler_info()["workers"]) == 1, 60)
        bound = _bound(_tree(psutil.Process().pid))
        workers = {w.rsplit(":", 1)[0] for w in client.scheduler_info()["workers"]}
    assert workers == {"tcp://127.0.0.1"}
    assert len({pid for pid, *_ in bound}) >= 2, bound  # the scheduler here, a worker (nanny) process
    assert bound and _all_loopback(bound), bound


def _command_sockets(argv: list[str], until_s: float) -> tuple[list, int, str]:
    """Run the CLI; every socket its process tree binds while it runs; its exit code and stderr."""
    proc = subprocess.Popen([sys.executable, "-m", "afc_hil.cli", *argv], cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    seen: set = set()
    deadline = time.monotonic() + until_s
    while proc.poll() is None and time.monotonic() < deadline:
        seen.update(_bound(_tree(proc.pid)))
        time.sleep(0.05)
    try:
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    return sorted(seen), proc.returncode, err


def test_a_live_run_binds_nothing_but_loopback(tmp_path):
    bound, code, err = _command_sockets(["run", str(EXPERIMENTS / "p97_rip_iafc.toml"), "--duration", "3",
                                         "--live", "0", "--out", str(tmp_path / "run")], 120)
    assert code == 0, err
    assert any(kind == "tcp" for *_, kind in bound), bound  # the live server was seen
    assert _all_loopback(bound), bound


@pytest.mark.parametrize("transport", ["modbus", "remote"])
def test_a_hil_run_and_its_nodes_bind_nothing_but_loopback(tmp_path, transport):
    from afc_hil.can.transports import RemoteHub

    experiment = "p97_tank_iafc.toml" if transport == "modbus" else "p97_rip_iafc.toml"
    argv = ["hil", str(EXPERIMENTS / experiment), "--duration", "2", "--transport", transport, "--live", "0",
            "--out", str(tmp_path / "hil")]
    if transport == "modbus":
        bound, code, err = _command_sockets(argv, 240)
    else:  # the nodes join a hub the user runs (docs/rig.md)
        with RemoteHub() as hub:
            bound, code, err = _command_sockets([*argv, "--channel", hub.url], 240)
    assert code == 0, err
    assert len({pid for pid, *_ in bound}) >= 2, bound  # the command's live view and a node's server
    assert _all_loopback(bound), bound
