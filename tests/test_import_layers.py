"""No import circle among the modules of msea_drake.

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
"""

import ast
from pathlib import Path

import msea_drake

PACKAGE_FOLDER = Path(msea_drake.__file__).resolve().parent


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
