"""Read a robot file into validated, frozen data. The only stage that reads files.

Every failure becomes one :class:`DescriptionError` whose text is a single line
``<file>: <key.path[index].sub>: <reason>``. pydantic reports all errors with its own wording
and locations that contain union tags; the functions below pick the most useful error and
restate it in the file's terms.
"""

from __future__ import annotations

import difflib
import re
import types
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Union, get_args, get_origin

import yaml
from pydantic import BaseModel, ValidationError

from ..errors import DescriptionError, DescriptionWarning
from .messages import KeyedValueError, plural, show_value
from .schema import Robot, UrdfRobot
from .tree import merge_fixed

Part = Union[str, int]

TOP_KEYS = "version, name, gravity, joints, controller"
# Errors that only say "this is not the right kind of value": inside a union they come from
# the branches the value does not belong to, so another branch's error is more useful.
TYPE_ERRORS = {
    "float_type": "a number",
    "float_parsing": "a number",
    "int_type": "an integer",
    "int_parsing": "an integer",
    "bool_type": "true or false",
    "string_type": "a string",
    "list_type": "a list",
    "tuple_type": "a list",
    "model_type": "a mapping of keys",
    "model_attributes_type": "a mapping of keys",
    "dict_type": "a mapping of keys",
}
IDENTIFIER_PATTERN = r"^[A-Za-z_][A-Za-z0-9_]*$"


# --------------------------------------------------------------------------- YAML


class DuplicateKeyError(yaml.MarkedYAMLError):
    """A mapping repeats a key; PyYAML would silently keep the last value."""

    def __init__(self, path: str, key: str, first: yaml.Mark, again: yaml.Mark) -> None:
        super().__init__(problem=f"duplicate key {key!r}", problem_mark=again)
        self.path, self.key, self.first, self.again = path, key, first, again


class StrictLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate keys and reads exponents without a dot (1e-3) as numbers."""

    def get_single_data(self) -> Any:
        node = self.get_single_node()
        if node is None:
            return None
        _reject_duplicates(node, "", set())
        return self.construct_document(node)


# YAML 1.1 (PyYAML) needs a dot in a float, so `sample_time: 1e-3` would be the string "1e-3".
StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def child_path(path: str, part: Part) -> str:
    """Extend a key path: a.b, a[0], and a['odd key'] for keys that are not names."""
    if isinstance(part, int):
        return f"{path}[{part}]"
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", part):
        return f"{path}[{part!r}]"
    return f"{path}.{part}" if path else part


def _reject_duplicates(node: yaml.Node, path: str, seen: set[int]) -> None:
    """Walk the composed node tree (before construction, so marks and paths are known)."""
    if id(node) in seen:  # an alias: already checked where its anchor was defined
        return
    seen.add(id(node))
    if isinstance(node, yaml.MappingNode):
        first: dict[str, yaml.Mark] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = key_node.value
            if key in first:
                raise DuplicateKeyError(child_path(path, key), key, first[key], key_node.start_mark)
            first[key] = key_node.start_mark
            _reject_duplicates(value_node, child_path(path, key), seen)
    elif isinstance(node, yaml.SequenceNode):
        for k, item in enumerate(node.value):
            _reject_duplicates(item, child_path(path, k), seen)


def _line(mark: yaml.Mark | None) -> str:
    """Where a YAML error is, 1-based as editors count."""
    return f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""


def read_yaml(text: str, file: str) -> Any:
    """Parse YAML text; syntax errors and duplicate keys become DescriptionError."""
    try:
        return yaml.load(text, Loader=StrictLoader)  # noqa: S506 - StrictLoader is a SafeLoader
    except DuplicateKeyError as err:
        if err.first.line == err.again.line:
            where = f"line {err.first.line + 1}, columns {err.first.column + 1} and {err.again.column + 1}"
        else:
            where = f"lines {err.first.line + 1} and {err.again.line + 1}"
        raise DescriptionError(
            file, err.path, f"duplicate key ({where}); each key may appear only once in a mapping"
        ) from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        problem = getattr(err, "problem", None) or str(err)
        context = getattr(err, "context", None)
        # "while parsing ..." contexts add noise; "expected a single document" ones explain.
        if context and not context.startswith("while"):
            problem = f"{context}, {problem}"
        raise DescriptionError(file, _line(mark), _one_line(f"not valid YAML: {problem}")) from None


# --------------------------------------------------------------------------- pydantic errors


def _one_line(text: str) -> str:
    """Messages are one line (the CLI prints them as such); fold any newline."""
    return re.sub(r"\s*\n\s*", " ", str(text)).strip()


@dataclass(frozen=True)
class _Error:
    """One pydantic error with its location restated as a key path into the data."""

    parts: list[Part]
    union_at: int | None  # number of parts before the first union tag, None without one
    tag: str | None  # that tag: which union branch reported the error
    raw: dict[str, Any]


def _clean(raw: dict[str, Any], data: Any) -> _Error:
    """Drop pydantic's union tags from a location by following the data alongside it.

    A part is a key when the data holds it (or it is the last part of a 'missing' error);
    anything else (``constrained-float``, ``list[...]``, ``pneumatic``) is a tag.
    """
    loc, missing = tuple(raw["loc"]), raw["type"] == "missing"
    parts: list[Part] = []
    union_at: int | None = None
    tag: str | None = None
    node = data
    for i, part in enumerate(loc):
        last = i == len(loc) - 1
        if isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            parts.append(part)
            node = node[part]
        elif isinstance(node, dict) and part in node:
            parts.append(part)
            node = node[part]
        elif last and missing:
            parts.append(part)
            node = None
        else:
            if isinstance(part, int):  # an index into a value the data does not have
                parts.append(part)
                node = None
            elif union_at is None:
                union_at, tag = len(parts), str(part)
    return _Error(parts, union_at, tag, raw)


def _path(parts: list[Part]) -> str:
    """Key path text for a list of parts."""
    out = ""
    for part in parts:
        out = child_path(out, part)
    return out


def _unwrap(ann: Any, node: Any) -> Any:
    """Strip Annotated/Optional and pick the union member that the data selects."""
    while True:
        origin = get_origin(ann)
        if origin is Annotated:
            ann = get_args(ann)[0]
        elif origin is Union or origin is types.UnionType:
            ann = _pick_member([a for a in get_args(ann) if a is not type(None)], node)
        else:
            return ann


def _is_model(ann: Any) -> bool:
    """Whether an annotation is one of the schema's models."""
    return isinstance(ann, type) and issubclass(ann, BaseModel)


