"""The dependency direction of docs/reference/layout.md and of truthsim's own folders, and no import
cycle, checked on the source.

Layers, bottom up (each may import its own layer and the ones it lists, nothing else of the
project):

* ``truthsim.core`` (the input checks, YAML reading, the signal names, the plug-in registry
  mechanism) imports nothing of the project;
* ``tyres`` and ``maneuvers`` only ``truthsim.core``;
* ``observers.logs`` (log reading and checking): ``truthsim.core`` only, so no estimator and no
  simulator code;
* the observers' interface at the top of ``observers`` (``base``, ``ekf``, ``ukf``, ``model``,
  ``zoh``, ``installed``): ``truthsim.core`` and ``observers.logs``;
* ``observers.kernels``: those and ``tyres`` (the Dugoff formula), never an estimator class;
* ``observers.truth_free`` (consistency, divergence): ``truthsim.core`` and the interface;
* ``observers.estimators``: all of ``observers``, ``tyres`` and ``truthsim.core``, no simulator
  code (observers must run on a real log);
* the rest of ``truthsim`` wires them. Inside it the folders follow the data path: the
  foundations (``errors``, ``config``, ``vehicle``, ``sensor_settings``) < ``models`` <
  ``pipeline`` < ``output`` < ``study`` < ``api`` < ``cli`` (the package ``__init__`` exposes
  ``api`` lazily); a module may import its own layer and those below, never one above.

Imports inside functions and under ``if TYPE_CHECKING:`` count: a type hint is a dependency too.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("tyres", "maneuvers", "observers", "truthsim")
#: the layers by module prefix (the longest matching prefix decides)
LAYER_OF = {
    "truthsim.core": "core",
    "tyres": "tyres",
    "maneuvers": "maneuvers",
    "observers": "observer interface",
    "observers.logs": "log reading",
    "observers.kernels": "kernels",
    "observers.truth_free": "truth-free metrics",
    "observers.estimators": "estimators",
    "truthsim": "simulator",
}
INTERFACE = {"core", "log reading", "observer interface"}
ALLOWED = {
    "core": {"core"},
    "tyres": {"core", "tyres"},
    "maneuvers": {"core", "maneuvers"},
    "log reading": {"core", "log reading"},
    "observer interface": INTERFACE,
    "kernels": INTERFACE | {"kernels", "tyres"},  # tyres: the Dugoff formula, one home for it
    "truth-free metrics": INTERFACE | {"truth-free metrics"},
    "estimators": INTERFACE | {"kernels", "truth-free metrics", "estimators", "tyres"},
    "simulator": set(LAYER_OF.values()),
}
#: truthsim's layers, bottom up (module prefix -> rank)
TRUTHSIM_LAYERS = {
    "truthsim.core": -1,
    "truthsim.errors": 0,
    "truthsim.config": 0,
    "truthsim.vehicle": 0,
    "truthsim.worker_process": 0,  # a study worker's start: imports nothing of the project
    "truthsim.sensor_settings": 0,
    "truthsim.models": 1,
    "truthsim.pipeline": 2,
    "truthsim.output": 3,
    "truthsim.study": 4,
    "truthsim.twin": 4,
    "truthsim.tuning": 4,
    "truthsim.api_arguments": 5,  # the API's argument checks
    "truthsim.api_logs": 5,  # the API for a measurement file
    "truthsim.api": 5,
    "truthsim.cli_commands": 6,  # the sub-commands the parser of truthsim.cli names
    "truthsim.cli": 6,
    "truthsim": 7,  # the package __init__: the public API, loaded lazily
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def project_modules() -> dict[str, Path]:
    return {
        module_name(path): path
        for package in PACKAGES
        for path in sorted((ROOT / package).rglob("*.py"))
    }


def imported_modules(path: Path, known: set[str]) -> set[str]:
    """The project modules ``path`` imports (anywhere: at the top, inside functions and under
    ``if TYPE_CHECKING:``). ``from a import b`` counts as ``a.b`` when that is a module, else as
    ``a``; relative imports are resolved against the file's package."""
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                package = module_name(path if path.name == "__init__.py" else path.parent)
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module or ""
            for alias in node.names:
                candidate = f"{stem}.{alias.name}"
                found.add(candidate if candidate in known else stem)
    return {name for name in found if name.split(".")[0] in PACKAGES}


