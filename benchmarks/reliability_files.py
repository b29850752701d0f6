"""Mutated experiment files run through ``afc-hil run``: tracebacks, hangs, writes outside ``--out``.

Each file starts from one of the real ``experiments/*.toml`` (its ``duration_s`` cut to a few
ticks unless the duration is what is mutated) and gets one mutation, drawn from a seeded
generator: a key deleted or misspelt, a value of another type (a table where a number goes and
back), NaN, ±inf, huge and negative numbers, an empty or binary file, invalid TOML, deep
nesting, a very long string, an unknown id (plant, controller, instrument kind, reference kind,
back end), a path-like value (``name = "../../x"``, an absolute path, a NUL), or a bad value in
an instrument, a controller parameter, a plant parameter or initial value, a disturbance.

Each file is run as a new user would: ``afc-hil run FILE --out DIR`` in a subprocess, its
working folder a fresh sandbox with ``DIR`` inside it. A run longer than the timeout is a
*hang* (its process group is killed), ``Traceback`` on stderr is a *traceback*, a path created
in the sandbox outside ``DIR`` is a *write outside*. A file whose ``name`` is mutated runs
without ``--out`` (the name then makes the default folder ``runs/<name>-...``) and may write
only under ``runs/``.

    .venv/bin/python benchmarks/reliability_files.py [--n 1000] [--seed 0] [--jobs 2]

prints ``{"malformed_experiment_files": n, "tracebacks": k, "hangs": k,
"writes_outside_out": k, ...}``; ``benchmarks/reliability.py`` imports
:func:`malformed_experiment_files`.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import signal
import subprocess
import sys
import tempfile
import tomllib
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"
#: Experiment time of a mutated file that loads (s): a few ticks, so most cost is start-up.
SHORT_DURATION_S = 0.03
#: Wall-clock limit per file (s): over it the run is a hang. Start-up is ~2 s on a quiet core.
TIMEOUT_S = 60.0
#: The working folder's depth inside its sandbox, so ``../../x`` stays inside it.
CWD_PARTS = ("w1", "w2", "w3")

SPECIAL_NUMBERS = (math.nan, math.inf, -math.inf, 1e300, -1e300, 1.797e308, -1.797e308, 1e308,
                   2**63 - 1, -(2**63), 2**63, 2**64, -1, -1.0, 0, 0.0, -1e-12, 1e-12, 1e-300)
SPECIAL_TYPES = ({}, {"a": 1}, [], [1, 2], "x", "", True, 1, 1.5)


@dataclass
class Mutant:
    """One mutated file: its bytes, what was done, and how to run it."""

    content: bytes
    mutation: str
    conditions: str = "implementation"
    disturbance: str = "nominal"
    with_out: bool = True
    absolute: list[str] = field(default_factory=list)  # sandbox-relative targets of absolute paths


@dataclass
class Outcome:
    """What ``afc-hil run`` did with one file."""

    kind: str  # "ok", "error", "traceback", "hang", "write_outside", "crash"
    returncode: int | None
    stderr: str
    outside: list[str]


# --- TOML out ----------------------------------------------------------------------------------
def toml_value(value: Any) -> str:
    """``value`` as a TOML value (tables inline, so a whole file is ``key = value`` lines)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"no TOML for {type(value).__name__}")


def toml_string(text: str) -> str:
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_key(key: str) -> str:
    bare = key and all(c.isascii() and (c.isalnum() or c in "-_") for c in key)
    return key if bare else toml_string(key)


def toml_document(data: dict[str, Any]) -> bytes:
    return "".join(f"{toml_key(k)} = {toml_value(v)}\n" for k, v in data.items()).encode("utf-8")


# --- the base files ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Base:
    """A real experiment file and what its plant and controller know (for targeted mutations)."""

    path: Path
    text: str
    data: dict[str, Any]
    sensors: dict[str, tuple[str, ...]]  # conditions -> sensor names
    disturbances: dict[str, tuple[str, ...]]  # conditions -> allowed disturbances
    plant_params: tuple[str, ...]
    initials: tuple[str, ...]
    controller_floats: tuple[str, ...]  # dotted float parameters of the controller's Params