def _union_tags(models: list[Any]) -> list[str]:
    """The values of the 'type' discriminator that select each model."""
    fields = [m.model_fields["type"] for m in models if "type" in m.model_fields]
    return [tag for field in fields for tag in get_args(field.annotation)]


def _pick_member(members: list[Any], node: Any) -> Any:
    """The union member the data belongs to: by 'type' tag, or list versus scalar."""
    models = [m for m in members if _is_model(m)]
    if isinstance(node, dict) and models:
        return next((m for m in models if node.get("type") in _union_tags([m])), models[0])
    containers = [m for m in members if get_origin(m) in (list, tuple)]
    if isinstance(node, list) and containers:
        return containers[0]
    return members[0]


def _field(model: type[BaseModel], key: Part) -> Any:
    """A model's field by the key written in the file (its alias, e.g. 'lambda')."""
    for name, info in model.model_fields.items():
        if (info.alias or name) == key:
            return info
    return None


# The model being validated (Robot, or UrdfRobot for files with a `urdf` key): error
# messages look keys up in it. A stack, set only around a validation.
_ROOT: list[type[BaseModel]] = [Robot]


def _annotation_at(parts: list[Part], data: Any) -> Any:
    """The (raw) type annotation of the schema at a key path, or None if it cannot be followed."""
    ann: Any = _ROOT[-1]
    node = data
    for part in parts:
        ann = _unwrap(ann, node)
        if isinstance(part, int):
            args = get_args(ann)
            if get_origin(ann) not in (list, tuple) or not args:
                return None
            ann = args[0] if get_origin(ann) is list else args[min(part, len(args) - 1)]
            node = node[part] if isinstance(node, list) and part < len(node) else None
        elif get_origin(ann) is dict:  # a mapping keyed by name (URDF joints): its values' type
            ann = get_args(ann)[1]
            node = node.get(part) if isinstance(node, dict) else None
        else:
            info = _field(ann, part) if _is_model(ann) else None
            if info is None:
                return None
            ann = info.annotation
            node = node.get(part) if isinstance(node, dict) else None
    return ann


