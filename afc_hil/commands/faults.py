"""``--fault KIND:TARGET:key=value,...`` for ``afc-hil run`` / ``hil`` / ``rig``, and
``afc-hil faults CAMPAIGN.toml --out DIR``: a fault campaign on the sweeps engine (docs/faults.md).

A campaign file::

    name = "p97_rip_sensor"
    experiments = ["../experiments/p97_rip_lqr.toml"]    # relative to the campaign file
    conditions = "implementation"
    duration_s = 6.0
    seeds = 2
    success = "keeps_balance"
    [rules]
    keeps_balance = "balanced == true"
    [[faults]]                   # one sweep each: its strength parameter is the sweep's axis
    kind = "sensor_offset"
    target = "pend_angle"
    start_s = 2.0
    strengths = [0.0, 0.05, 0.1]

is translated into one sweep per fault (``DIR/<i>-<kind>-<target>/``: the experiment files with
the fault appended, a sweep file whose axis is the stage's strength field), run by the sweeps
engine (so ``--resume``, ``--workers`` and the table work as for ``afc-hil sweep``), then joined
into ``DIR/points.parquet``/``points.csv`` with ``fault``/``strength`` columns and drawn as
``DIR/survival_map.png``.
"""

from __future__ import annotations

import argparse
import math
import tomllib
from pathlib import Path

from afc_hil.cli import COMMANDS, UserError, check_output_folder

_CAMPAIGN_KEYS = ("name", "description", "experiments", "conditions", "disturbance", "duration_s", "seeds",
                  "success", "rules", "faults")


def add_fault_option(p: argparse.ArgumentParser) -> None:
    """``--fault KIND:TARGET:key=value,...`` (repeatable)."""
    p.add_argument("--fault", action="append", default=[], metavar="KIND:TARGET:key=value,...",
                   help="inject a fault (repeatable), e.g. sensor_stuck:pend_angle:start_s=2,duration_s=0.5 "
                        "(docs/faults.md)")


def cli_faults(exp, options: list[str], where: str = "--fault"):
    """``exp`` with the ``--fault`` options' faults; a bad one is a one-line UserError."""
    if not options:
        return exp
    from afc_hil.faults import FaultError
    from afc_hil.faults.experiment import with_cli_faults

    try:
        return with_cli_faults(exp, options)
    except FaultError as exc:
        raise UserError(str(exc)) from None


def cosim_faults(exp, options: list[str]):
    """:func:`cli_faults`, refusing bus and process faults (they need the rig: ``afc-hil hil``)."""
    exp = cli_faults(exp, options)
    rig_only = [f.label() for f in exp.faults if f.family in ("bus", "process")]
    if rig_only:
        raise UserError(f"fault(s) {', '.join(rig_only)} act on the bus or a node: run them with 'afc-hil hil'")
    return exp


