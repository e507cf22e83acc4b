"""Scenario files → validated scenario values: YAML 1.2 reading with limits, ``--set`` overrides.

Reading (:func:`read_yaml`) is strict and bounded:

- YAML 1.2 core schema: ``1e5`` is a float, ``010`` is ten, only ``true``/``false`` are booleans
  (``yes``/``no``/``on``/``off`` are strings), dates are strings, no ``<<`` merge keys;
- a duplicate key is an error naming the key and its line;
- the file must be UTF-8 text of at most :data:`MAX_FILE_BYTES` bytes;
- aliases may not expand the document beyond :data:`MAX_EXPANDED_NODES` nodes (a "billion
  laughs" file is refused before anything is built) and may not be recursive;
- top-level keys must be strings.

Each refusal is one :class:`~impctl.exceptions.ScenarioError` naming the file, the limit and
where. Then the document is validated against :mod:`impctl.schema`; relative paths in it
(``robot.urdf``, ``controller.model: identified:PATH``, identification logs) are resolved
against the scenario file's directory, so a scenario value is usable from any directory.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from .exceptions import ScenarioError
from .resources import bundled_scenarios
from .schema import IdentificationScenario, Scenario, validate_document
from .schema.errors import bounded
from .schema.types import describe

MAX_FILE_BYTES = 1_000_000
"""Largest scenario file read (bytes); bundled ones are < 10 kB."""
MAX_EXPANDED_NODES = 100_000
"""Largest document, counted with every alias expanded (bundled scenarios: < 1000 nodes)."""

_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")
_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT = re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)


class _Refused(Exception):
    """A limit of the loader (turned into a ScenarioError with the file name)."""


class Yaml12Loader(yaml.SafeLoader):
    """PyYAML's safe loader with the YAML 1.2 core schema, duplicate-key and alias checks."""

    # the YAML 1.1 implicit resolvers of SafeLoader are replaced (class attribute, own copy)
    yaml_implicit_resolvers: dict = {}

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:  # type: ignore[override]
        if not isinstance(node, yaml.MappingNode):
            raise yaml.constructor.ConstructorError(
                None, None, f"expected a mapping node, but found {node.id}", node.start_mark
            )
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                hash(key)
            except TypeError:
                raise _Refused(
                    f"a mapping key must be a scalar, got {describe(key)} (line {key_node.start_mark.line + 1})"
                ) from None
            if key in seen:
                raise _Refused(
                    f"duplicate key {key!r} (line {key_node.start_mark.line + 1}; "
                    f"first given on line {seen[key]})"
                )
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:  # type: ignore[override]
        text = str(self.construct_scalar(node))
        if text.startswith("0o"):
            return int(text[2:], 8)
        if text.startswith("0x"):
            return int(text[2:], 16)
        return int(text, 10)

    def construct_yaml_float(self, node: yaml.ScalarNode) -> float:  # type: ignore[override]
        text = str(self.construct_scalar(node)).lower()
        if text.endswith(".inf"):
            return float("-inf") if text.startswith("-") else float("inf")
        if text == ".nan":
            return float("nan")
        return float(text)

    def construct_yaml_bool(self, node: yaml.ScalarNode) -> bool:  # type: ignore[override]
        return str(self.construct_scalar(node)).lower() == "true"

    def get_single_data(self) -> Any:
        node = self.get_single_node()
        if node is None:
            return None
        _check_expansion(node)
        if isinstance(node, yaml.MappingNode):
            for key_node, _ in node.value:
                if key_node.tag != "tag:yaml.org,2002:str":
                    raise _Refused(
                        f"top-level keys must be strings, got {key_node.value!r} "
                        f"(line {key_node.start_mark.line + 1})"
                    )
        return self.construct_document(node)


Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:bool", _BOOL, list("tTfF"))
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:int", _INT, list("-+0123456789"))
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:null", _NULL, ["~", "n", "N", ""])
Yaml12Loader.add_constructor("tag:yaml.org,2002:int", Yaml12Loader.construct_yaml_int)
Yaml12Loader.add_constructor("tag:yaml.org,2002:float", Yaml12Loader.construct_yaml_float)
Yaml12Loader.add_constructor("tag:yaml.org,2002:bool", Yaml12Loader.construct_yaml_bool)