def _node_at(parts: list[Part], data: Any) -> Any:
    """The data at a key path, or None where the path leaves the data."""
    node = data
    for part in parts:
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        else:
            return None
    return node


def _allowed_keys(parts: list[Part], data: Any) -> list[str]:
    """The keys the mapping at a key path accepts, in schema order ([] if unknown)."""
    model = _unwrap(_annotation_at(parts, data), _node_at(parts, data))
    if not _is_model(model):
        return []
    return [info.alias or name for name, info in model.model_fields.items()]


def _unknown_key(parts: list[Part], data: Any) -> str:
    """Reason for an unknown key: a close match if there is one, and the allowed keys."""
    allowed = _allowed_keys(parts[:-1], data)
    if not allowed:
        return "unknown key"
    close = difflib.get_close_matches(str(parts[-1]), allowed, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return f"unknown key{hint} (allowed keys: {', '.join(allowed)})"


def _known_tags(parts: list[Part], data: Any) -> str:
    """The discriminator values of the union at a key path, quoted, for a message."""
    ann = _annotation_at(parts, data)
    while True:
        if get_origin(ann) is Annotated:
            ann = get_args(ann)[0]
        elif get_origin(ann) in (Union, types.UnionType) and type(None) in get_args(ann):
            # Optional[X]: the union of interest is X
            (ann,) = [a for a in get_args(ann) if a is not type(None)]
        else:
            break
    tags = _union_tags([m for m in get_args(ann) if _is_model(m)])
    return ", ".join(repr(t) for t in tags)


def _expected_values(ctx: dict[str, Any]) -> str:
    """The allowed values of a Literal, from pydantic's error context."""
    # pydantic writes "'a', 'b' or 'c'"; a plain list reads better in a one-line message.
    return str(ctx.get("expected", "")).replace(" or ", ", ")


_BOUNDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}


def _length_message(kind: str, ctx: dict[str, Any]) -> str:
    """Reason for a list or fixed-length vector with the wrong number of entries."""
    actual = ctx.get("actual_length")
    if ctx.get("field_type") == "Tuple":  # fixed-length vectors: axis, xyz, position, ...
        return f"expected {ctx.get('max_length', ctx.get('min_length'))} values (got {actual})"
    if kind == "too_short":
        return f"must have at least {plural(int(ctx['min_length']), 'entry', 'entries')} (got {actual})"
    return f"must have at most {plural(int(ctx['max_length']), 'entry', 'entries')} (got {actual})"


def _message(e: dict[str, Any], parts: list[Part], data: Any) -> str:
    """The reason for an error whose path needs no change."""
    kind, ctx, value = e["type"], e.get("ctx") or {}, e.get("input")
    got = f" (got {show_value(value)})"
    if kind == "missing":
        return "required key is missing"
    if kind == "extra_forbidden":
        return _unknown_key(parts, data)
    if kind in _BOUNDS:
        return f"must be {_BOUNDS[kind]} {show_value(next(iter(ctx.values())))}{got}"
    if kind == "finite_number":
        return f"must be a finite number{got}"
    if kind in TYPE_ERRORS:
        return f"expected {TYPE_ERRORS[kind]}{got}"
    if kind == "literal_error":
        return f"must be one of {_expected_values(ctx)}{got}"
    if kind == "string_pattern_mismatch" and ctx.get("pattern") == IDENTIFIER_PATTERN:
        return f"must be a C identifier (letters, digits and _, not starting with a digit){got}"
    if kind == "string_too_long":
        return f"must be at most {ctx.get('max_length')} characters (got {len(str(value))})"
    if kind in ("too_short", "too_long"):
        return _length_message(kind, ctx)
    if kind == "value_error" and ctx.get("error") is not None:
        return str(ctx["error"])
    return str(e["msg"]).removeprefix("Value error, ")