def load_bases() -> list[Base]:
    """Every ``experiments/*.toml`` with its plant's sensors and its controller's parameters."""
    sys.path.insert(0, str(ROOT))
    from afc_hil.experiment.loading import load_experiment

    bases = []
    for path in sorted(EXPERIMENTS.glob("*.toml")):
        exp = load_experiment(path, check_controller=False)
        pc = exp.plant_conditions
        params = _plant_parameters(exp.plant)
        bases.append(Base(
            path=path, text=path.read_text(), data=tomllib.loads(path.read_text()),
            sensors={c.name: tuple(s.name for s in c.sensors) for c in pc.conditions.values()},
            disturbances={c.name: c.disturbances for c in pc.conditions.values()},
            plant_params=params,
            initials=tuple(p[:-2] for p in params if p.endswith("_0")),
            controller_floats=_controller_floats(exp.controller.id),
        ))
    return bases


def _plant_parameters(plant: str) -> tuple[str, ...]:
    from plant_emulators.variables import plant_spec

    return tuple(plant_spec(plant).parameter_defaults)


def _controller_floats(controller_id: str | None) -> tuple[str, ...]:
    import dataclasses
    import typing

    from afc_hil.controllers.base import CONTROLLERS

    if controller_id is None:
        return ()

    def floats(cls: type, prefix: str) -> list[str]:
        hints = typing.get_type_hints(cls)
        out = []
        for f in dataclasses.fields(cls):
            tp = hints[f.name]
            if dataclasses.is_dataclass(tp):
                out += floats(tp, f"{prefix}{f.name}.")
            elif tp is float:
                out.append(prefix + f.name)
        return out

    return tuple(floats(CONTROLLERS.get(controller_id).Params, ""))


# --- mutations ---------------------------------------------------------------------------------
def leaves(data: Any, prefix: tuple = ()) -> list[tuple]:
    """Paths (tuples of keys and indices) of every value in ``data``, tables included."""
    out = []
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        out.append(prefix + (key,))
        out += leaves(value, prefix + (key,))
    return out


def set_path(data: dict, path: tuple, value: Any) -> None:
    node = data
    for key in path[:-1]:
        if isinstance(node, dict):
            node = node.setdefault(key, {})
            if not isinstance(node, (dict, list)):
                return
        else:
            node = node[key]
    node[path[-1]] = value


def get_path(data: Any, path: tuple) -> Any:
    for key in path:
        data = data[key]
    return data


def dotted(path: tuple) -> str:
    return ".".join(str(p) for p in path)


def _delete_key(base: Base, data: dict, rng: random.Random) -> Mutant:
    path = rng.choice([p for p in leaves(data) if isinstance(get_path(data, p[:-1]), dict)])
    del get_path(data, path[:-1])[path[-1]]
    return Mutant(toml_document(data), f"deleted {dotted(path)}")


def _misspell_key(base: Base, data: dict, rng: random.Random) -> Mutant:
    path = rng.choice([p for p in leaves(data) if isinstance(get_path(data, p[:-1]), dict)])
    parent, key = get_path(data, path[:-1]), path[-1]
    i = rng.randrange(len(key))
    typo = rng.choice([key[:i] + key[i + 1:], key[:i] + rng.choice("aeioux_") + key[i:], key.upper(), key + "s"])
    parent[typo or "x"] = parent.pop(key)
    return Mutant(toml_document(data), f"misspelt {dotted(path)} as {typo!r}")


def _swap_type(base: Base, data: dict, rng: random.Random) -> Mutant:
    path = rng.choice(leaves(data))
    old = get_path(data, path)
    choices = [v for v in SPECIAL_TYPES if type(v) is not type(old)]
    value = rng.choice(choices)
    set_path(data, path, value)
    return Mutant(toml_document(data), f"{dotted(path)} = {toml_value(value)} (was {type(old).__name__})")


def _special_number(base: Base, data: dict, rng: random.Random) -> Mutant:
    numeric = [p for p in leaves(data) if isinstance(get_path(data, p), (int, float))
               and not isinstance(get_path(data, p), bool)]
    path = rng.choice(numeric or leaves(data))
    value = rng.choice(SPECIAL_NUMBERS)
    set_path(data, path, value)
    return Mutant(toml_document(data), f"{dotted(path)} = {toml_value(value)}")