def _check_expansion(root: yaml.Node) -> None:
    """Refuse a document whose alias expansion exceeds MAX_EXPANDED_NODES or that refers to itself."""
    sizes: dict[int, int] = {}
    active: set[int] = set()
    # iterative post-order walk (deep nesting does not hit Python's recursion limit)
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            active.discard(key)
            children = _children(node)
            total = 1 + sum(sizes[id(c)] for c in children)
            if total > MAX_EXPANDED_NODES:
                raise _Refused(
                    f"the document has more than {MAX_EXPANDED_NODES} nodes with its aliases expanded "
                    f"(limit impctl.loading.MAX_EXPANDED_NODES; line {node.start_mark.line + 1})"
                )
            sizes[key] = total
            continue
        if key in sizes:
            continue
        if key in active:
            raise _Refused(f"recursive alias (line {node.start_mark.line + 1}): a node contains itself")
        active.add(key)
        stack.append((node, True))
        for child in _children(node):
            if id(child) in active:
                raise _Refused(f"recursive alias (line {child.start_mark.line + 1}): a node contains itself")
            if id(child) not in sizes:
                stack.append((child, False))


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def parse_yaml(text: str, *, file: str | None = None) -> Any:
    """Parse YAML 1.2 text (limits as :func:`read_yaml`); ScenarioError naming ``file``."""
    try:
        return yaml.load(text, Loader=Yaml12Loader)  # noqa: S506 - a SafeLoader subclass
    except _Refused as exc:
        raise ScenarioError(bounded(str(exc)), file=file) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError(bounded(f"not valid YAML{where}: {problem}"), file=file) from None
    except RecursionError:
        raise ScenarioError("not valid YAML: nested too deeply", file=file) from None