@COMMANDS.register("faults")
def add_faults(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("faults", help="run a fault campaign: faults x strengths x controllers x seeds")
    p.add_argument("campaign", type=Path, help="campaign file (TOML, docs/faults.md)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: one per core)")
    p.add_argument("--resume", action="store_true", help="keep the finished points in --out and run only the others")
    p.set_defaults(func=faults_command)


def faults_command(args: argparse.Namespace) -> int:
    from afc_hil.sweeps.engine import run_sweep
    from afc_hil.sweeps.executors import ExecutorOptions
    from afc_hil.sweeps.spec import SweepError, load_sweep

    check_output_folder(args.out)
    campaign = _load(args.campaign)
    rows = []
    for i, fault in enumerate(campaign["faults"]):
        folder = args.out / f"{i + 1}-{fault['kind']}-{fault['target']}"
        if _family(fault) == "bus":
            rows += _rig_points(campaign, fault, args.campaign.parent, folder, args.resume)
            continue
        sweep_file = _translate(campaign, fault, args.campaign.parent, folder)
        try:
            sweep = load_sweep(sweep_file)
        except SweepError as exc:
            raise UserError(f"{args.campaign}: [[faults]] #{i + 1}: {exc}") from exc
        outcome = run_sweep(sweep, folder, "processes", ExecutorOptions(args.workers, None), "none", args.resume)
        label = f"{fault['kind']}:{fault['target']}"
        strength = _strength_name(fault)
        for row in outcome.table.to_pylist():
            rows.append({"fault": label, "strength_param": strength, "strength": row.get(strength, 0.0), **row})
        print(f"{label}: {outcome.points} points ({outcome.ran} run now, {outcome.failed} failed)")
    parquet, csv = _write(rows, args.out, campaign["success"])
    figure = survival_map(rows, f"rule_{campaign['success']}", args.out / "survival_map.png", campaign["name"])
    for path in (parquet, csv, figure):
        print(f"wrote {path}")
    return 0


def _load(path: Path) -> dict:
    from afc_hil.faults import FAULTS, FaultError, make_fault

    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: cannot read it ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{path}: not valid TOML: {exc}") from None
    for key in data:
        if key not in _CAMPAIGN_KEYS:
            raise UserError(f"{path}: unknown key {key!r} (known: {', '.join(_CAMPAIGN_KEYS)})")
    for key in ("name", "experiments", "faults", "rules", "success"):
        if key not in data:
            raise UserError(f"{path}: missing key {key!r}")
    if data["success"] not in data["rules"]:
        raise UserError(f"{path}: success rule {data['success']!r} is not in [rules]")
    for i, fault in enumerate(data["faults"]):
        where = f"{path}: [[faults]] #{i + 1}"
        try:
            fixed = {k: v for k, v in fault.items()
                     if k not in ("kind", "target", "start_s", "duration_s", "strengths", "strength")}
            make_fault(fault.get("kind"), fault.get("target"), fault.get("start_s", 0.0),
                       fault.get("duration_s", math.inf), fixed, where)
            kind = FAULTS.get(fault["kind"])
        except FaultError as exc:
            raise UserError(str(exc)) from None
        if kind.family == "process":
            raise UserError(f"{where}: {fault['kind']!r} is a process fault; campaigns run sensor, actuator and bus faults")
        strengths = fault.get("strengths", [])
        if "strength" in fault and fault["strength"] not in kind.parameters():
            raise UserError(f"{where}: 'strength' {fault['strength']!r} is not a parameter of {fault['kind']!r} "
                            f"(known: {', '.join(kind.parameters()) or 'none'})")
        if kind.strength is None and "strength" not in fault and strengths:
            raise UserError(f"{where}: {fault['kind']!r} has no strength parameter; leave 'strengths' out")
        if not isinstance(strengths, list) or not all(isinstance(s, (int, float)) and not isinstance(s, bool)
                                                      for s in strengths):
            raise UserError(f"{where}: 'strengths' must be a list of numbers, got {strengths!r}")
    return data


def _family(fault: dict) -> str:
    from afc_hil.faults import FAULTS

    return FAULTS.get(fault["kind"]).family


def _rig_points(campaign: dict, fault: dict, base: Path, folder: Path, resume: bool) -> list[dict]:
    """A bus fault's points: each an ``afc-hil hil --lockstep --transport virtual`` run in this
    process (the two nodes as threads, no wall clock), its metrics read from its folder; with
    ``resume`` a point whose ``metrics.json`` exists is not run again."""
    from afc_hil.experiment.loading import ExperimentError, load_experiment
    from afc_hil.sweeps.points import replicate_seeds
    from afc_hil.sweeps.rules import parse_rule

    rules = [parse_rule(name, text) for name, text in campaign["rules"].items()]
    strength = _strength_name(fault)
    fixed = {k: v for k, v in fault.items() if k not in ("kind", "target", "strengths", "strength")}
    label = f"{fault['kind']}:{fault['target']}"
    rows = []
    for name in campaign["experiments"]:
        try:
            exp = load_experiment((base / name).resolve())
        except ExperimentError as exc:
            raise UserError(str(exc)) from None
        seeds = campaign.get("seeds", 1)
        for value in fault.get("strengths") or [None]:
            for seed in (replicate_seeds(exp.seed, seeds) if isinstance(seeds, int) else seeds):
                params = {**fixed, **({strength: value} if value is not None else {})}
                option = f"{fault['kind']}:{fault['target']}:" + ",".join(f"{k}={v}" for k, v in params.items())
                out = folder / "points" / f"{exp.name}-{strength}{value}-seed{seed}"
                metrics, error = _hil_point(exp.path, campaign, option, seed, out, resume)
                env = {strength: value, "seed": seed, **metrics}
                row = {"fault": label, "strength_param": strength, "strength": value if value is not None else 0.0,
                       "experiment": exp.name,
                       "controller": exp.controller_id, "conditions": campaign.get("conditions", "implementation"),
                       "seed": seed, "error": error, **metrics}
                row.update({f"rule_{r.name}": (r.verdict(env) if not error else None) for r in rules})
                rows.append(row)
        print(f"{label} on {exp.name}: {len(fault.get('strengths') or [None])} strengths done")
    return rows


def _hil_point(experiment: Path, campaign: dict, option: str, seed: int, out: Path, resume: bool):
    """Run one rig point (or take its finished metrics); returns (metrics, error)."""
    import contextlib
    import io

    from afc_hil.cli import main
    from afc_hil.review.metrics import metrics_from_json

    done = out / "metrics.json"
    if not (resume and done.exists()):
        argv = ["hil", str(experiment), "--lockstep", "--transport", "virtual", "--out", str(out), "--seed", str(seed),
                "--conditions", campaign.get("conditions", "implementation"),
                "--disturbance", campaign.get("disturbance", "nominal"), "--fault", option]
        if "duration_s" in campaign:
            argv += ["--duration", str(campaign["duration_s"])]
        log = io.StringIO()
        with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
            code = main(argv)
        if code != 0:
            lines = [line for line in log.getvalue().splitlines() if line.strip()]
            return {}, f"exit {code}: {lines[-1] if lines else ''}"
    return metrics_from_json(done.read_text()), ""


def _strength_name(fault: dict) -> str:
    """The parameter the campaign varies: the table's ``strength``, else the kind's own."""
    from afc_hil.faults import FAULTS

    return fault.get("strength") or FAULTS.get(fault["kind"]).strength or "strength"


def _toml(value) -> str:
    from afc_hil.faults.spec import toml_value

    return toml_value(value)


def _translate(campaign: dict, fault: dict, base: Path, folder: Path) -> Path:
    """Write the fault's experiment copies and sweep file under ``folder``; return the sweep file."""
    from afc_hil.experiment.loading import ExperimentError, load_experiment

    (folder / "experiments").mkdir(parents=True, exist_ok=True)
    table = {k: v for k, v in fault.items() if k not in ("strengths", "strength")}
    strengths = fault.get("strengths") or [0.0]
    strength = _strength_name(fault)
    files = []
    for name in campaign["experiments"]:
        source = (base / name).resolve()
        try:
            exp = load_experiment(source)
        except ExperimentError as exc:
            raise UserError(str(exc)) from None
        text = exp.text + "\n\n[[faults]]  # added by afc-hil faults\n" + "".join(
            f"{k} = {_toml(v)}\n" for k, v in table.items())
        target = folder / "experiments" / source.name
        target.write_text(text, encoding="utf-8")
        files.append(target)
    conditions = campaign.get("conditions", "implementation")
    lines = [f"name = {_toml(campaign['name'] + '-' + fault['kind'])}",
             f"experiments = {_toml([str(f) for f in files])}",
             f"conditions = {_toml(conditions)}",
             f"disturbance = {_toml(campaign.get('disturbance', 'nominal'))}",
             f"seeds = {_toml(campaign.get('seeds', 1))}",
             f"success = {_toml(campaign['success'])}"]
    if "duration_s" in campaign:
        lines.append(f"duration_s = {_toml(campaign['duration_s'])}")
    if fault.get("strengths"):
        lines += ["", "[[axes]]", f"path = {_toml(_axis_path(fault, files[0], conditions, strength))}",
                  f"name = {_toml(strength)}", f"values = {_toml([float(s) for s in strengths])}"]
    lines += ["", "[rules]", *(f"{k} = {_toml(v)}" for k, v in campaign["rules"].items())]
    path = folder / "sweep.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _axis_path(fault: dict, experiment: Path, conditions: str, strength: str) -> str:
    """The sweep path of the fault stage's strength field (the stage's place in its chain)."""
    from afc_hil.experiment.loading import load_experiment
    from afc_hil.faults import FAULTS

    cond = load_experiment(experiment).condition(conditions)
    if FAULTS.get(fault["kind"]).family == "sensor":
        return f"conditions.{conditions}.sensors.{fault['target']}.0.{strength}"
    chain = cond.actuator if fault["target"] == "actuator" else cond.actuators[fault["target"]]
    where = "actuator" if fault["target"] == "actuator" else f"actuators.{fault['target']}"
    return f"conditions.{conditions}.{where}.{len(chain) - 1}.{strength}"


def _write(rows: list[dict], out: Path, success: str) -> tuple[Path, Path]:
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    columns = sorted({k for r in rows for k in r}, key=lambda k: (k not in ("fault", "strength_param", "strength"), k))
    table = pa.table({c: [_cell(r.get(c)) for r in rows] for c in columns})
    parquet, csv = out / "points.parquet", out / "points.csv"
    pq.write_table(table, parquet)
    pacsv.write_csv(table, csv)
    return parquet, csv


def _cell(value):
    return None if value is None else (value if isinstance(value, (bool, int, float)) else str(value))


def survival_map(rows: list[dict], rule: str, path: Path, title: str) -> Path:
    """Per controller, the fraction of seeds whose success rule holds, per fault (rows) and
    strength (columns, in increasing order): the report's figure style."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from afc_hil.sessions.atomic import atomic_path

    controllers = sorted({r["controller"] for r in rows})
    faults = list(dict.fromkeys(r["fault"] for r in rows))
    levels = {f: sorted({r["strength"] for r in rows if r["fault"] == f}) for f in faults}
    width = max(len(v) for v in levels.values())
    fig, axes = plt.subplots(1, len(controllers), figsize=(3.4 * len(controllers) + 2.4, 0.5 * len(faults) + 1.6),
                             squeeze=False, constrained_layout=True)
    for ax, controller in zip(axes[0], controllers):
        grid = [[math.nan] * width for _ in faults]
        for i, f in enumerate(faults):
            for j, s in enumerate(levels[f]):
                got = [r[rule] for r in rows if r["controller"] == controller and r["fault"] == f and r["strength"] == s
                       and r.get(rule) is not None]
                grid[i][j] = sum(map(bool, got)) / len(got) if got else math.nan
        image = ax.imshow(grid, vmin=0.0, vmax=1.0, cmap="RdYlGn", aspect="auto")
        for i, f in enumerate(faults):
            for j, s in enumerate(levels[f]):
                ax.text(j, i, f"{s:g}", ha="center", va="center", fontsize=7)
        ax.set_title(controller, fontsize=9)
        names = [f"{f} ({next(r['strength_param'] for r in rows if r['fault'] == f)})" for f in faults]
        ax.set_yticks(range(len(faults)), names if ax is axes[0][0] else [""] * len(faults))
        ax.set_xticks(range(width), [str(j + 1) for j in range(width)])
        ax.set_xlabel("strength level (value in the cell)")
    fig.colorbar(image, ax=axes[0].tolist(), label=f"fraction of seeds: {rule.removeprefix('rule_')}")
    fig.suptitle(f"{title}: survival map")
    try:
        with atomic_path(path) as temporary:
            fig.savefig(temporary, dpi=110, format="png")
    finally:
        plt.close(fig)
    return path


def rig_faults(exp, options: list[str], spec, out: Path):
    """``afc-hil hil`` / ``rig``: ``exp`` with the ``--fault`` faults, and the node spec the nodes
    load: the experiment file itself, or (with ``--fault``) a copy with the faults appended as
    ``[[faults]]``, written as ``out/experiment_with_faults.toml`` (the nodes read only files)."""
    import dataclasses

    from afc_hil.faults.rig import experiment_copy_text

    with_cli = cli_faults(exp, options)
    if not options:
        return with_cli, spec
    added = with_cli.faults[len(exp.faults):]
    out.mkdir(parents=True, exist_ok=True)
    copy = out / "experiment_with_faults.toml"
    copy.write_text(experiment_copy_text(exp.text, added), encoding="utf-8")
    return with_cli, dataclasses.replace(spec, experiment=copy)


def record_rig_faults(data, session: Path, faults, happened=None) -> None:
    """Add the ``/faults`` channel and ``faults`` metadata to a merged rig session (rewritten in
    place, under a temporary name); no faults: nothing is touched. ``happened``: the ticks a
    fault really had, by its index (:func:`afc_hil.faults.record.events`)."""
    from afc_hil.faults.record import annotate
    from afc_hil.sessions.mcap_log import READ_STATUS_KEY, McapSessionWriter

    if not faults:
        return
    annotate(data, faults, happened=happened)
    writer = McapSessionWriter(session)  # written under a temporary name, renamed when done
    names = {n: tuple(f for f in c if f != "t") for n, c in data.channels.items()}
    writer.start({k: v for k, v in data.metadata.items() if k != READ_STATUS_KEY}, names)
    try:
        for name, fields in names.items():  # channel by channel, as the merge writes them
            channel = data.channels[name]
            for k, t in enumerate(channel["t"].tolist()):
                writer.record(t, {name: {f: _scalar(channel[f][k]) for f in fields}})
    finally:
        writer.finish()


def _scalar(value):
    return value if isinstance(value, str) else float(value)


def node_spec(spec, options: list[str], folder: Path):
    """``afc-hil rig --fault``: the node's spec loading a copy of the file with the faults (in
    ``folder``, the session's); no ``--fault``: ``spec`` itself."""
    from afc_hil.experiment.loading import ExperimentError, load_experiment

    if not options:
        return spec
    try:
        exp = load_experiment(spec.experiment)
    except ExperimentError as exc:
        raise UserError(str(exc)) from None
    restarts = [f.label() for f in cli_faults(exp, options).faults[len(exp.faults):] if f.kind == "controller_restart"]
    if restarts:
        raise UserError(f"fault(s) {', '.join(restarts)}: the controller is restarted by 'afc-hil hil', "
                        "which starts it; a rig node alone cannot")
    return rig_faults(exp, options, spec, folder)[1]
