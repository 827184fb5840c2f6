"""How far the arm builder's ``scenario`` travels: its reads and hand-ons, statically.

Followed from ``build_arm_diagram(scenario, ...)``: every function that
receives the scenario, or a part of it (``scenario.robot``, ``scenario.task``
...), as an argument is entered with that parameter tracked, and so is a
method called on a tracked value (``scenario.stack_config()``: ``self``). A
local name assigned from a tracked value's attribute (``task =
scenario.task``) is a part too. A *place* is one load of a tracked name: a
read (``scenario.seed``) or a hand-on (``f(scenario)``). Parsed with ``ast``,
nothing imported. Calls are resolved through the module's own definitions
and its ``from msea_drake... import name`` lines (a class's ``__init__`` for
a class); what cannot be resolved (Drake, numpy, dataclasses) is not
entered.

``python benchmarks/scenario_travel.py`` prints JSON: the places per file
and their totals (a structure measure, not a speed one; issue 26 counted
57 places in 26 files at cac2c68 by hand, with another definition).

By this definition: 134 places in 8 files at cac2c68, 132 in 13 after the
station split (the reads spread over more modules), 63 in 7 once the builder
derives the controller side's config once (``ArmScenario.controller_config``)
and hands that down instead of the scenario. What is left is mostly the
derivations themselves (``stack_config``, ``controller_config``,
``scene_config``: one read per field they take) and the viewer.

Then 104 in 9 files, once the ``robot`` and ``ssm`` sections stopped copying
their fields into the types they are (``ArmRobotSection`` is a
``RobotModelConfig`` and a ``RobotLimits``): the robot section now reaches
the model loader as itself, and the tracer follows it there (38 places in
``robots/model.py``), where the copy (a new object, untracked) had hidden
it. The Meshcat framing takes the reference and the scene config, not the
scenario. ``--places`` lists every place as ``file:line function(parameter)
name``.

Then 131 in 10 files (2026-12-25): the task gains derived
from the model (``model_gains.py`` 7, ``inverse_kinematics.py`` 6) and the
camera placed from the scene (``camera_placement.py`` 6, the sensor
derivation in ``scenario.py``) read the robot, reference and camera
sections where a constant stood before. Issue 26 asks for at most 28; the
derivations alone (one read per field they take) are more than that.
"""

import ast
import json
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "msea_drake"


def _module_path(module: str) -> Path | None:
    parts = module.split(".")
    if parts[0] != "msea_drake":
        return None
    base = PACKAGE.joinpath(*parts[1:])
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.exists():
            return path
    return None


class _Module:
    def __init__(self, path: Path):
        self.path = path
        self.tree = ast.parse(path.read_text())
        self.functions = {}
        self.classes = {}
        self.imports = {}
        for node in self.tree.body:
            if isinstance(node, ast.FunctionDef):
                self.functions[node.name] = node
            elif isinstance(node, ast.ClassDef):
                self.classes[node.name] = node
        for node in ast.walk(self.tree):
            if isinstance(node, ast.ImportFrom) and node.module and not node.level:
                for alias in node.names:
                    self.imports[alias.asname or alias.name] = (node.module, alias.name)


_MODULES = {}

#: "file:line function(parameter) name" per place, for --places.
LINES = []


def _module(path: Path) -> _Module:
    if path not in _MODULES:
        _MODULES[path] = _Module(path)
    return _MODULES[path]


def _resolve(module: _Module, name: str, depth: int = 0):
    """(module, FunctionDef, is_method) for a name visible in ``module``, or None."""
    if depth > 5:
        return None
    if name in module.functions:
        return module, module.functions[name], False
    if name in module.classes:
        for item in module.classes[name].body:
            if isinstance(item, ast.FunctionDef) and item.name == "__init__":
                return module, item, True
        return None
    if name in module.imports:
        source, original = module.imports[name]
        path = _module_path(source)
        if path is None:
            return None  # outside the package (Drake, numpy, the standard library)
        return _resolve(_module(path), original, depth + 1)
    return None


def _method(module: _Module, name: str):
    """Every method ``name`` of the classes of ``module`` and of the modules it imports."""
    found = []
    seen = set()
    for candidate in [module.path] + [
        _module_path(source) for source, _ in module.imports.values() if _module_path(source)
    ]:
        if candidate in seen:
            continue
        seen.add(candidate)
        other = _module(candidate)
        for cls in other.classes.values():
            for item in cls.body:
                if isinstance(item, ast.FunctionDef) and item.name == name:
                    found.append((other, item))
    return found


def _root(node) -> str | None:
    """The name at the root of an attribute chain (``a`` of ``a.b.c``)."""
    while isinstance(node, ast.Attribute):
        node = node.value
    return node.id if isinstance(node, ast.Name) else None


def trace(start_path: Path, function: str, parameter: str) -> dict:
    """File -> places, following ``parameter`` of ``function`` (module doc)."""
    places = {}
    visited = set()
    pending = [(_module(start_path), _module(start_path).functions[function], parameter)]
    while pending:
        module, node, name = pending.pop()
        key = (module.path, node.lineno, name)
        if key in visited:
            continue
        visited.add(key)
        tracked = {name}
        # Local parts: x = tracked.attr...
        for sub in ast.walk(node):
            if isinstance(sub, ast.Assign) and len(sub.targets) == 1:
                target = sub.targets[0]
                if (
                    isinstance(target, ast.Name)
                    and isinstance(sub.value, ast.Attribute)
                    and _root(sub.value) in tracked
                ):
                    tracked.add(target.id)
        for sub in ast.walk(node):
            if isinstance(sub, ast.Name) and isinstance(sub.ctx, ast.Load) and sub.id in tracked:
                relative = module.path.relative_to(PACKAGE.parent).as_posix()
                places[relative] = places.get(relative, 0) + 1
                LINES.append(f"{relative}:{sub.lineno} {node.name}({name}) {sub.id}")
            if not isinstance(sub, ast.Call):
                continue
            targets = []
            if isinstance(sub.func, ast.Name):
                resolved = _resolve(module, sub.func.id)
                if resolved:
                    targets.append(resolved)
            elif isinstance(sub.func, ast.Attribute) and _root(sub.func.value) in tracked:
                # A method of a tracked value: its self is tracked.
                for other, method in _method(module, sub.func.attr):
                    pending.append((other, method, method.args.args[0].arg))
            for target_module, target, is_method in targets:
                params = [arg.arg for arg in target.args.args]
                if is_method:
                    params = params[1:]
                for index, arg in enumerate(sub.args):
                    if _root(arg) in tracked and index < len(params):
                        pending.append((target_module, target, params[index]))
                for keyword in sub.keywords:
                    if keyword.arg and _root(keyword.value) in tracked:
                        names = params + [arg.arg for arg in target.args.kwonlyargs]
                        if keyword.arg in names:
                            pending.append((target_module, target, keyword.arg))
    return places


def arm_builder_travel() -> dict:
    """File -> places of ``build_arm_diagram``'s ``scenario``."""
    return trace(PACKAGE / "scenes" / "arm" / "diagram.py", "build_arm_diagram", "scenario")


if __name__ == "__main__":
    travel = arm_builder_travel()
    per_file = dict(sorted(travel.items(), key=lambda item: -item[1]))
    if "--places" in sys.argv[1:]:
        print("\n".join(sorted(LINES)))
    print(json.dumps({"places": sum(travel.values()), "files": len(travel), "per_file": per_file}))
    sys.exit(0)