def _reason(e: dict[str, Any], parts: list[Part], data: Any) -> tuple[list[Part], str]:
    """The user-facing (path, reason) for one pydantic error."""
    kind, ctx = e["type"], e.get("ctx") or {}
    if kind == "invalid_key":  # the offending key is the last part; name its mapping instead
        return parts[:-1], f"key {show_value(parts[-1])} is not a name; keys must be strings"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        # pydantic locates these at the union; the user wrote (or forgot) the tag key.
        tag_key = str(ctx.get("discriminator", "type")).strip("'")
        known = f"known types: {_known_tags(parts, data)}"
        if kind == "union_tag_not_found":
            return parts + [tag_key], f"required key is missing ({known})"
        what = f"{parts[-1]} " if parts and isinstance(parts[-1], str) else ""
        return parts + [tag_key], f"unknown {what}type {ctx.get('tag')!r} ({known})"
    error = ctx.get("error")
    if kind == "value_error" and isinstance(error, KeyedValueError):
        return parts + _split_path(error.key), error.reason
    return parts, _message(e, parts, data)


def _split_path(key: str) -> list[Part]:
    """Inverse of _path for the simple paths semantic checks write (a.b[0].c)."""
    out: list[Part] = []
    for name, index in re.findall(r"([^.\[\]]+)|\[(\d+)\]", key):
        out.append(int(index) if index else name)
    return out


def _tuple_length(errors: list[_Error], parts: list[Part], data: Any) -> str | None:
    """pydantic reports a short tuple as 'missing' items; say how many values were expected."""
    parent = parts[:-1]
    node = _node_at(parent, data)
    if not isinstance(node, list):
        return None
    highest = max(
        e.parts[-1]
        for e in errors
        if e.raw["type"] == "missing" and e.parts[:-1] == parent and isinstance(e.parts[-1], int)
    )
    return f"expected {highest + 1} values (got {len(node)})"


def _pick_branch(group: list[_Error]) -> _Error | tuple[list[Part], str]:
    """Several union branches rejected one value: the branch the value fits says the most."""
    union_at = group[0].union_at or 0
    specific = [e for e in group if e.raw["type"] not in TYPE_ERRORS]
    deeper = [e for e in group if len(e.parts) > union_at]
    if specific:
        return specific[0]
    if deeper:  # inside a list: the value is a list, so the element's error is the point
        return deeper[0]
    wanted = dict.fromkeys(TYPE_ERRORS[e.raw["type"]] for e in group)
    text = " or ".join(wanted).replace("a list", "a list of one value per joint")
    return group[0].parts[:union_at], f"expected {text} (got {show_value(group[0].raw.get('input'))})"


def _choose(raw_errors: list[dict[str, Any]], data: Any) -> tuple[list[Part], str]:
    """The one error worth reporting, as (path parts, reason)."""
    errors = [_clean(raw, data) for raw in raw_errors]
    first = errors[0]
    if first.union_at is not None:
        n = first.union_at
        group = [e for e in errors if e.union_at == n and e.parts[:n] == first.parts[:n]]
        # A discriminated union reports from one branch only; then pydantic's order stands.
        if len({e.tag for e in group}) > 1:
            picked = _pick_branch(group)
            if isinstance(picked, tuple):
                return picked
            first = picked
    if first.raw["type"] == "missing":
        if first.parts and isinstance(first.parts[-1], int):
            length = _tuple_length(errors, first.parts, data)
            if length:
                return first.parts[:-1], length
        # A missing key next to an unknown one is usually a typo of it: report the typo.
        parent = first.parts[:-1]
        typo = [e for e in errors if e.raw["type"] == "extra_forbidden" and e.parts[:-1] == parent]
        if typo:
            first = typo[0]
    return _reason(first.raw, first.parts, data)


def describe_validation_error(file: str, data: Any, err: ValidationError) -> DescriptionError:
    """Turn pydantic's error list into one DescriptionError."""
    parts, reason = _choose(err.errors(), data)
    return DescriptionError(file, _path(parts), _one_line(reason))


# --------------------------------------------------------------------------- public API


def _kind_of(data: Any) -> str:
    """What a non-mapping document is, in the user's terms."""
    if isinstance(data, list):
        return "a list"
    if isinstance(data, str):
        return f"the text {show_value(data)}"
    return show_value(data)


# Keys of a joint that come from the URDF (errors there name the URDF file and joint).
URDF_JOINT_KEYS = ("name", "type", "parent", "axis", "xyz", "rpy", "body")


