"""Wall time of ``afc-hil reproduce`` (every design in both conditions, the seeds and the
sweeps), printed as JSON. Target (bench issue): under 5 minutes on this 2-core machine.

Run: ``.venv/bin/python benchmarks/reproduce_time.py``
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

from afc_hil.reproduction.report import reproduce

TARGET_S = 300.0


def main() -> None:
    done = {"runs": 0}

    def progress(finished: int, total: int) -> None:
        done["runs"] = total

    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        report_md, _ = reproduce(Path(tmp), progress)
        wall_s = time.perf_counter() - start
        report_bytes = report_md.stat().st_size
    print(json.dumps({
        "benchmark": "afc-hil reproduce",
        "runs": done["runs"],
        "wall_s": round(wall_s, 2),
        "target_s": TARGET_S,
        "meets_target": wall_s < TARGET_S,
        "report_md_bytes": report_bytes,
        "cores": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
    }, indent=2))


if __name__ == "__main__":
    main()