def _duration(base: Base, data: dict, rng: random.Random) -> Mutant:
    value = rng.choice((math.nan, math.inf, -math.inf, 1e300, 1e308, 2**63, 2**64, 1e20, 0, -1, -1e-9,
                        "10", True, [], {}))
    data["duration_s"] = value
    return Mutant(toml_document(data), f"duration_s = {toml_value(value)}")


def _empty(base: Base, data: dict, rng: random.Random) -> Mutant:
    return Mutant(rng.choice((b"", b"\n", b"   \n\t\n", b"# only a comment\n")), "empty file")


def _binary(base: Base, data: dict, rng: random.Random) -> Mutant:
    kind = rng.choice(("random", "utf16", "latin1", "nul", "prefix"))
    n = rng.randrange(1, 4096)
    content = {
        "random": bytes(rng.randrange(256) for _ in range(n)),
        "utf16": base.text.encode("utf-16"),
        "latin1": ('name = "caf\xe9"\n' + base.text).encode("latin-1"),
        "nul": b"\x00" * n,
        "prefix": b"\xff\xfe\x00" + base.text.encode(),
    }[kind]
    return Mutant(content, f"binary file ({kind})")


def _invalid_toml(base: Base, data: dict, rng: random.Random) -> Mutant:
    text = base.text
    at = rng.randrange(len(text))
    kind = rng.choice(("truncate", "garbage", "duplicate", "unclosed"))
    content = {
        "truncate": text[:at],
        "garbage": text[:at] + rng.choice(("=", "[", "]]", "\"", "{", "= =", "[[x]", "\\")) + text[at:],
        "duplicate": text + "\nname = \"again\"\n",
        "unclosed": text + "\n[plant\n",
    }[kind]
    return Mutant(content.encode(), f"invalid TOML ({kind} at {at})")


def _deep_nesting(base: Base, data: dict, rng: random.Random) -> Mutant:
    depth = rng.choice((50, 400, 990, 3000, 100_000))
    key = rng.choice(("reference.value", "plant.initial.x", "controller.params.gain", "name", "extra"))
    opener, closer = rng.choice((("[", "]"), ("{a = ", "}")))
    set_path(data, tuple(key.split(".")), "__DEEP__")
    text = toml_document(data).replace(b'"__DEEP__"', (opener * depth + "1" + closer * depth).encode())
    return Mutant(text, f"deep nesting ({depth} levels of {opener.strip()}) at {key}")


def _long_string(base: Base, data: dict, rng: random.Random) -> Mutant:
    n = rng.choice((10_000, 1_000_000, 10_000_000))
    strings = [p for p in leaves(data) if isinstance(get_path(data, p), str)]
    path = rng.choice(strings + [("name",), ("extra_key",)])
    set_path(data, path, rng.choice("x.é/ ") * n)
    return Mutant(toml_document(data), f"{dotted(path)} = a string of {n} characters")


def _unknown_id(base: Base, data: dict, rng: random.Random) -> Mutant:
    ident = rng.choice(("nope", "", " ", "RotaryPendulum ", "rip_lqr2", "../x", "a:b", "os:system", "\u00e9"))
    where = rng.choice(("plant.name", "controller.id", "reference.kind", "plant.backend", "instrument", "controller.class"))
    mutant = Mutant(b"", "")
    if where == "instrument":
        cond = rng.choice(list(base.sensors))
        sensor = rng.choice(base.sensors[cond])
        data.setdefault("conditions", {}).setdefault(cond, {}).setdefault("sensors", {})[sensor] = [{"kind": ident}]
        mutant.conditions = cond
    elif where == "controller.class":
        data["controller"] = {"class": ident}
    else:
        set_path(data, tuple(where.split(".")), ident)
    mutant.content, mutant.mutation = toml_document(data), f"{where} = {ident!r}"
    return mutant


