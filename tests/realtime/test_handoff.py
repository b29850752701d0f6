"""The timing hand-off: drop newest when full, counted, never waiting."""

from __future__ import annotations

import threading

import pytest

from afc_hil.realtime import DropNewestQueue, TimingRecord


def record(k: int) -> TimingRecord:
    return TimingRecord(k, k * 10, k * 10 + 1, 1, 50, 0)


def test_a_full_queue_drops_the_new_record_and_counts_it():
    q = DropNewestQueue(3)
    accepted = [q.put(record(k)) for k in range(5)]
    assert accepted == [True, True, True, False, False]
    assert q.dropped == 2 and len(q) == 3
    assert [r.tick for r in q.drain()] == [0, 1, 2]  # the oldest are kept
    assert q.put(record(5)) and q.dropped == 2  # room again after a drain


def test_drain_takes_at_most_its_limit_oldest_first():
    q = DropNewestQueue(10)
    for k in range(6):
        q.put(record(k))
    assert [r.tick for r in q.drain(limit=4)] == [0, 1, 2, 3]
    assert [r.tick for r in q.drain()] == [4, 5] and q.drain() == []


def test_put_on_a_full_queue_nobody_drains_returns():
    q = DropNewestQueue(4)
    producer = threading.Thread(target=lambda: [q.put(record(k)) for k in range(100_000)])
    producer.start()
    producer.join(timeout=60)
    assert not producer.is_alive()  # it did not wait for room
    assert q.dropped == 100_000 - 4 and len(q) == 4


def test_a_concurrent_consumer_gets_an_ordered_run_and_the_counts_add_up():
    q, n, got, sizes = DropNewestQueue(64), 200_000, [], []
    done = threading.Event()

    def consume() -> None:
        while not done.is_set() or len(q):
            batch = q.drain()
            sizes.append(len(batch))
            got.extend(r.tick for r in batch)

    consumer = threading.Thread(target=consume)
    consumer.start()
    for k in range(n):
        q.put(record(k))
    done.set()
    consumer.join()
    assert len(got) + q.dropped == n
    assert all(a < b for a, b in zip(got, got[1:]))  # in order, nothing twice
    assert max(sizes) <= 64


@pytest.mark.parametrize("capacity", [0, -1, 2.5, True])
def test_a_bad_capacity_is_named(capacity):
    with pytest.raises(ValueError, match="capacity"):
        DropNewestQueue(capacity)
