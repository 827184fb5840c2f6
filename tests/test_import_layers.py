"""No import circle among the modules of msea_drake, and every import points down its layers.

Every module of the package is parsed with ``ast`` (nothing is imported), and
every import statement counts, wherever it stands: at the top of the module,
inside a function or method, under ``if __name__ == "__main__":`` or
``if TYPE_CHECKING:``. A function-level import hides a circle from the
interpreter, not from the design, so it counts like a top-level one.

An edge A -> B is drawn for ``import B``, ``from B import name`` and, when
``B.name`` is itself a module, ``from B import name`` draws A -> B.name
instead. Relative imports are resolved against A's package. Not counted:

- the implicit import of a target's parent packages (their ``__init__``
  modules import nothing of the package, except ``msea_drake/__init__.py``'s
  lazy attributes, below);
- imports by name at run time (``importlib.import_module("...")``): the
  package's lazy attributes (PEP 562), the scene registry's plug-in modules,
  the optional invariant checks. They are looked up, not imported by a
  statement, and a plug-in that registers itself with the registry that
  looks it up is the intended shape.

The layers are docs/layout.md's table (``LAYERS`` below, top to bottom): each
module belongs to one row by its path in the package, and may import from its
own row and the rows below, never from a row above.
"""

import ast
import re
from pathlib import Path

import msea_drake

PACKAGE_FOLDER = Path(msea_drake.__file__).resolve().parent
LAYOUT_DOC = PACKAGE_FOLDER.parent / "docs" / "layout.md"

#: docs/layout.md's layers table, top to bottom: row name -> path prefixes in
#: the package. A prefix ending in "/" holds every module under that folder,
#: any other names one file; the longest prefix that matches a module wins
#: (``campaign/cli.py`` is an entry point, the rest of ``campaign/`` a campaign).
LAYERS = (
    (
        "entry points",
        (
            "cli.py",
            "doc_tables.py",
            "robot_tables.py",
            "perception_evidence.py",
            "campaign/cli.py",
            "campaign/falsify_cli.py",
            "hardware/",
        ),
    ),
    ("campaigns", ("campaign/",)),
    ("scenes", ("scenes/",)),
    (
        "results",
        (
            "report.py",
            "results_tables.py",
            "parameter_tables.py",
            "paper_figures.py",
            "summary_json.py",
            "metrics.py",
            "invariants.py",
            "run_records.py",
        ),
    ),
    ("scene parts", ("robots/", "humans/", "perception/")),
    ("wiring", ("diagrams/", "stack_config.py")),
    ("Drake systems", ("systems/",)),
    ("controllers", ("controllers/",)),
    (
        "core",
        ("core/", "config.py", "models.py", "marked_blocks.py", "scenarios/", "__init__.py"),
    ),
)


def module_files(folder: Path = PACKAGE_FOLDER, package: str = "msea_drake") -> dict:
    """Dotted module name -> (path, is a package) for every ``.py`` under ``folder``."""
    modules = {}
    for path in sorted(folder.rglob("*.py")):
        parts = [package, *path.relative_to(folder).with_suffix("").parts]
        is_package = parts[-1] == "__init__"
        if is_package:
            parts = parts[:-1]
        modules[".".join(parts)] = (path, is_package)
    return modules


def import_graph(modules: dict, package: str = "msea_drake") -> dict:
    """Module -> {imported module of ``package``: line of the first such import}."""
    graph = {}
    for name, (path, is_package) in modules.items():
        edges = graph.setdefault(name, {})
        here = name if is_package else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                source = node.module or ""
                if node.level:
                    base = here.split(".")[: len(here.split(".")) - (node.level - 1)]
                    source = ".".join([*base, *([node.module] if node.module else [])])
                targets = [
                    f"{source}.{alias.name}" if f"{source}.{alias.name}" in modules else source
                    for alias in node.names
                ]
            else:
                continue
            for target in targets:
                in_package = target == package or target.startswith(package + ".")
                if in_package and target in modules and target != name:
                    edges.setdefault(target, node.lineno)
    return graph


def import_cycles(graph: dict) -> list:
    """The strongly connected components of more than one module (Tarjan), sorted."""
    index, low, stack, on_stack, components = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in graph.get(node, ()):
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
            if len(component) > 1:
                components.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return sorted(components)


def describe(graph: dict, component: list) -> str:
    members = set(component)
    return "\n".join(
        f"  {source}:{line} imports {target}"
        for source in component
        for target, line in sorted(graph[source].items())
        if target in members
    )


def test_msea_drake_has_no_import_cycle():
    graph = import_graph(module_files())
    cycles = import_cycles(graph)
    assert cycles == [], "import circles:\n" + "\n\n".join(describe(graph, c) for c in cycles)


