"""The layers depend downward only: coopskill_envs <- primitives <- baselines, with no import cycle.

The import graph is read from the source (`ast`), so it holds every import a module can make,
at its top level or inside a function, whether or not a test happens to run that function.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from collections.abc import Collection
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: The project's packages, lowest layer first: each may import only those before it.
LAYERS = ("coopskill_envs", "primitives", "baselines")
#: The folders of the env package, lowest first: a module imports only its own folder and those
#: before it. Its top-level modules (the versioned entry points, `vector`, `rollout`, `play`,
#: the package itself) sit above them all; `scripted` (the planners, which no env uses) above the tasks.
ENV_FOLDERS = ("core", "arenas", "robots", "skill_envs", "tasks", "scripted")
#: The floors of the baselines' folders, lowest first: the run layer (files, episodes,
#: checkpoints, evaluation, the `Method` contract), the envs that wrap tasks for the trainers, the
#: algorithms' parts (SAC, PPO: side by side, neither imports the other), then the methods on top
#: (the package's top-level modules, one per ``python -m baselines.<method>``).
BASELINE_FLOORS = {"run": 0, "envs": 1, "sac": 2, "ppo": 2}
#: Libraries of the trainers, which the env layer must not import anywhere.
TRAINER_LIBRARIES = ("torch", "stable_baselines3", "sb3_contrib", "supersuit", "ray")


def project_modules() -> dict[str, Path]:
    """Dotted name -> source file of every module of the project's packages."""
    modules = {}
    for package in LAYERS:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join(parts)] = path
    return modules


def imported_names(module: str, path: Path, modules: Collection[str] = (), *,
                   type_checking: bool = False) -> set[str]:
    """Every dotted name ``module`` imports, anywhere in its source but under ``if TYPE_CHECKING``
    (there too with ``type_checking``). ``from a import b`` gives ``a.b`` where that is one of
    ``modules``, else ``a``."""
    is_package = path.name == "__init__.py"
    names = set()
    tree = ast.parse(path.read_text(), filename=str(path))
    # Imports under `if TYPE_CHECKING:` are for type checkers only and never run.
    type_only = set() if type_checking else {
        id(inner) for node in ast.walk(tree)
        if isinstance(node, ast.If) and ast.unparse(node.test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING")
        for inner in ast.walk(node)
    }
    for node in ast.walk(tree):
        if id(node) in type_only:
            continue
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = module.split(".")[: len(module.split(".")) - node.level + is_package]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                names.add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base)
    return names


def import_graph(*, type_checking: bool = False) -> dict[str, set[str]]:
    """Project module -> the project modules it imports explicitly (a package's ``__init__``
    that runs on the way to a submodule is not counted: every submodule would loop with it);
    with ``type_checking``, the imports under ``if TYPE_CHECKING`` too."""
    modules = project_modules()
    graph = {}
    for module, path in modules.items():
        names = imported_names(module, path, modules, type_checking=type_checking)
        graph[module] = {name for name in names if name in modules} - {module}
    return graph


