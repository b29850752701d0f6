"""Nothing the bench reads from a file or the bus is unpickled or evaluated: an ``ast`` walk of
every module of the bench (and its benchmarks) for the calls that run data as code, with the
few legitimate uses allowed by name and reason."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TREES = ("afc_hil", "plant_emulators", "benchmarks")

#: Module functions that turn bytes or text into objects or code: (module, function).
MODULE_CALLS = {
    ("pickle", "load"), ("pickle", "loads"), ("pickle", "Unpickler"), ("marshal", "load"), ("marshal", "loads"),
    ("shelve", "open"), ("dill", "load"), ("dill", "loads"), ("cloudpickle", "load"), ("cloudpickle", "loads"),
    ("joblib", "load"), ("yaml", "load"), ("yaml", "unsafe_load"), ("pandas", "read_pickle"),
    ("torch", "load"), ("runpy", "run_path"), ("runpy", "run_module"),
}
#: Builtins that run text as code.
BUILTINS = {"eval", "exec", "compile", "__import__"}
#: Methods that run a file as code whatever their receiver (``spec.loader.exec_module``).
ANY_RECEIVER = {"exec_module"}

#: (file, call, how many) -> why it is not a data path.
ALLOWED = {
    ("afc_hil/sessions/writer_process.py", "pickle.loads", 2):
        "the run's own process to the writer child it started, over an os.pipe() only they hold; "
        "no file or bus byte is unpickled",
    ("afc_hil/experiment/user_models.py", "exec_module", 1):
        "a user's controller module, from the python_path the experiment file names: the user's own "
        "code run with the user's rights, by design (docs/user_models.md)",
    ("benchmarks/session_writer.py", "pickle.loads", 2):
        "the benchmark times unpickling the batches it pickled itself a line before, in memory, "
        "as the run's process sends them to its writer",
    ("benchmarks/master_overhead.py", "exec_module", 1):
        "the benchmark loads the pre-split instruments from a git worktree of the project itself",
    ("benchmarks/master_overhead.py", "exec", 1):
        "the benchmark compiles the pre-split master.py from a git worktree of the project itself",
    ("benchmarks/master_overhead.py", "compile", 1):
        "the benchmark compiles the pre-split master.py from a git worktree of the project itself",
}


def _aliases(tree: ast.Module) -> dict[str, tuple[str, str]]:
    """Local names of imported modules and functions: ``import pickle as pk`` -> {"pk": ("pickle", "")},
    ``from pickle import loads as l`` -> {"l": ("pickle", "loads")}."""
    names = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                names[alias.asname or alias.name] = (alias.name.split(".")[0], "")
        elif isinstance(node, ast.ImportFrom) and node.module:
            for alias in node.names:
                names[alias.asname or alias.name] = (node.module.split(".")[0], alias.name)
    return names


def _dangerous(func: ast.expr, aliases: dict[str, tuple[str, str]]) -> str | None:
    """The dangerous call ``func`` names (``pickle.loads``, ``eval``, ``exec_module``), or None."""
    if isinstance(func, ast.Name):
        module, function = aliases.get(func.id, ("", func.id))
        if not module:
            return function if function in BUILTINS else None
        return f"{module}.{function}" if (module, function) in MODULE_CALLS else None
    if isinstance(func, ast.Attribute):
        if func.attr in ANY_RECEIVER:
            return func.attr
        if isinstance(func.value, ast.Name):
            module = aliases.get(func.value.id, (func.value.id, ""))[0]
            if (module, func.attr) in MODULE_CALLS:
                return f"{module}.{func.attr}"
            if module == "builtins" and func.attr in BUILTINS:
                return func.attr
    return None


def dangerous_calls(path: Path) -> list[str]:
    """Every dangerous call in ``path``, as ``module.function``, a builtin's or a method's name."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    aliases = _aliases(tree)
    calls = (_dangerous(node.func, aliases) for node in ast.walk(tree) if isinstance(node, ast.Call))
    return [c for c in calls if c]


def _sources() -> list[Path]:
    return sorted(p for tree in TREES for p in (ROOT / tree).rglob("*.py"))


def test_nothing_is_unpickled_or_evaluated_outside_the_allowed_uses():
    found: dict[tuple[str, str], int] = {}
    for path in _sources():
        for call in dangerous_calls(path):
            key = (str(path.relative_to(ROOT)), call)
            found[key] = found.get(key, 0) + 1
    allowed = {(f, c): n for f, c, n in ALLOWED}
    unexpected = {k: n for k, n in found.items() if allowed.get(k) != n}
    assert not unexpected, f"calls that run data as code, not allowed (or more of them than allowed): {unexpected}"
    assert set(found) == set(allowed), f"allowed uses that are gone (remove them from ALLOWED): {set(allowed) - set(found)}"


def test_the_walk_finds_what_it_looks_for(tmp_path):
    source = tmp_path / "bad.py"
    source.write_text("import pickle, marshal, re, builtins\nimport pickle as pk\nfrom pickle import loads as l\n"
                      "import yaml\ndef f(b, s):\n    pickle.loads(b); pk.load(b); l(b); marshal.loads(b)\n"
                      "    eval(s); exec(s); builtins.eval(s)\n    yaml.load(s)\n    m.loader.exec_module(x)\n"
                      "    re.compile(s); json.loads(s); x.load(s)\n")
    assert sorted(dangerous_calls(source)) == sorted(["pickle.loads", "pickle.load", "pickle.loads", "marshal.loads",
                                                      "eval", "exec", "eval", "yaml.load", "exec_module"])
