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

The last bits depend on the CPU: on a machine with AVX-512, numpy's ``exp`` (the DFLS's softmax
basis, h13) takes another SIMD path, 1 ULP off in ~5 % of values, and h13's four cases hash
differently (round 8, docs/performance.md). The runs fingerprinted therefore have numpy's
dispatch targets above AVX2 (x86-64-v3) switched off (``NPY_DISABLE_CPU_FEATURES``, only those
this machine has), so that the baselines, made on AVX2 machines, hold on both kinds;
``--native-simd`` leaves them on (then compare only with hashes made on the same CPU). A
check prints the versions and the features switched off with its verdict.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from importlib import metadata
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


def numpy_umath():
    """numpy's ``_multiarray_umath`` (its ``__cpu_dispatch__`` and ``__cpu_features__``)."""
    try:
        from numpy._core import _multiarray_umath as umath
    except ImportError:  # numpy 1.x
        from numpy.core import _multiarray_umath as umath
    return umath


def simd_above_avx2() -> list[str]:
    """numpy's dispatch targets above AVX2 that this CPU has (``X86_V4``, ``AVX512_*``)."""
    umath = numpy_umath()
    have = umath.__cpu_features__
    return [f for f in umath.__cpu_dispatch__ if (f == "X86_V4" or f.startswith("AVX512")) and have.get(f)]


def run_environment(native_simd: bool) -> dict[str, str]:
    """The environment of the fingerprinted runs: this one, with the SIMD paths above AVX2 off
    unless ``native_simd`` (or unless the caller set ``NPY_DISABLE_CPU_FEATURES`` itself)."""
    env = dict(os.environ)
    if not native_simd and "NPY_DISABLE_CPU_FEATURES" not in env and "NPY_ENABLE_CPU_FEATURES" not in env:
        features = simd_above_avx2()
        if features:
            env["NPY_DISABLE_CPU_FEATURES"] = " ".join(features)
    return env


def fingerprint(case: tuple[str, str, str, str], env: dict[str, str] | None = None) -> dict:
    name, cond, dist, backend = case
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "afc_hil.cli", "run", str(ROOT / "experiments" / name),
               "--conditions", cond, "--disturbance", dist, "--out", tmp]
        if backend != "file":
            cmd += ["--backend", backend]
        done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env)
        if done.returncode != 0:
            return {"error": done.stderr.strip().splitlines()[-1] if done.stderr.strip() else str(done.returncode)}
        metrics = hashlib.sha256((Path(tmp) / "metrics.json").read_bytes()).hexdigest()
        h, n = hashlib.sha256(), 0
        with open(Path(tmp) / "session.mcap", "rb") as f:
            for _schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
                h.update(channel.topic.encode() + b"\0" + str(message.log_time).encode() + b"\0" + message.data)
                n += 1
        return {"metrics": metrics, "messages": h.hexdigest(), "n_messages": n}


def environment(env: dict[str, str]) -> dict[str, str]:
    """Python's and :data:`NUMERIC_PACKAGES`' versions and the SIMD features switched off in
    ``env``, printed with a check's verdict."""
    versions = {"python": platform.python_version(),
                "NPY_DISABLE_CPU_FEATURES": env.get("NPY_DISABLE_CPU_FEATURES", "")}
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
    ap.add_argument("--native-simd", action="store_true",
                    help="leave numpy's SIMD paths above AVX2 on (hashes then hold for this CPU only)")
    args = ap.parse_args()
    todo = cases()
    env = run_environment(args.native_simd)
    with ThreadPoolExecutor(args.jobs) as pool:
        result = dict(zip(map(key, todo), pool.map(lambda case: fingerprint(case, env), todo)))
    if args.check is None:
        print(json.dumps(result, indent=1, sort_keys=True))
        return 0
    base = json.loads(args.check.read_text())
    changed = sorted(k for k in base if result.get(k) != base[k])
    added = sorted(set(result) - set(base))
    print(json.dumps({"cases": len(base), "identical": len(base) - len(changed), "changed": changed,
                      "new_cases": added, "environment": environment(env)}, indent=1))
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