def test_the_graph_sees_top_level_and_function_level_imports():
    """The parser finds imports the package is known to have (so an empty graph cannot pass)."""
    graph = import_graph(module_files())
    assert len(graph) > 80
    # Top level.
    assert "msea_drake.report" in graph["msea_drake.scenes.slider.job"]
    assert "msea_drake.scenes.slider.job" in graph["msea_drake.doc_tables"]
    # Inside functions.
    assert "msea_drake.scenes.arm.visualization" in graph["msea_drake.scenes.arm.diagram"]
    assert "msea_drake.scenes.arm.scene_config" in graph["msea_drake.scenes.arm.visualization"]
    assert "msea_drake.scenes.arm.contact_framing" in graph["msea_drake.scenes.arm.replay"]


def test_a_circle_through_a_function_level_or_relative_import_is_found(tmp_path):
    package = tmp_path / "pkg"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "sub" / "__init__.py").write_text("")
    (package / "top.py").write_text("from pkg.sub import low\n")
    (package / "sub" / "low.py").write_text("def f():\n    from .. import top\n")
    (package / "sub" / "other.py").write_text("import pkg.sub.low\n")
    graph = import_graph(module_files(package, "pkg"), "pkg")
    assert graph["pkg.top"] == {"pkg.sub.low": 1}
    assert graph["pkg.sub.low"] == {"pkg.top": 2}
    assert import_cycles(graph) == [["pkg.sub.low", "pkg.top"]]
    assert "pkg.sub.low:2 imports pkg.top" in describe(graph, ["pkg.sub.low", "pkg.top"])


def layer_rows(modules: dict, layers=LAYERS, folder: Path = PACKAGE_FOLDER) -> dict:
    """Module -> index of its row in ``layers`` (0 the top), or None if no prefix matches."""
    rows = {}
    for name, (path, _) in modules.items():
        relative = path.relative_to(folder).as_posix()
        best, best_length = None, -1
        for index, (_, prefixes) in enumerate(layers):
            for prefix in prefixes:
                matches = (
                    relative.startswith(prefix) if prefix.endswith("/") else relative == prefix
                )
                if matches and len(prefix) > best_length:
                    best, best_length = index, len(prefix)
        rows[name] = best
    return rows


def upward_imports(graph: dict, rows: dict, layers=LAYERS) -> list:
    """Every import of a module in a row above its importer's: "A -> B (line N): row -> row"."""
    names = [name for name, _ in layers]
    return [
        f"{source} -> {target} (line {line}): {names[rows[source]]} -> {names[rows[target]]}"
        for source in sorted(graph)
        for target, line in sorted(graph[source].items())
        if rows[source] is not None and rows[target] is not None and rows[target] < rows[source]
    ]


def test_every_module_is_in_a_row_of_the_layers_table():
    rows = layer_rows(module_files())
    unassigned = sorted(name for name, row in rows.items() if row is None)
    assert unassigned == [], (
        "modules in no row of docs/layout.md's layers table (add them to the table and to "
        "LAYERS in tests/test_import_layers.py): " + ", ".join(unassigned)
    )


def test_every_import_points_down_the_layers_table():
    modules = module_files()
    graph = import_graph(modules)
    upward = upward_imports(graph, layer_rows(modules))
    assert upward == [], "imports up docs/layout.md's layers table:\n  " + "\n  ".join(upward)


def test_layers_match_the_table_of_docs_layout_md():
    """The rows of LAYERS are docs/layout.md's, in its order, each prefix named in its row."""
    table = {}
    for line in LAYOUT_DOC.read_text().splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if line.startswith("|") and len(cells) == 3 and not set(cells[0]) <= {"-"}:
            table[cells[0]] = set(re.findall(r"`([^`]+)`", cells[1]))
    table.pop("layer (top to bottom)", None)
    assert list(table) == [name for name, _ in LAYERS]
    for name, prefixes in LAYERS:
        missing = [prefix for prefix in prefixes if prefix not in table[name]]
        assert missing == [], f"docs/layout.md's row {name!r} does not name {missing}"


def test_an_import_up_the_layers_and_a_module_in_no_row_are_found(tmp_path):
    package = tmp_path / "pkg"
    (package / "low").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "low" / "__init__.py").write_text("")
    (package / "top.py").write_text("from pkg.low import base\n")
    (package / "side.py").write_text("import pkg.top\n")
    (package / "low" / "base.py").write_text("import math\n\n\ndef f():\n    from pkg import top\n")
    (package / "stray.py").write_text("")
    layers = (("top", ("top.py", "side.py")), ("low", ("low/", "__init__.py")))
    modules = module_files(package, "pkg")
    rows = layer_rows(modules, layers, package)
    assert rows == {
        "pkg": 1,
        "pkg.low": 1,
        "pkg.low.base": 1,
        "pkg.side": 0,
        "pkg.stray": None,
        "pkg.top": 0,
    }
    graph = import_graph(modules, "pkg")
    # Same row (side -> top) and down (top -> low.base) pass; low.base -> top is up.
    assert upward_imports(graph, rows, layers) == ["pkg.low.base -> pkg.top (line 5): low -> top"]