def _path_like(base: Base, data: dict, rng: random.Random) -> Mutant:
    targets = ("../../x", "../../../x", "a/../../../x", "x/y", "..", ".", "/", "ABS", "a\x00b", "\x00",
               "..\\..\\x", "~/x", "x\n", "con")
    target = rng.choice(targets)
    key = rng.choice(("name", "name", "name", "logging.out_dir", "plant.fmu", "controller.python_path"))
    mutant = Mutant(b"", "")
    if target == "ABS":
        target = "{SANDBOX}/abs/x"
        mutant.absolute.append("abs")
    if key == "name":
        data.pop("logging", None)
        mutant.with_out = False
    elif key == "plant.fmu":
        data["plant"]["map"] = {"inputs": {}, "outputs": {}}
    set_path(data, tuple(key.split(".")), target)
    mutant.content, mutant.mutation = toml_document(data), f"{key} = {target!r}"
    return mutant


def _instrument_value(base: Base, data: dict, rng: random.Random) -> Mutant:
    """A sensor or actuator chain of one valid instrument with one field set to a bad value."""
    kinds = {
        "photodiode_array": {"spike_rate_hz": 1.0, "spike_duration_s": 0.01, "n_diodes": 32, "spacing_m": 0.02},
        "sample_hold": {"period_s": 0.01},
        "gaussian_noise": {"sigma": 0.01, "mean": 0.0},
        "adc": {"bits": 12, "lo": -5.0, "hi": 5.0, "noise_sigma": 0.0},
        "dac": {"bits": 12, "lo": -5.0, "hi": 5.0},
        "encoder": {"counts_per_rev": 4096, "initial_phase": 0.5},
        "delay": {"samples": 1, "initial": 0.0},
        "dead_zone": {"lo": -0.1, "hi": 0.1},
        "saturation": {"lo": -5.0, "hi": 5.0},
        "float_bobbing": {"base_gal": 0.02, "gal_per_flow": 0.6, "freq_hz": 0.8},
    }
    kind = rng.choice(sorted(kinds))
    config = {"kind": kind, **kinds[kind]}
    name = rng.choice([k for k in config if k != "kind"])
    value = rng.choice(SPECIAL_NUMBERS + SPECIAL_TYPES)
    config[name] = value
    cond = rng.choice(list(base.sensors))
    table = data.setdefault("conditions", {}).setdefault(cond, {})
    if rng.random() < 0.7:
        sensor = rng.choice(base.sensors[cond])
        table.setdefault("sensors", {})[sensor] = [config]
        where = f"sensors.{sensor}"
    else:
        table["actuator"] = [config]
        where = "actuator"
    return Mutant(toml_document(data), f"conditions.{cond}.{where} = [{kind} with {name} = {toml_value(value)}]",
                  conditions=cond)


def _controller_param(base: Base, data: dict, rng: random.Random) -> Mutant:
    if not base.controller_floats:
        return _special_number(base, data, rng)
    name = rng.choice(base.controller_floats)
    value = rng.choice(SPECIAL_NUMBERS + ({}, "x", [1.0]))
    params = data["controller"].setdefault("params", {})
    set_path(params, tuple(name.split(".")), value)
    return Mutant(toml_document(data), f"controller.params.{name} = {toml_value(value)}",
                  conditions=rng.choice(("ideal", "implementation")))


def _plant_value(base: Base, data: dict, rng: random.Random) -> Mutant:
    value = rng.choice(SPECIAL_NUMBERS + ("x", {}, [], True))
    if rng.random() < 0.5 and base.initials:
        path = ("plant", "initial", rng.choice(base.initials))
    else:
        path = ("plant", "params", rng.choice(base.plant_params + ("seed",)))
    set_path(data, path, value)
    return Mutant(toml_document(data), f"{dotted(path)} = {toml_value(value)}",
                  conditions=rng.choice(("ideal", "implementation")))


def _disturbance(base: Base, data: dict, rng: random.Random) -> Mutant:
    allowed = [(c, d) for c, ds in base.disturbances.items() for d in ds if d != "nominal"]
    if not allowed:
        return _special_number(base, data, rng)
    cond, name = rng.choice(allowed)
    over: dict[str, Any] = {}
    if rng.random() < 0.5:
        over["at_s"] = rng.choice(SPECIAL_NUMBERS + ("x", {}))
    else:
        param = rng.choice(base.plant_params)
        over["params"] = {param: rng.choice(SPECIAL_NUMBERS + ("x",))}
    data.setdefault("disturbances", {})[name] = over
    return Mutant(toml_document(data), f"disturbances.{name} = {toml_value(over)}", conditions=cond,
                  disturbance=name)


