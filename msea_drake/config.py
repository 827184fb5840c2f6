"""Typed configuration from YAML: one loader for every scene's scenario.

A scenario is a frozen dataclass whose sections are the validated core
parameter objects, so every value is checked once, at construction, and a
bad one raises ``ValueError`` naming it. This module turns YAML into such a
dataclass and back, for any scene:

- :func:`config_from_yaml` / :func:`load_config`: YAML whose keys are the
  dataclass fields (unknown keys are refused; wrong types and out-of-range
  values raise :class:`ScenarioError` naming the full key path). A file may
  start with ``extends: <file>`` (a packaged scenario's name, or a path
  relative to the file) and list only what differs: mappings merge key by
  key, anything else replaces.
- :func:`with_values`: a copy with fields changed by dotted path.
- :func:`scenario_to_yaml`, :func:`scenario_to_dict`: every field back out.
"""

import dataclasses
import json
import math
import re
import types
import typing
from importlib import resources
from pathlib import Path

from pydrake.common.yaml import yaml_load_data

#: The package folder holding the shipped scenario files.
SCENARIO_PACKAGE = "msea_drake.scenarios"


def _field_types(cls) -> dict:
    return typing.get_type_hints(cls)


def _tuple_item_type(annotation):
    """The dataclass T of ``tuple[T, ...]``, else None."""
    if typing.get_origin(annotation) is tuple:
        args = typing.get_args(annotation)
        if len(args) == 2 and args[1] is Ellipsis and dataclasses.is_dataclass(args[0]):
            return args[0]
    return None


def _replace_path(obj, names, value, full_path):
    name = names[0]
    if not dataclasses.is_dataclass(obj) or name not in {f.name for f in dataclasses.fields(obj)}:
        raise ValueError(f"{full_path!r} is not a scenario field")
    if len(names) > 1:
        value = _replace_path(getattr(obj, name), names[1:], value, full_path)
    return dataclasses.replace(obj, **{name: value})


class ScenarioError(ValueError):
    """A refused scenario value: where it is, what it was and what is allowed.

    ``str(error)`` is ``"<key path or file>: <value>: <what is allowed>"``,
    the line the command line prints after ``error:``.

    Attributes:
        key: the dotted key path (e.g. ``robot.mass_kg``) or the file name.
        value: the refused value, as written in the message.
        allowed: what would be accepted.
    """

    def __init__(self, key: str, value: str, allowed: str):
        super().__init__(f"{key}: {value}: {allowed}")
        self.key = key
        self.value = value
        self.allowed = allowed


# "name = value is out of range: it must be ..." (msea_drake.core.validation).
_VALIDATION_MESSAGE = re.compile(
    r"^(?P<name>[A-Za-z_][\w.\[\]]*) = (?P<value>.*?)"
    r" (?:is (?:out of range|not allowed): (?P<allowed>.*)|(?P<violation>violates .*))$",
    re.DOTALL,
)

# A YAML 1.1 loader reads 1e3 or 2E-3 (no dot) as a string: accept such
# number-like strings for float fields, and only those.
_NUMBER_TEXT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _scenario_error(error: ValueError, path: str, cls=None) -> ScenarioError:
    """Re-words a parameter class's ValueError with its full key path."""
    if isinstance(error, ScenarioError):
        return error
    text = str(error)
    match = _VALIDATION_MESSAGE.match(text)
    if match is None:
        return ScenarioError(path or "scenario", "?", text)
    name = match["name"]
    # Sections validate bare names ("mass_kg") or already dotted ones
    # ("contact.stiffness_N_per_m", relative to the scenario).
    if path and "." not in name:
        key = f"{path}.{name}"
    elif path and not name.startswith(path.split(".")[0] + "."):
        key = f"{path}.{name}"
    elif not path and "." not in name:
        # A cross-section check of the root class names a section's field.
        leaves = _leaf_paths(cls) if cls is not None else []
        matches = [key for key in leaves if key.rsplit(".", 1)[-1] == name]
        key = matches[0] if len(matches) == 1 else name
    else:
        key = name
    allowed = match["allowed"] or match["violation"]
    if allowed.startswith("it "):
        allowed = allowed[3:]
    return ScenarioError(key, match["value"], allowed)


def _leaf_paths(cls, prefix: str = "") -> list[str]:
    """Dotted paths of every leaf field of a (nested) dataclass."""
    paths = []
    for field in dataclasses.fields(cls):
        expected = _field_types(cls)[field.name]
        if dataclasses.is_dataclass(expected):
            paths += _leaf_paths(expected, f"{prefix}{field.name}.")
        elif field.init:
            paths.append(f"{prefix}{field.name}")
    return paths


