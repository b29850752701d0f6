"""The wings import one way (docs/architecture.md "Which way the imports run").

Every import statement of every module of the two packages (function-local ones included) is
read with :mod:`ast` and checked against the layer table below: a module may import its own
wing, any wing below it, and the leaves; nothing above. The test fails naming the module, the
line and the import that runs the wrong way.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Leaves: import nothing of the project but ``afc_hil.registry`` (and, for ``afc_hil.can``'s
#: users, nothing at all of the rest).
LEAVES = ("afc_hil.registry", "afc_hil.fuzzy", "afc_hil.can", "afc_hil.realtime", "afc_hil.stacks")

#: (wing, rank): a module may import wings of lower or equal rank. ``afc_hil.controllers`` and
#: ``plant_emulators`` are the two sides of the bench and may not import each other.
LAYERS = {
    "plant_emulators": 1,
    "afc_hil.controllers": 1,
    "afc_hil.faults": 1.5,
    "afc_hil.sessions": 2,
    "afc_hil.loop": 3,
    "afc_hil.experiment": 4,
    "afc_hil.review": 5,
    "afc_hil.profiles": 6,
    "afc_hil.sweeps": 6.5,
    "afc_hil.reproduction": 7,
    "afc_hil.rig": 7,
    "afc_hil.live": 7,
    "afc_hil.commands": 8,
    "afc_hil.cli": 8,
}

#: Modules that are leaves by themselves (not their sub-modules): the package root holds only
#: ``__version__``; ``afc_hil.profiles`` is the lazy table that finds a plant's profile module
#: by name (the profile modules below it sit in the profiles wing).
EXACT_LEAVES = ("afc_hil", "afc_hil.profiles")

#: Pairs of equal rank that must still not import each other.
FORBIDDEN = {("plant_emulators", "afc_hil.controllers"), ("afc_hil.controllers", "plant_emulators")}


def wing_of(module: str) -> str | None:
    if module in EXACT_LEAVES or module == "afc_hil.__version__":
        return module.removesuffix(".__version__")
    for leaf in LEAVES:
        if module == leaf or module.startswith(leaf + "."):
            return leaf
    best = None
    for wing in LAYERS:
        if (module == wing or module.startswith(wing + ".")) and (best is None or len(wing) > len(best)):
            best = wing
    return best


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def is_module(dotted: str) -> bool:
    """True if ``dotted`` is a module or package of the tree (``from afc_hil.profiles import
    ProfileField`` imports a name of the leaf, ``from afc_hil.profiles import tank_process`` a module)."""
    path = ROOT.joinpath(*dotted.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def imports(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module) of every import in ``path``, relative ones resolved."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.append((node.lineno, target))
            found += [(node.lineno, f"{target}.{a.name}") for a in node.names if is_module(f"{target}.{a.name}")]
    return [(line, m) for line, m in found if m.split(".")[0] in ("afc_hil", "plant_emulators")]


def allowed(src: str, dst: str) -> bool:
    s, d = wing_of(src), wing_of(dst)
    if d is None:
        return True
    if src in EXACT_LEAVES:  # a leaf by itself: not even the modules of its own folder
        return dst == src or d == "afc_hil.registry"
    if dst in EXACT_LEAVES:
        return True
    if s == d:
        return True
    if s in LEAVES:
        return d == "afc_hil.registry"
    if d in LEAVES:
        return True
    if (s, d) in FORBIDDEN:
        return False
    return LAYERS[d] <= LAYERS[s] if s in LAYERS else False


def sources() -> list[Path]:
    return sorted(p for pkg in ("afc_hil", "plant_emulators") for p in (ROOT / pkg).rglob("*.py"))


def test_every_module_belongs_to_a_wing() -> None:
    assert [module_name(p) for p in sources() if wing_of(module_name(p)) is None] == []


@pytest.mark.parametrize("path", sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_run_down_the_wings(path: Path) -> None:
    src = module_name(path)
    wrong = [f"{path.relative_to(ROOT)}:{line} imports {dst} ({wing_of(src)} may not import {wing_of(dst)})"
             for line, dst in imports(path) if not allowed(src, dst)]
    assert wrong == []


def test_the_checker_catches_a_wrong_way_import(tmp_path: Path) -> None:
    # the rule itself: review may read sessions, a session module may not read review
    assert allowed("afc_hil.review.metrics", "afc_hil.sessions.data")
    assert not allowed("afc_hil.sessions.data", "afc_hil.review.metrics")
    assert not allowed("afc_hil.controllers.base", "plant_emulators.plant")
    assert not allowed("afc_hil.fuzzy.mamdani", "afc_hil.controllers.base")
    # the profiles' table is a leaf; the profile modules beside it are the profiles wing
    assert allowed("afc_hil.review.metrics", "afc_hil.profiles")
    assert allowed("plant_emulators.models", "afc_hil.profiles")
    assert not allowed("afc_hil.review.metrics", "afc_hil.profiles.tank_process")
    assert not allowed("afc_hil.profiles", "afc_hil.profiles.plant_profile")
    assert not allowed("afc_hil.profiles", "afc_hil.experiment.conditions")
    assert allowed("afc_hil.profiles.tank_process", "afc_hil.review.metrics")
    assert not allowed("afc_hil.profiles.tank_process", "afc_hil.reproduction.sections")
    # the sweeps sit between the profiles and the reproduction
    assert allowed("afc_hil.sweeps.engine", "afc_hil.profiles.tank_process")
    assert allowed("afc_hil.reproduction.sweep", "afc_hil.sweeps.pool")
    assert not allowed("afc_hil.sweeps.engine", "afc_hil.reproduction.sweep")
    assert not allowed("afc_hil.profiles.tank_process", "afc_hil.sweeps.engine")