def _reference_value(base: Base, data: dict, rng: random.Random) -> Mutant:
    numeric = [p for p in leaves(data["reference"]) if isinstance(get_path(data["reference"], p), (int, float))]
    path = ("reference",) + (rng.choice(numeric) if numeric else ("value",))
    value = rng.choice(SPECIAL_NUMBERS)
    set_path(data, path, value)
    return Mutant(toml_document(data), f"{dotted(path)} = {toml_value(value)}",
                  conditions=rng.choice(("ideal", "implementation")))


Mutator = Callable[[Base, dict, random.Random], Mutant]
#: Each mutation and its weight in the draw.
MUTATIONS: dict[str, tuple[Mutator, int]] = {
    "delete_key": (_delete_key, 8), "misspell_key": (_misspell_key, 8), "swap_type": (_swap_type, 10),
    "special_number": (_special_number, 10), "duration": (_duration, 4), "empty": (_empty, 2),
    "binary": (_binary, 3), "invalid_toml": (_invalid_toml, 4), "deep_nesting": (_deep_nesting, 3),
    "long_string": (_long_string, 3), "unknown_id": (_unknown_id, 6), "path_like": (_path_like, 6),
    "instrument_value": (_instrument_value, 12), "controller_param": (_controller_param, 10),
    "plant_value": (_plant_value, 8), "disturbance": (_disturbance, 5), "reference_value": (_reference_value, 4),
}


def mutant(bases: list[Base], rng: random.Random) -> Mutant:
    """One mutated file from a random base, by a random mutation."""
    base = rng.choice(bases)
    data = json.loads(json.dumps(base.data))  # a deep copy that keeps nan/inf
    data["duration_s"] = SHORT_DURATION_S
    names, weights = zip(*((n, w) for n, (_, w) in MUTATIONS.items()))
    name = rng.choices(names, weights)[0]
    made = MUTATIONS[name][0](base, data, rng)
    made.mutation = f"{base.path.name}: {name}: {made.mutation}"
    if made.conditions == "implementation" and rng.random() < 0.3 and made.disturbance == "nominal":
        made.conditions = "ideal"
    return made


# --- running one ---------------------------------------------------------------------------------
def tree(folder: Path) -> set[str]:
    """Every path under ``folder`` (relative), folders included."""
    out = set()
    for top, dirs, files in os.walk(folder):
        for name in dirs + files:
            out.add(os.path.relpath(os.path.join(top, name), folder))
    return out


def run_mutant(made: Mutant, sandbox: Path, timeout_s: float = TIMEOUT_S) -> Outcome:
    """Run ``afc-hil run`` on ``made`` in ``sandbox`` and classify what happened."""
    cwd = sandbox.joinpath(*CWD_PARTS)
    cwd.mkdir(parents=True)
    content = made.content.replace(b"{SANDBOX}", str(sandbox).encode())
    experiment = cwd / "experiment.toml"
    experiment.write_bytes(content)
    out = cwd / "out"
    allowed = os.path.relpath(out if made.with_out else cwd / "runs", sandbox)
    before = tree(sandbox)
    argv = [sys.executable, "-m", "afc_hil.cli", "run", str(experiment), "--conditions", made.conditions,
            "--disturbance", made.disturbance] + (["--out", str(out)] if made.with_out else [])
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1", "COLUMNS": "200"}
    proc = subprocess.Popen(argv, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout_s)
        hung = False
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
        hung = True
    stderr = err.decode("utf-8", "replace")
    outside = sorted(p for p in tree(sandbox) - before
                     if not (p == allowed or p.startswith(allowed + os.sep)) and p not in _parents(allowed))
    return Outcome(_kind(hung, proc.returncode, stderr, outside), proc.returncode, stderr, outside)


def _parents(rel: str) -> set[str]:
    parts = Path(rel).parts
    return {os.path.join(*parts[:i]) for i in range(1, len(parts))}


def _kind(hung: bool, rc: int, stderr: str, outside: list[str]) -> str:
    if hung:
        return "hang"
    if "Traceback" in stderr:
        return "traceback"
    if outside:
        return "write_outside"
    if rc < 0 or rc not in (0, 1, 2):
        return "crash"
    return "ok" if rc == 0 else "error"