def read_yaml(path: Path, *, file: str | None = None) -> Any:
    """Read a YAML 1.2 file of at most MAX_FILE_BYTES bytes of UTF-8 text."""
    file = file or str(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ScenarioError(f"cannot read the file: {exc.strerror}", file=file) from None
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(
            f"the file is larger than {MAX_FILE_BYTES} bytes (limit impctl.loading.MAX_FILE_BYTES); "
            "a scenario is a short text file",
            file=file,
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise ScenarioError(
            f"not UTF-8 text: byte 0x{data[exc.start]:02x} at offset {exc.start} (line {line}); "
            "save the file as UTF-8",
            file=file,
        ) from None
    return parse_yaml(text.removeprefix("\ufeff"), file=file)


# --- overrides ----------------------------------------------------------------------------------
def apply_override(raw: dict, assignment: str, file: str | None) -> None:
    """Apply ``dotted.key=value`` (value parsed as YAML 1.2) to the raw scenario mapping in place."""
    if "=" not in assignment:
        raise ScenarioError(f"--set expects KEY=VALUE, got {assignment!r}", file=file)
    key, _, text = assignment.partition("=")
    parts = key.strip().split(".")
    if not all(parts):
        raise ScenarioError(f"--set: malformed key {key!r}", file=file)
    try:
        value = parse_yaml(text, file=file)
    except ScenarioError as exc:
        raise ScenarioError(f"--set {key}: value {text!r}: {exc.bare_message}", file=file) from None
    node = raw
    for i, part in enumerate(parts[:-1]):
        if part not in node or node[part] is None:
            node[part] = {}
        if not isinstance(node[part], dict):
            raise ScenarioError(
                f"--set {key}: {'.'.join(parts[: i + 1])} is not a mapping, cannot set a key inside it",
                file=file,
            )
        node = node[part]
    node[parts[-1]] = value


# --- relative paths ---------------------------------------------------------------------------------
def _resolve_paths(raw: dict, base_dir: Path) -> None:
    """Paths in the scenario, relative to its file, made absolute (the value travels)."""
    robot = raw.get("robot")
    if isinstance(robot, dict) and isinstance(robot.get("urdf"), str) and not Path(robot["urdf"]).is_absolute():
        robot["urdf"] = str((base_dir / robot["urdf"]).resolve())
    ctrl = raw.get("controller")
    if isinstance(ctrl, dict) and isinstance(ctrl.get("model"), str) and ctrl["model"].startswith("identified:"):
        text = ctrl["model"][len("identified:") :]
        if not Path(text).is_absolute() and (base_dir / text).exists():
            ctrl["model"] = "identified:" + str((base_dir / text).resolve())
    ident = raw.get("identification")
    if isinstance(ident, dict):
        for phase in ("training", "validation"):
            section = ident.get(phase)
            if isinstance(section, dict) and isinstance(section.get("log"), str):
                if not Path(section["log"]).is_absolute():
                    section["log"] = str(base_dir / section["log"])


# --- scenario files ---------------------------------------------------------------------------------
def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A file path, or the name of a bundled scenario (``quickstart``)."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    bundled = bundled_scenarios()
    stem = path.stem if path.suffix in (".yaml", ".yml") else str(path)
    if stem in bundled and (len(path.parts) == 1 or not path.exists()):
        if len(path.parts) == 1 or path.parent.name == "scenarios":
            return bundled[stem]
    raise ScenarioError(f"scenario file not found: {name_or_path}; bundled scenarios: {', '.join(bundled) or 'none'}")


def read_document(
    name_or_path: str | Path, overrides: Sequence[str] = (), seed: int | None = None
) -> tuple[dict, Path, str]:
    """The raw mapping of a scenario file after overrides, with its path and display name."""
    path = resolve_scenario_path(name_or_path)
    file = str(name_or_path)
    raw = read_yaml(path, file=file)
    if not isinstance(raw, dict):
        raise ScenarioError(f"expected a mapping at the top level, got {describe(raw)}", file=file)
    for assignment in overrides:
        apply_override(raw, assignment, file)
    if seed is not None:
        raw["seed"] = seed
    _resolve_paths(raw, path.parent)
    return raw, path, file


def load_document(
    name_or_path: str | Path, overrides: Sequence[str] = (), seed: int | None = None
) -> Scenario | IdentificationScenario:
    """A run scenario, or an identification scenario when the file has an ``identification`` section."""
    raw, _, file = read_document(name_or_path, overrides, seed)
    cls = IdentificationScenario if "identification" in raw else Scenario
    return validate_document(cls, raw, file)


def load_scenario(name_or_path: str | Path, overrides: Sequence[str] = (), seed: int | None = None) -> Scenario:
    """Read, override and validate a run scenario (schema checks only; see :func:`impctl.build.check`)."""
    raw, _, file = read_document(name_or_path, overrides, seed)
    if "identification" in raw:
        raise ScenarioError(
            "this is an identification scenario (it has an 'identification' section): "
            f"run it with: impctl identify {file}",
            file=file,
        )
    return validate_document(Scenario, raw, file)


def load_identification_scenario(
    name_or_path: str | Path, overrides: Sequence[str] = (), seed: int | None = None
) -> IdentificationScenario:
    raw, _, file = read_document(name_or_path, overrides, seed)
    if "identification" not in raw:
        raise ScenarioError(
            "an identification scenario needs an 'identification:' section", file=file, key_path="identification"
        )
    return validate_document(IdentificationScenario, raw, file)


def is_identification_scenario(name_or_path: str | Path) -> bool:
    """True for a readable scenario with an ``identification`` section (run by ``impctl identify``)."""
    try:
        raw = read_yaml(resolve_scenario_path(name_or_path))
    except ScenarioError:
        return False
    return isinstance(raw, dict) and "identification" in raw
