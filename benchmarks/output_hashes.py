"""Fingerprint every experiment's outputs, to prove a change of structure changed no number.

For every experiment file, every condition, every disturbance allowed there and both plant back
ends (the file's FMU and the Python emulator) it runs ``afc-hil run`` into a scratch folder and
records the SHA-256 of ``metrics.json`` and of the MCAP session's messages (channel topic, log
time and payload bytes of every message, in file order, read with mcap's own reader), then prints
JSON ``{case: {"metrics": sha, "messages": sha, "n_messages": n}}``.

    python benchmarks/output_hashes.py > before.json          # record
    python benchmarks/output_hashes.py --check before.json    # compare; exit 1 on any change

Two baselines are kept: ``output_hashes_house.json``, recorded before the house was rebuilt (the
wings, the split tick, the profiles, one FMU back end: after them the check said 84 identical at
commit e5bc936), and ``output_hashes_baseline.json``, the current one, recorded after the lab's
command DAC was added to the implementation conditions (08e5f88: the 56 implementation cases
changed by its quantization, the 28 ideal ones did not; docs/rig.md "The DAC").
"""

from __future__ import annotations

import argparse
import hashlib
import json
import platform
from importlib import metadata
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from mcap.reader import make_reader

ROOT = Path(__file__).resolve().parents[1]
BACKENDS = ("file", "python")
#: The packages whose builds the numbers may depend on to the last bit (see the docstring).
NUMERIC_PACKAGES = ("numpy", "scipy", "fmpy", "numba")


def cases() -> list[tuple[str, str, str, str]]:
    """(experiment file, conditions, disturbance, backend) for every experiment of the project."""
    sys.path.insert(0, str(ROOT))
    from afc_hil.experiment.loading import load_experiment

    out = []
    for path in sorted((ROOT / "experiments").glob("*.toml")):
        exp = load_experiment(path)
        for cond in exp.conditions_available:
            for dist in exp.disturbances_for(cond):
                out.extend((path.name, cond, dist, b) for b in BACKENDS)
    return out


def key(case: tuple[str, str, str, str]) -> str:
    return "/".join(case)


def fingerprint(case: tuple[str, str, str, str]) -> dict:
    name, cond, dist, backend = case
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "afc_hil.cli", "run", str(ROOT / "experiments" / name),
               "--conditions", cond, "--disturbance", dist, "--out", tmp]
        if backend != "file":
            cmd += ["--backend", backend]
        done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        if done.returncode != 0:
            return {"error": done.stderr.strip().splitlines()[-1] if done.stderr.strip() else str(done.returncode)}
        metrics = hashlib.sha256((Path(tmp) / "metrics.json").read_bytes()).hexdigest()
        h, n = hashlib.sha256(), 0
        with open(Path(tmp) / "session.mcap", "rb") as f:
            for _schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
                h.update(channel.topic.encode() + b"\0" + str(message.log_time).encode() + b"\0" + message.data)
                n += 1
        return {"metrics": metrics, "messages": h.hexdigest(), "n_messages": n}


def environment() -> dict[str, str]:
    """Python's and :data:`NUMERIC_PACKAGES`' versions, printed with a check's verdict."""
    versions = {"python": platform.python_version()}
    for name in NUMERIC_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", type=Path, help="a baseline JSON to compare with")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    todo = cases()
    with ThreadPoolExecutor(args.jobs) as pool:
        result = dict(zip(map(key, todo), pool.map(fingerprint, todo)))
    if args.check is None:
        print(json.dumps(result, indent=1, sort_keys=True))
        return 0
    base = json.loads(args.check.read_text())
    changed = sorted(k for k in base if result.get(k) != base[k])
    added = sorted(set(result) - set(base))
    print(json.dumps({"cases": len(base), "identical": len(base) - len(changed), "changed": changed,
                      "new_cases": added, "environment": environment()}, indent=1))
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