# --- the benchmark -------------------------------------------------------------------------------
#: Failures listed one by one in the result (the first ones).
MAX_LISTED = 50
FAILURES = {"traceback": "tracebacks", "hang": "hangs", "write_outside": "writes_outside_out", "crash": "crashes"}


def malformed_experiment_files(n: int = 1000, seed: int = 0, workdir: Path | None = None, *,
                               jobs: int = 1, timeout_s: float = TIMEOUT_S) -> dict[str, Any]:
    """Run ``n`` mutated experiment files (seeded by ``seed``) through ``afc-hil run``.

    Parameters
    ----------
    n, seed : int
        How many files, and the seed of the generator (the same seed gives the same files).
    workdir : Path
        Where each file's sandbox is made (a temporary folder when None).
    jobs : int
        Files run at once.
    timeout_s : float
        Wall-clock limit per file (s); over it a run is a hang.

    Returns
    -------
    dict
        ``malformed_experiment_files``, ``tracebacks``, ``hangs``, ``writes_outside_out``,
        ``crashes`` (a signal or an exit code other than 0, 1, 2), ``multi_line_errors``
        (exit 2 with more than one line on stderr), ``exit_codes``, ``mutations`` (count per
        kind), and ``examples``: the first file of each failure class (its mutation, its
        first 400 bytes, the end of its stderr, the paths written outside).
    """
    if workdir is None:
        with tempfile.TemporaryDirectory(prefix="afc-reliability-") as tmp:
            return malformed_experiment_files(n, seed, Path(tmp), jobs=jobs, timeout_s=timeout_s)
    rng = random.Random(seed)
    bases = load_bases()
    mutants = [mutant(bases, rng) for _ in range(n)]
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    with ThreadPoolExecutor(max_workers=max(jobs, 1)) as pool:
        outcomes = list(pool.map(lambda im: run_mutant(im[1], workdir / f"f{im[0]:05d}", timeout_s),
                                 enumerate(mutants)))
    return summary(mutants, outcomes)


def summary(mutants: list[Mutant], outcomes: list[Outcome]) -> dict[str, Any]:
    kinds = Counter(o.kind for o in outcomes)
    result: dict[str, Any] = {"malformed_experiment_files": len(mutants)}
    result.update({field_name: kinds.get(kind, 0) for kind, field_name in FAILURES.items()})
    multi = [i for i, o in enumerate(outcomes) if o.kind == "error" and len(o.stderr.strip().splitlines()) != 1]
    result["multi_line_errors"] = len(multi)
    result["exit_codes"] = dict(sorted(Counter(str(o.returncode) for o in outcomes).items()))
    result["mutations"] = dict(sorted(Counter(m.mutation.split(": ")[1] for m in mutants).items()))
    examples: dict[str, Any] = {}
    for i, (made, outcome) in enumerate(zip(mutants, outcomes)):
        kind = "multi_line_error" if i in multi else outcome.kind
        if kind in (*FAILURES, "multi_line_error") and kind not in examples:
            examples[kind] = {"index": i, "mutation": made.mutation[:300],
                              "file_head": made.content[:400].decode("utf-8", "replace"),
                              "stderr_tail": outcome.stderr.strip().splitlines()[-3:], "outside": outcome.outside[:5]}
    result["examples"] = examples
    result["failures"] = [{"index": i, "kind": o.kind, "mutation": m.mutation[:200],
                           "last_line": (o.stderr.strip().splitlines() or [""])[-1][:300]}
                          for i, (m, o) in enumerate(zip(mutants, outcomes)) if o.kind in FAILURES][:MAX_LISTED]
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000, help="mutated files (default 1000)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=1, help="files run at once (default 1)")
    parser.add_argument("--timeout", type=float, default=TIMEOUT_S, help="s per file before it counts as a hang")
    parser.add_argument("--workdir", type=Path, default=None, help="keep the sandboxes here (default: a temporary folder)")
    args = parser.parse_args(argv)
    result = malformed_experiment_files(args.n, args.seed, args.workdir, jobs=args.jobs, timeout_s=args.timeout)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