def layer(module: str) -> str:
    """The layer of a project module (:data:`LAYER_OF`, the longest matching prefix)."""
    matches = [prefix for prefix in LAYER_OF if module == prefix or
               module.startswith(prefix + ".")]  # fmt: skip
    return LAYER_OF[max(matches, key=len)]


@functools.cache
def import_graph() -> dict[str, set[str]]:
    modules = project_modules()
    known = set(modules)
    return {name: imported_modules(path, known) - {name} for name, path in modules.items()}


def truthsim_layer(module: str) -> int:
    matches = [prefix for prefix in TRUTHSIM_LAYERS if module == prefix or
               module.startswith(prefix + ".")]  # fmt: skip
    return TRUTHSIM_LAYERS[max(matches, key=len)]


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` (as a closed path), or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for target in sorted(graph.get(node, ())):
            if state.get(target) == 1:
                return path[path.index(target) :] + [target]
            if target not in state and (cycle := visit(target)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


@pytest.mark.parametrize("layer_name", sorted(ALLOWED))
def test_layer_imports_only_what_it_may(layer_name):
    graph = import_graph()
    modules = [name for name in graph if layer(name) == layer_name]
    assert modules
    for name in modules:
        extra = {layer(target) for target in graph[name]} - ALLOWED[layer_name]
        assert not extra, f"{name} imports {sorted(extra)}: " + ", ".join(
            sorted(target for target in graph[name] if layer(target) in extra)
        )


def test_truthsim_folders_import_only_downwards():
    graph = import_graph()
    for name, targets in graph.items():
        if layer(name) != "simulator":
            continue
        for target in targets:
            if layer(target) in {"simulator", "core"}:
                assert truthsim_layer(target) <= truthsim_layer(name), f"{name} -> {target}"


def test_no_import_cycle():
    assert find_cycle(import_graph()) is None


def test_the_checker_sees_imports_and_cycles(tmp_path):
    sample = tmp_path / "sample.py"
    sample.write_text(
        "import numpy\nfrom truthsim.vehicle import load_vehicle\nimport tyres.base\n"
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import maneuvers\n"
        "def f():\n    from observers.logs import tables\n"
    )
    found = imported_modules(sample, {"observers.logs.tables"})
    assert found == {"truthsim.vehicle", "tyres.base", "maneuvers", "observers.logs.tables"}
    assert layer("observers.logs.tables") == "log reading"
    assert layer("observers.base") == "observer interface"
    assert layer("truthsim.core.checks") == "core" and layer("truthsim.api") == "simulator"
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert truthsim_layer("truthsim.output.figures") > truthsim_layer("truthsim.models.base")


def test_every_package_of_the_project_is_installed():
    """A package left out of pyproject.toml's list works from the repository (and in an
    editable install) but not after ``pip install .``: every folder with an ``__init__.py``
    outside tests/ is listed."""
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+

    root = Path(__file__).resolve().parents[1]
    listed = set(
        tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {
        ".".join(init.parent.relative_to(root).parts)
        for init in root.glob("**/__init__.py")
        if init.parent.relative_to(root).parts[0]
        in {"truthsim", "observers", "tyres", "maneuvers"}
    }
    assert found <= listed, sorted(found - listed)


def test_no_top_level_checks_package():
    """The input checks live in the project's namespace (truthsim.core.checks), not as a
    top-level ``checks`` package in anyone's site-packages."""
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+

    packages = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "packages"
    ]
    assert "truthsim.core" in packages
    assert all(name.split(".")[0] in PACKAGES for name in packages)
    assert not (ROOT / "checks").exists()