def _urdf_error(err: DescriptionError, expanded: Any, robot_file: str) -> DescriptionError:
    """Restate an error about the expanded data in terms of the URDF joint or the robot file key.

    Quoted C names in the reason become the URDF names (they differ where a URDF name is not an
    identifier).
    """
    from .urdfxml import where

    reason = err.reason
    for c, name in expanded.urdf_names.items():
        reason = reason.replace(repr(c), repr(name)) if c != name else reason
    # other joints named in the reason by index, as the expanded data has them: by URDF name
    # (one naming per message: joints.panda_joint4 ... joints.panda_joint1, not joints[0])
    reason = re.sub(r"joints\[(\d+)\]", lambda m: child_path("joints", expanded.joints[int(m.group(1))].name), reason)
    match = re.match(r"joints\[(\d+)\](?:\.([A-Za-z_]+))?(.*)", err.key)
    if match is None:
        return DescriptionError(robot_file, err.key, reason)
    joint = expanded.joints[int(match.group(1))]
    key, rest = match.group(2) or "", match.group(3)
    if key in URDF_JOINT_KEYS or not key:
        head = where("joint", joint.name, joint.line)
        return DescriptionError(expanded.urdf, head + (f" {key}{rest}" if key else ""), reason)
    path = child_path(child_path("joints", joint.name), key) + rest
    return DescriptionError(robot_file, path, f"{reason} (after merging the URDF's values)")


def parse_urdf_robot(data: dict[str, Any], file: str) -> Robot:
    """A robot file with a `urdf` key: validate it, read the URDF, validate the result.

    The result carries its :class:`~smcgen.description.source.Source` (URDF names, warnings).
    """
    from . import urdf  # the URDF reader is only needed here

    try:
        spec = UrdfRobot.model_validate(data)
    except ValidationError as err:
        _ROOT.append(UrdfRobot)
        try:
            raise describe_validation_error(file, data, err) from None
        finally:
            _ROOT.pop()
    expanded = urdf.expand(spec, file)
    try:
        robot = parse(expanded.data, file)
    except DescriptionError as err:
        raise _urdf_error(err, expanded, file) from None
    robot = urdf.finish(robot, expanded)
    for joint in robot.joints:
        urdf_name = robot.source.urdf_name(joint.name)
        own = spec.joints.get(urdf_name)
        robot._joint_keys[joint.name] = child_path("joints", urdf_name)
        if own is None or own.actuator is None:
            robot._actuator_keys[joint.name] = "default_actuator"
    return robot


def parse(data: Any, file: str = "<robot>") -> Robot:
    """Validate already-parsed YAML data (a dict) into a :class:`Robot` (fixed joints merged)."""
    if data is None:
        raise DescriptionError(file, "", f"the file is empty; it must hold a mapping of keys ({TOP_KEYS})")
    if not isinstance(data, dict):
        raise DescriptionError(
            file, "", f"the file must hold a mapping of keys ({TOP_KEYS}), not {_kind_of(data)}"
        )
    try:
        robot = Robot.model_validate(data)
    except ValidationError as err:
        raise describe_validation_error(file, data, err) from None
    robot._joint_keys.update({j.name: f"joints[{k}]" for k, j in enumerate(robot.joints)})
    return merge_fixed(_relative_to(robot, file))


def _relative_to(robot: Robot, file: str) -> Robot:
    """The scenario's reference file, if any, as a path from the working folder (it is written
    relative to the robot file). Checked when the reference is read (smcgen.sim.references)."""
    sc = robot.scenario
    if sc is None or getattr(sc.reference, "type", None) != "file" or Path(sc.reference.path).is_absolute():
        return robot
    ref = sc.reference.model_copy(update={"path": str(Path(file).parent / sc.reference.path)})
    return robot.model_copy(update={"scenario": sc.model_copy(update={"reference": ref})})


def load_description(path: str | Path) -> Robot:
    """Read and validate a robot YAML file.

    Raises DescriptionError naming the file, the key path and the reason. A robot read from a
    URDF issues a DescriptionWarning per line of ``robot.source.warnings``.
    """
    file = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise DescriptionError(file, "", f"cannot read file (not UTF-8 text: {err.reason})") from None
    except OSError as err:
        raise DescriptionError(file, "", f"cannot read file ({err.strerror or err})") from None
    data = read_yaml(text, file)
    if isinstance(data, dict) and "urdf" in data:
        robot = parse_urdf_robot(data, file)
        for line in robot.source.warnings:
            warnings.warn(f"{robot.source.urdf}: {line}", DescriptionWarning, stacklevel=2)
        return robot
    return parse(data, file)