def _shown(value) -> str:
    """A refused YAML value as the user wrote it (null, true, 'heavy', [1, 2])."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def _leaf_value(expected, value, key: str):
    """Checks one YAML leaf against its field type (bool is not a number)."""
    is_number = isinstance(value, int | float) and not isinstance(value, bool)
    optional = typing.get_origin(expected) in (typing.Union, types.UnionType) and type(
        None
    ) in typing.get_args(expected)
    if optional:
        if value is None:
            return None
        expected = next(arg for arg in typing.get_args(expected) if arg is not type(None))
    if expected is float:
        if isinstance(value, str) and _NUMBER_TEXT.match(value.strip()):
            return float(value)
        if not is_number:
            allowed = "must be a number or null" if optional else "must be a number"
            raise ScenarioError(key, _shown(value), allowed)
        return float(value)
    if expected is int:
        if not is_number or (isinstance(value, float) and not value.is_integer()):
            raise ScenarioError(key, _shown(value), "must be an integer")
        return int(value)
    if expected is str:
        if not isinstance(value, str):
            raise ScenarioError(key, _shown(value), "must be a string")
        return value
    if expected is bool:
        if not isinstance(value, bool):
            raise ScenarioError(key, _shown(value), "must be true or false")
        return value
    return value


def _from_data(cls, data, path: str):
    """Builds a (nested) frozen dataclass from YAML data.

    Refuses unknown keys, values of the wrong type (a list, a mapping, null,
    a bool or a word where a number belongs) and out-of-range values, each
    with a :class:`ScenarioError` naming the full key path.
    """
    if not isinstance(data, dict):
        raise ScenarioError(
            path or "scenario",
            _shown(data),
            f"must be a mapping with the keys of {cls.__name__}",
        )
    types_by_name = _field_types(cls)
    names = [field.name for field in dataclasses.fields(cls) if field.init]
    unknown = sorted(str(key) for key in set(data) - set(names))
    if unknown:
        where = f"{path}.{unknown[0]}" if path else unknown[0]
        raise ScenarioError(where, "unknown key", f"the allowed keys here are {names}")
    kwargs = {}
    for key, value in data.items():
        expected = types_by_name[key]
        child = f"{path}.{key}" if path else key
        item_type = _tuple_item_type(expected)
        if dataclasses.is_dataclass(expected):
            value = _from_data(expected, value, child)
        elif item_type is not None:
            if not isinstance(value, list):
                raise ScenarioError(child, _shown(value), "must be a list of mappings")
            value = tuple(
                _from_data(item_type, item, f"{child}[{index}]") for index, item in enumerate(value)
            )
        else:
            value = _leaf_value(expected, value, child)
        kwargs[key] = value
    try:
        return cls(**kwargs)
    except ValueError as error:
        raise _scenario_error(error, path, cls) from error


def packaged_scenarios(prefix: str = "") -> tuple[str, ...]:
    """File names of the shipped scenarios (``msea_drake/scenarios/*.yaml``).

    Args:
        prefix: only names that start with it (e.g. ``"arm"``).
    """
    folder = resources.files(SCENARIO_PACKAGE)
    return tuple(
        sorted(
            item.name
            for item in folder.iterdir()
            if item.name.endswith(".yaml") and item.name.startswith(prefix)
        )
    )


def packaged_folder() -> Path:
    """The folder of the shipped scenario files."""
    return Path(str(resources.files(SCENARIO_PACKAGE)))


def _yaml_data(text: str):
    try:
        data = yaml_load_data(text)
    except Exception as error:  # The YAML parser's own error types vary.
        first_line = str(error).strip().splitlines()[0] if str(error).strip() else repr(error)
        raise ScenarioError("scenario", first_line, "must be valid YAML") from error
    return {} if data is None else data


def load_data(text: str, folder: Path | None = None, chain: tuple[str, ...] = ()):
    """The YAML data of a scenario text, merged over the file its ``extends`` names.

    Args:
        text: the YAML.
        folder: the folder ``extends`` paths are relative to (None: the
            working directory); a shipped scenario's name also works.
        chain: the files already being extended (cycle detection).

    Raises:
        ScenarioError: for malformed YAML or an ``extends`` that names no
            readable file or extends itself.
    """
    data = _yaml_data(text)
    if not isinstance(data, dict) or "extends" not in data:
        return data
    base = data.pop("extends")
    if not isinstance(base, str):
        raise ScenarioError("extends", repr(base), "must be the name or path of a scenario file")
    if base in chain or len(chain) > 8:
        raise ScenarioError("extends", repr(base), "must not extend itself (a cycle)")
    file = Path(base) if folder is None else Path(folder) / base
    if file.is_file():
        base_text, base_folder = file.read_text(), file.resolve().parent
    elif Path(base).name in packaged_scenarios():
        base_text = resources.files(SCENARIO_PACKAGE).joinpath(Path(base).name).read_text()
        base_folder = packaged_folder()
    else:
        raise ScenarioError(
            "extends",
            repr(base),
            f"must name a readable scenario file or one of {packaged_scenarios()}",
        )
    merged = load_data(base_text, base_folder, (*chain, base))
    _resolve_relative_paths(merged, base_folder)
    return _merged(merged, data)


#: Keys whose values are file paths, resolved against the file that sets them.
_PATH_KEYS = (("robot", "model"),)


def _resolve_relative_paths(data, folder: Path) -> None:
    for section, key in _PATH_KEYS:
        values = data.get(section) if isinstance(data, dict) else None
        value = values.get(key) if isinstance(values, dict) else None
        if (
            isinstance(value, str)
            and "://" not in value
            and not Path(value).expanduser().is_absolute()
        ):
            values[key] = str((Path(folder) / value).resolve())


def _merged(base: dict, override: dict) -> dict:
    result = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(result.get(key), dict):
            result[key] = _merged(result[key], value)
        else:
            result[key] = value
    return result


def config_from_yaml(cls, text: str, folder: Path | None = None):
    """A ``cls`` instance from YAML text (see the module docstring).

    Args:
        cls: the scenario dataclass.
        text: the YAML.
        folder: the folder relative paths in it are relative to (None: the
            working directory).

    Raises:
        ScenarioError: (a ValueError) on malformed YAML, unknown keys or
            invalid values, naming the key path.
    """
    data = load_data(text, folder)
    if folder is not None:
        _resolve_relative_paths(data, folder)
    return _from_data(cls, data, "")


def load_config(cls, path: str | Path | None, default_name: str, prefix: str = ""):
    """Loads a scenario file of ``cls``.

    Args:
        cls: the scenario dataclass.
        path: a YAML file; or, when no such file exists, the name of a
            shipped scenario (``paper`` or ``paper.yaml``); None: the
            shipped ``default_name``.
        default_name: the shipped default (``"paper.yaml"``).
        prefix: the shipped scenarios this scene accepts by name.

    Raises:
        ScenarioError: (a ValueError) for a missing or unreadable file, or
            invalid content; a YAML error names the file, a value error its
            key path.
    """
    file = Path(default_name if path is None else path)
    if not file.exists():
        name = file.name if file.suffix == ".yaml" else f"{file.name}.yaml"
        if str(file.parent) == "." and name in packaged_scenarios(prefix):
            text = resources.files(SCENARIO_PACKAGE).joinpath(name).read_text()
            return config_from_yaml(cls, text, packaged_folder())
        raise ScenarioError(str(file), "no such file", "must be a scenario YAML file")
    if file.is_dir():
        raise ScenarioError(str(file), "a directory", "must be a scenario YAML file")
    try:
        text = file.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise ScenarioError(
            str(file), type(error).__name__, "must be a readable UTF-8 scenario YAML file"
        ) from error
    try:
        return config_from_yaml(cls, text, file.resolve().parent)
    except ScenarioError as error:
        if error.key == "scenario":
            raise ScenarioError(str(file), error.value, error.allowed) from error
        raise


def with_values(config, values: dict):
    """A copy of a scenario with fields changed by dotted path.

    Args:
        config: any scenario dataclass.
        values: e.g. ``{"seed": 3, "msea.max_energy_J": 20.0}``.

    Raises:
        ValueError: for an unknown path or an invalid result.
    """
    for path, value in values.items():
        config = _replace_path(config, path.split("."), value, path)
    return config


def _yaml_scalar(value) -> str:
    """One value as YAML that yaml_load_data reads back to the same value."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        text = repr(value)
        # YAML 1.1 needs a dot in a float with an exponent (1e-05 would be
        # read as a string).
        if "e" in text and "." not in text:
            mantissa, exponent = text.split("e")
            text = f"{mantissa}.0e{exponent}"
        return text
    if isinstance(value, tuple | list):  # a vector field: a YAML flow list
        return "[" + ", ".join(_yaml_scalar(item) for item in value) + "]"
    return json.dumps(str(value))  # a double-quoted YAML string


def scenario_to_yaml(scenario) -> str:
    """Every field of a scenario (any scene's) as YAML its loader reads back.

    ``scenario_from_yaml(scenario_to_yaml(s)) == s`` for any valid scenario;
    derived (non-init) fields are left out.
    """
    lines = []

    def emit(obj, indent):
        for field in dataclasses.fields(obj):
            if not field.init:
                continue
            value = getattr(obj, field.name)
            pad = "  " * indent
            if dataclasses.is_dataclass(value):
                lines.append(f"{pad}{field.name}:")
                emit(value, indent + 1)
            elif isinstance(value, tuple) and all(dataclasses.is_dataclass(v) for v in value):
                # A list of sections (extra_obstacles): "- " items.
                if not value:
                    lines.append(f"{pad}{field.name}: []")
                    continue
                lines.append(f"{pad}{field.name}:")
                for item in value:
                    start = len(lines)
                    emit(item, indent + 2)
                    first = lines[start]
                    lines[start] = f"{pad}  - {first.lstrip()}"
            else:
                lines.append(f"{pad}{field.name}: {_yaml_scalar(value)}")

    emit(scenario, 0)
    return "\n".join(lines) + "\n"


def scenario_to_dict(scenario) -> dict:
    """A JSON-ready dict of every field (for summary.json)."""
    return dataclasses.asdict(scenario)
