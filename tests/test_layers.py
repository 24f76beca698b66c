"""The package's shape: imports run down the layers, no module imports itself round a cycle, modules stay short.

Every import of every module counts, at the top and inside functions (and under
``TYPE_CHECKING``), as the ``ast`` of the source shows it.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "pingpong_irl"

LAYERS = (
    ("errors", "_version"),  # shared by every layer: the exceptions, the version
    ("fileio", "scenarios", "parameters", "parallel"),  # safe outputs, the built-in
    # scenarios (data), the declarative parameter checks, where parallel work runs (local or a Dask cluster)
    ("table",),
    ("strokes",),
    ("features", "windows", "players", "rallies"),  # players: who plays in a stroke table (counts, handedness);
    # rallies: rally rules on a stroke table (a failed return credits the ball before it)
    ("ballistics",),
    ("sim", "loaders"),
    ("irl",),
    ("cluster",),
    ("testing",),  # helpers for tests and users: may use anything below the studies
    ("studies",),
    ("report",),
    ("cli",),
)
"""From the bottom up: a module may import its own part and the parts of lower layers, never a higher layer or
a sibling on its own layer (``sim`` and ``loaders``, ``features`` and ``windows``). Parts that do not exist yet
have their place already."""

MAX_LINES = 420
KNOWN_LONG: set[str] = set()  # no module is allowed over the limit

WINDOWS_MAY_IMPORT = {"__future__", "numpy", "pandas", "pingpong_irl.errors", "pingpong_irl.strokes"}
"""Windows are a feature-level concept: nothing heavier than numpy and pandas (no solver, no simulator)."""


def test_no_module_imports_a_higher_layer_or_a_sibling():
    graph = import_graph()
    assert len(graph) > 50  # the whole package was read
    assert layer_violations(graph) == []


def test_no_import_cycle_between_modules():
    assert import_cycles(import_graph()) == []


def test_windows_import_only_numpy_pandas_errors_and_strokes():
    imported = imports_of(PACKAGE / "windows.py", "pingpong_irl.windows", internal_only=False)
    assert imported <= WINDOWS_MAY_IMPORT, sorted(imported - WINDOWS_MAY_IMPORT)


def test_no_module_is_longer_than_the_limit():
    too_long = {str(path.relative_to(PACKAGE)): n for path in PACKAGE.rglob("*.py")
                if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert set(too_long) - KNOWN_LONG == set(), too_long
    assert KNOWN_LONG <= set(too_long), "a known exception is short enough now: remove it from KNOWN_LONG"


def test_importing_the_package_loads_only_the_stroke_table_stack():
    # A fresh interpreter: the estimators, the simulator and the report load on first use (see the package's
    # front), so that `import pingpong_irl` costs about what pandas costs (docs/design.md §1).
    heavy = ("scipy", "sklearn", "cvxpy", "pymunk", "matplotlib", "joblib", "jinja2", "tqdm", "threadpoolctl")
    code = f"import sys, pingpong_irl; print(','.join(m for m in {heavy!r} if m in sys.modules))"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == ""


# --- the checks themselves can fail ---------------------------------------------------------

def test_the_layer_check_finds_upward_and_sibling_imports():
    graph = {"pingpong_irl.table": {"pingpong_irl.irl.base"},  # up
             "pingpong_irl.sim.rally": {"pingpong_irl.loaders.tt3d", "pingpong_irl.sim.physics"},  # sibling; own part
             "pingpong_irl.windows": {"pingpong_irl.features"},  # sibling
             "pingpong_irl.irl.base": {"pingpong_irl.strokes", "pingpong_irl"},  # down; the package's front
             "pingpong_irl.testing.tracks": {"pingpong_irl.studies.demo", "pingpong_irl.loaders.tt3d"}}
    assert layer_violations(graph) == [
        "pingpong_irl.irl.base imports pingpong_irl",
        "pingpong_irl.sim.rally imports pingpong_irl.loaders.tt3d",
        "pingpong_irl.table imports pingpong_irl.irl.base",
        "pingpong_irl.testing.tracks imports pingpong_irl.studies.demo",
        "pingpong_irl.windows imports pingpong_irl.features",
    ]


def test_the_cycle_check_finds_a_cycle_through_three_modules():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set()}
    assert import_cycles(graph) == [["a", "b", "c"]]


def test_relative_imports_resolve_to_modules_or_their_package(tmp_path):
    source = tmp_path / "rally.py"
    source.write_text("from __future__ import annotations\nfrom typing import TYPE_CHECKING\n"
                      "from ..ballistics import launch\nfrom .. import scenarios\n"
                      "if TYPE_CHECKING:\n    from .physics import BallState\n"
                      "def f():\n    from ..irl.base import IRLEstimator\n")
    assert imports_of(source, "pingpong_irl.sim.rally") == {
        "pingpong_irl.ballistics", "pingpong_irl.scenarios", "pingpong_irl.sim.physics", "pingpong_irl.irl.base"}


# --- helpers ----------------------------------------------------------------------------------

def module_name(path: Path) -> str:
    """Give the dotted name of a module file of the package (a package's ``__init__`` is the package)."""
    parts = ["pingpong_irl", *path.relative_to(PACKAGE).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Give every module of the package with the package modules it imports."""
    return {module_name(path): imports_of(path, module_name(path)) for path in sorted(PACKAGE.rglob("*.py"))}


def imports_of(path: Path, name: str, internal_only: bool = True) -> set[str]:
    """Give the modules that the module ``name`` (source at ``path``) imports, anywhere in its code.

    ``from X import y`` counts as an import of ``X.y`` when that is a module of the package, else of ``X``.
    """
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            modules = {f"{target}.{alias.name}" for alias in node.names if _is_module(f"{target}.{alias.name}")}
            found |= modules or {target}
    return {m for m in found if m == "pingpong_irl" or m.startswith("pingpong_irl.")} if internal_only else found


def _is_module(name: str) -> bool:
    """Tell whether a dotted name is a module or package of pingpong_irl in the source tree."""
    if not name.startswith("pingpong_irl."):
        return False
    relative = Path(*name.split(".")[1:])
    return (PACKAGE / relative).with_suffix(".py").is_file() or (PACKAGE / relative / "__init__.py").is_file()


def layer_of(module: str) -> tuple[int, str]:
    """Give (layer index, part) of a package module; the package's own ``__init__`` is above every layer."""
    part = module.split(".")[1] if "." in module else ""
    for index, parts in enumerate(LAYERS):
        if part in parts:
            return index, part
    if module == "pingpong_irl":
        return len(LAYERS), ""  # the package's front re-exports every layer: nothing inside may import it
    raise AssertionError(f"{module}: part '{part}' has no place in LAYERS; give it one")


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    """Give 'A imports B' for every import of a higher layer, or of a sibling part on the same layer."""
    found = []
    for module, imported in graph.items():
        level, part = layer_of(module)
        for target in imported:
            target_level, target_part = layer_of(target)
            if target_level > level or (target_level == level and target_part != part):
                found.append(f"{module} imports {target}")
    return sorted(found)


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Give the import cycles of ``graph``: each strongly connected set of two or more modules (or a module
    that imports itself), sorted (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph.get(node, ())):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1 or node in graph.get(node, ()):
                cycles.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return sorted(cycles)

