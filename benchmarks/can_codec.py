"""Microseconds per PlantCodec encode and decode (the fast path) and per cantools call, per plant.

Prints JSON: {plant: {frame: {encode_us, decode_us, cantools_encode_us, cantools_decode_us}}}.
Each figure is the median of 7 repeats of N calls.
"""

from __future__ import annotations

import json
import statistics
import time

from afc_hil.can.codec import PlantCodec
from afc_hil.can.crc import frame_crc
from afc_hil.can.dbc import PLANT_DBCS, dbc_path

N_CALLS = 20_000
REPEATS = 7
FRAMES = {
    "Sensors": {
        "RotaryPendulum": {"pend_angle_counts": -1234, "base_angle_counts": 56789},
        "CartPole": {"pole_angle_counts": 2048},
        "BallBeam": {"ball_diode": 17},
        "TankProcess": {"volume_code": 2345},
    },
    "Command": {"dac_code": 40000, "tick": 7, "rearm": 0},
}


def per_call_us(fn) -> float:
    """Median over repeats of the mean µs per call of ``fn``."""
    runs = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        for _ in range(N_CALLS):
            fn()
        runs.append((time.perf_counter() - start) / N_CALLS * 1e6)
    return round(statistics.median(runs), 3)


def bench_frame(plant: str, frame: str, signals: dict) -> dict:
    sender = PlantCodec(dbc_path(plant))
    receiver = PlantCodec(dbc_path(plant))
    msg = sender.encode(frame, signals)
    receiver.alive_check.check = lambda *args: None  # one frame decoded again and again
    db, message = sender.database, sender.database.get_message_by_name(frame)
    full = {**signals, "alive": 0, "crc": msg.data[-1]}
    return {
        "encode_us": per_call_us(lambda: sender.encode(frame, signals)),
        "decode_us": per_call_us(lambda: receiver.decode(msg)),
        "crc8_us": per_call_us(lambda: frame_crc(msg.data[:-1])),
        "cantools_encode_us": per_call_us(lambda: db.encode_message(frame, full)),
        "cantools_decode_us": per_call_us(lambda: message.decode(msg.data, decode_choices=False)),
    }


def main() -> None:
    result = {}
    for plant in PLANT_DBCS.names():
        result[plant] = {
            "Sensors": bench_frame(plant, "Sensors", FRAMES["Sensors"][plant]),
            "Command": bench_frame(plant, "Command", FRAMES["Command"]),
        }
    print(json.dumps({"calls_per_repeat": N_CALLS, "repeats": REPEATS, "plants": result}, indent=2))


if __name__ == "__main__":
    main()