def cycles(graph: dict[str, set[str]]) -> set[frozenset[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: set[frozenset[str]] = set()

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for successor in sorted(graph[node]):
            if successor not in index:
                visit(successor)
                low[node] = min(low[node], low[successor])
            elif successor in on_stack:
                low[node] = min(low[node], index[successor])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                found.add(frozenset(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_the_graph_sees_imports_inside_functions():
    """The graph reader itself: a function-level import is an edge, and a cycle is found."""
    graph = import_graph()
    assert "primitives" in graph["baselines.envs.hierarchy"]  # `import primitives` inside a function
    assert "primitives.objectives" in graph["primitives.agent"]  # `from primitives import objectives`
    assert "primitives" not in graph["primitives.agent"]
    assert "primitives.config" not in graph["primitives.objectives.base"]  # under TYPE_CHECKING
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == {frozenset("abc")}


def test_no_import_cycle():
    assert cycles(import_graph()) == set()


def test_no_import_cycle_even_for_type_checkers():
    """An import under TYPE_CHECKING is a dependency of the code's meaning, if not of its running."""
    assert cycles(import_graph(type_checking=True)) == set()


def test_layers_import_only_the_layers_below():
    upward = sorted(
        (module, name)
        for module, names in import_graph().items()
        for name in names
        if LAYERS.index(name.split(".")[0]) > LAYERS.index(module.split(".")[0])
    )
    assert upward == []


def env_floor(module: str) -> int:
    """The height of an env-package module: its folder's index in ENV_FOLDERS, or above them all."""
    parts = module.split(".")
    return ENV_FOLDERS.index(parts[1]) if len(parts) > 1 and parts[1] in ENV_FOLDERS else len(ENV_FOLDERS)


def baselines_floor(module: str) -> int:
    """The height of a baselines module: its folder's floor, or the top for the methods (and the
    package itself, which `compare` imports to find them)."""
    parts = module.split(".")
    top = max(BASELINE_FLOORS.values()) + 1
    return BASELINE_FLOORS.get(parts[1], top) if len(parts) > 1 else top


@pytest.mark.parametrize("package, floor", [("coopskill_envs", env_floor), ("baselines", baselines_floor)])
def test_the_folders_inside_each_package_import_only_their_own_and_those_below(package, floor):
    """Counting imports under TYPE_CHECKING too: a type a lower folder names is still its concern."""
    upward = sorted(
        (module, name)
        for module, names in import_graph(type_checking=True).items() if module.split(".")[0] == package
        for name in names
        if name.split(".")[0] == package and floor(name) > floor(module)
    )
    assert upward == []


def test_the_baselines_floors_are_its_folders():
    folders = {path.name for path in (ROOT / "baselines").iterdir() if (path / "__init__.py").is_file()}
    assert folders == set(BASELINE_FLOORS)


def test_the_env_package_has_no_cycle_even_for_type_checkers():
    graph = import_graph(type_checking=True)
    env = {module: {name for name in names if name.startswith("coopskill_envs")}
           for module, names in graph.items() if module.startswith("coopskill_envs")}
    assert cycles(env) == set()


def test_the_env_layer_imports_no_trainer_library_anywhere():
    modules = project_modules()
    found = sorted(
        (module, name)
        for module, path in modules.items() if module.split(".")[0] == "coopskill_envs"
        for name in imported_names(module, path) if name.split(".")[0] in TRAINER_LIBRARIES
    )
    assert found == []


@pytest.mark.parametrize("code", [
    "import coopskill_envs",
    # Every module of the env layer, and a skill env made through Gymnasium's registry.
    "import pkgutil, coopskill_envs, importlib\n"
    "for m in pkgutil.walk_packages(coopskill_envs.__path__, 'coopskill_envs.'):\n"
    "    importlib.import_module(m.name)\n"
    "import gymnasium\n"
    "env = gymnasium.make('coopskill/AntSkill-v0'); env.reset(seed=0); env.step(env.action_space.sample())",
])
def test_importing_the_env_layer_loads_no_trainer(code):
    check = "\nimport sys\nprint(sorted({m.split('.')[0] for m in sys.modules} & set(%r)))" % (
        (*TRAINER_LIBRARIES, "primitives", "baselines"),
    )
    result = subprocess.run([sys.executable, "-c", code + check], capture_output=True, text=True,
                            cwd=ROOT, check=True)
    assert result.stdout.strip().splitlines()[-1] == "[]"


@pytest.mark.parametrize("module", ["coopskill_envs", "coopskill_envs.core.checks",
                                    "coopskill_envs.core.errors"])
def test_importing_the_package_or_a_light_module_loads_no_task_nor_mujoco(module):
    """PEP 562: a versioned module, and its task, load when first asked for; the names are
    registered without them (the skill envs' too, without their robots), and
    ``coopskill_envs.<task>_v<N>`` still gives the module."""
    code = (f"import sys, {module}\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'mujoco' or m.startswith(\n"
            "    ('coopskill_envs.tasks', 'coopskill_envs.two_', 'coopskill_envs.robots'))))\n"
            "import coopskill_envs\n"
            "print(coopskill_envs.two_ant_reach_v0.__name__, 'two_ant_reach_v0' in dir(coopskill_envs))\n"
            "print('coopskill_envs.tasks.two_ant_reach' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                            check=True)
    assert result.stdout.splitlines() == ["[]", "coopskill_envs.two_ant_reach_v0 True", "True"]
