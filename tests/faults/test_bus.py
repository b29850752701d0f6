"""Bus faults on the rig's link: a bit flip is rejected by the CRC and counted; frames lost
beyond the watchdog's 3 ticks trip it; the other kinds do what they say, inside their window."""

from __future__ import annotations

import can
import pytest

from afc_hil.faults import make_fault
from afc_hil.faults.bus import wrap_bus
from afc_hil.rig.can_link import CanControllerLink, CanRigLink
from afc_hil.rig.watchdog import Watchdog

PLANT, DT = "RotaryPendulum", 0.01


def _links(faults, channel):
    rig_bus = can.Bus(interface="virtual", channel=channel)
    ctl = CanControllerLink(PLANT, can.Bus(interface="virtual", channel=channel))
    rig = CanRigLink(PLANT, rig_bus)
    log = []
    rig.bus = wrap_bus(rig_bus, faults, DT, rig.codec.database, lambda t, event, spec: log.append((t, event, spec.kind)))
    return rig, ctl, log


def _ticks(rig, ctl, n, watchdog=None):
    """n ticks: the rig sends Sensors, the controller answers, the rig takes what arrived."""
    arrived = []
    for k in range(n):
        rig.send_measurement(k, (0, 0))
        assert ctl.receive_measurement(1.0) is not None
        ctl.send_command(k, 1000 + k, False)
        got = rig.wait_command(0.05)
        arrived.append([c.value for c in got])
        if watchdog is not None:
            watchdog.decide(got[-1].value if got else None)
    return arrived


def test_bit_flips_are_rejected_by_the_crc_and_counted(request):
    rig, ctl, log = _links([make_fault("bus_bitflip", "Command", 5 * DT, 10 * DT)], request.node.name)
    arrived = _ticks(rig, ctl, 20)
    reasons = [f[4] for f in rig.frames if f[4].startswith("rejected: ")]
    assert reasons.count("rejected: bad_crc") == 10     # every corrupted frame, and only those
    # a gap of 10 is beyond the alive window (3): the receiver re-adopts the sender's counter from
    # an in-sequence pair, whose frames are rejected too (docs/rig.md, the alive rule)
    assert reasons.count("rejected: stale_alive") == 2
    assert all(not a for a in arrived[5:17]) and all(a for a in arrived[:5] + arrived[17:])
    assert rig.rejected == len(reasons) == 12           # counted
    assert [e[:2] for e in log] == [(5 * DT, "start"), (15 * DT, "end")]


# The alive check accepts jumps within the watchdog's 3 ticks, so N < 3 lost commands cost only
# N ticks; 3 lost make 3 ticks without a valid command and trip it.
@pytest.mark.parametrize("burst, trips", [(4, 1), (3, 1), (2, 0), (1, 0)])
def test_a_burst_beyond_the_watchdog_limit_trips_it(request, burst, trips):
    rig, ctl, _ = _links([make_fault("bus_drop", "Command", 4 * DT, params={"burst": burst})], request.node.name)
    watchdog = Watchdog(safe_command=0)
    _ticks(rig, ctl, 12, watchdog)
    assert watchdog.trips == trips                      # 3 ticks without a command: safe state


def test_delay_duplicate_reorder_and_stop(request):
    rig, ctl, _ = _links([make_fault("bus_delay", "Command", 2 * DT, 2 * DT, {"delay_s": 2 * DT})], request.node.name + "d")
    arrived = _ticks(rig, ctl, 6)
    assert arrived[2] == [] and arrived[3] == [] and arrived[4] == [1002, 1004]  # two ticks late, then tick 4's
    assert arrived[5] == [1005] and rig.rejected == 1   # 1003, late behind 1004: the alive check
    rig, ctl, _ = _links([make_fault("bus_duplicate", "Command", 1 * DT, 1 * DT)], request.node.name + "u")
    assert _ticks(rig, ctl, 3) == [[1000], [1001], [1002]] and rig.rejected == 1  # the copy: stale alive
    rig, ctl, _ = _links([make_fault("bus_reorder", "Command", 1 * DT, 2 * DT)], request.node.name + "r")
    arrived = _ticks(rig, ctl, 4)
    assert arrived[1] == [] and rig.rejected >= 1       # held back, then out of order: the alive check
    rig, ctl, _ = _links([make_fault("bus_stop", "controller", 1 * DT, 2 * DT)], request.node.name + "s")
    assert _ticks(rig, ctl, 5) == [[1000], [], [], [1003], [1004]]  # a jump of 3: within the alive window


def test_a_babbling_node_floods_the_rig_and_is_rejected(request):
    rig, ctl, _ = _links([make_fault("bus_babble", "any", 1 * DT, 1 * DT, {"rate_hz": 1000.0})], request.node.name)
    arrived = _ticks(rig, ctl, 3)
    assert arrived == [[1000], [1001], [1002]]          # the commands still get through
    assert rig.rejected == 10                           # 1000 Hz x one 10 ms tick of id 0 frames


def test_no_bus_faults_leave_the_bus_itself(request):
    bus = can.Bus(interface="virtual", channel=request.node.name)
    assert wrap_bus(bus, [make_fault("sensor_stuck", "pend_angle")], DT, None) is bus
    bus.shutdown()
