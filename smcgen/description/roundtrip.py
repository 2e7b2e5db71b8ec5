"""Write new values into a user's robot file in place: comments, key order and layout kept.

`smcgen identify` and `smcgen tune` hand back the input file with some numbers changed. A person
wrote that file, so it must come back as they wrote it, with only those numbers different: this
module reads it with ruamel.yaml's round-trip loader (which keeps comments, order, flow or block
style and quoting), sets the values at the given key paths and writes the result atomically (a
temporary file beside the output, then one rename), so a failed or interrupted run never leaves
a half-written output and never touches an existing one.

It lives in the description stage because that is the only stage that reads robot files.
"""

from __future__ import annotations

import copy
import io
import math
import os
import stat
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.comments import CommentedMap, CommentedSeq
from ruamel.yaml.error import YAMLError
from ruamel.yaml.util import load_yaml_guess_indent

from ..errors import DescriptionError
from .load import child_path

KeyPath = tuple[str | int, ...]


class _Remove:
    """The value that removes a mapping key (smcgen tune: a key the new switching law refuses)."""

    def __repr__(self) -> str:
        return "REMOVE"


REMOVE = _Remove()


def _yaml(text: str) -> YAML:
    yaml = YAML(typ="rt")
    # Indent as the file does (lists under a key indented or not): guessed from its text.
    # The guess gives the sequence indent and the dash offset; mappings indent by their difference.
    _, sequence, offset = load_yaml_guess_indent(text)
    sequence = sequence or 2
    offset = offset or 0
    yaml.indent(mapping=max(sequence - offset, 2), sequence=max(sequence, offset + 2), offset=offset)
    yaml.preserve_quotes = True
    yaml.width = 4096  # never fold a long flow sequence that was one line
    yaml.representer.add_representer(float, _represent_float)
    return yaml


def _represent_float(representer: Any, value: float) -> Any:
    """Shortest repr that reads back to the same double; YAML spellings for inf and nan."""
    if math.isnan(value):
        text = ".nan"
    elif math.isinf(value):
        text = ".inf" if value > 0 else "-.inf"
    else:
        text = repr(value)
    return representer.represent_scalar("tag:yaml.org,2002:float", text)


def _plain(value: Any) -> Any:
    """NumPy scalars and arrays as Python floats, ints and lists (ruamel knows only those)."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return float(value)
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, Sequence):
        return [_plain(v) for v in value]
    return value


def _assign(node: Any, key: str | int, value: Any) -> None:
    """Set node[key], reusing an existing sequence of the same length so its style is kept."""
    old = node[key] if _has(node, key) else None
    if isinstance(old, CommentedSeq) and isinstance(value, list) and len(old) == len(value):
        for i, item in enumerate(value):
            _assign(old, i, item)
        return
    if isinstance(value, list) and not isinstance(old, CommentedSeq):
        seq = CommentedSeq(value)
        seq.fa.set_flow_style()  # short numeric lists read best on one line, as the examples have them
        value = seq
    elif isinstance(value, dict) and not isinstance(old, CommentedMap):
        value = CommentedMap(value)
    elif isinstance(value, dict) and isinstance(old, CommentedMap):
        for k, v in value.items():
            _assign(old, k, v)
        return
    node[key] = value


def _has(node: Any, key: str | int) -> bool:
    if isinstance(node, CommentedMap):
        return key in node
    return isinstance(node, CommentedSeq) and isinstance(key, int) and 0 <= key < len(node)


class _Sharing:
    """Which containers the YAML shares: merged (`<<: *anchor`) and aliased (`*anchor`) ones.

    Writing into an anchored mapping would silently change every mapping that merges it; the
    writer pins the old value in those instead, so only the addressed key path changes.
    """

    def __init__(self, root: Any) -> None:
        self.mergers: dict[int, list[CommentedMap]] = {}
        self.count: dict[int, int] = {}
        self._walk(root)

    def _walk(self, node: Any) -> None:
        if not isinstance(node, (CommentedMap, CommentedSeq)):
            return
        self.count[id(node)] = self.count.get(id(node), 0) + 1
        if self.count[id(node)] > 1:
            return
        if isinstance(node, CommentedMap):
            for source in getattr(node, "merge", []) or []:
                self.mergers.setdefault(id(source), []).append(node)  # walked where it is written
            children = [v for k, v in node.non_merged_items()]
        else:
            children = list(node)
        for child in children:
            self._walk(child)

    def aliased(self, node: Any) -> bool:
        return self.count.get(id(node), 0) > 1

    def before_write(self, node: Any, key: str | int) -> None:
        """Make node[key] safe to change: own it, and pin the old value where it was merged."""
        if not isinstance(node, CommentedMap):
            return
        old = node[key] if key in node else None
        for merger in self.mergers.get(id(node), []):
            if key in node and not merger._unmerged_contains(key):
                self.before_write(merger, key)  # mergers of mergers first
                merger[key] = copy.deepcopy(old)
        if key in node and not node._unmerged_contains(key):
            node[key] = copy.deepcopy(old)  # inherited through a merge: write our own copy


def render_yaml(source: Path, changes: Mapping[KeyPath, Any]) -> str:
    """The text of `source` with every `changes[path] = value` applied.

    changes: key path (tuple of mapping keys and sequence indices, e.g.
    ("controller", "gains", "K")) to the new value. Missing mappings on the way are created;
    a missing sequence index, or a path through a scalar, is an error. The value REMOVE removes the
    key (nothing happens when it is not there).
    Raises DescriptionError naming the file and the key path.
    """
    name = str(source)
    try:
        text = Path(source).read_text(encoding="utf-8")
    except OSError as exc:
        raise DescriptionError(name, "", f"cannot read: {exc.strerror or exc}") from None
    try:
        yaml = _yaml(text)
        data = yaml.load(text)
    except YAMLError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "parse error"
        raise DescriptionError(name, "", f"not valid YAML: {first}") from None
    if not isinstance(data, CommentedMap):
        raise DescriptionError(name, "", "the top level must be a mapping")
    for path, value in changes.items():
        sharing = _Sharing(data)  # again per change: a pinned copy is a new container
        if not path:
            raise DescriptionError(name, "", "an empty key path cannot be written")
        node: Any = data
        where = ""
        for part in path[:-1]:
            where = child_path(where, part)
            if not _has(node, part):
                if not isinstance(node, CommentedMap) or isinstance(part, int):
                    raise DescriptionError(name, where, "not in the file, cannot write below it")
                node[part] = CommentedMap()
            sharing.before_write(node, part)
            node = node[part]
            if sharing.aliased(node):
                raise DescriptionError(name, where, "is shared through a YAML alias: write it out to change one copy")
            if not isinstance(node, (CommentedMap, CommentedSeq)):
                raise DescriptionError(name, where, "is a value, not a section: cannot write below it")
        last = path[-1]
        where = child_path(where, last)
        if isinstance(node, CommentedSeq) and not _has(node, last):
            raise DescriptionError(name, where, "index out of range")
        if isinstance(node, CommentedMap) and isinstance(last, int):
            raise DescriptionError(name, where, "is a mapping, not a list")
        sharing.before_write(node, last)
        if value is REMOVE:
            if isinstance(node, CommentedMap) and last in node:
                del node[last]
            continue
        _assign(node, last, _plain(value))
    stream = io.StringIO()
    yaml.dump(data, stream)
    return stream.getvalue()


def relocated(source: Path, out: Path) -> dict[KeyPath, Any]:
    """The source's relative ``urdf`` path re-expressed from out's folder, when out is written
    elsewhere: the written file must read the same URDF (an absolute path is kept as it is)."""
    here, there = Path(source).resolve().parent, Path(out).resolve().parent
    if here == there:
        return {}
    try:
        data = YAML(typ="safe", pure=True).load(Path(source).read_text(encoding="utf-8"))
    except (OSError, YAMLError):
        return {}  # render_yaml says what is wrong
    urdf = data.get("urdf") if isinstance(data, dict) else None
    if not isinstance(urdf, str) or Path(urdf).is_absolute():
        return {}
    return {("urdf",): Path(os.path.relpath(here / urdf, there)).as_posix()}


def update_yaml(source: Path, out: Path, changes: Mapping[KeyPath, Any]) -> None:
    """Write `source` with `changes` applied to `out` (which may be `source`), atomically.

    Nothing is written when any change fails (DescriptionError); an existing `out` is replaced
    only by a complete file. A relative ``urdf`` follows the file to out's folder (relocated).
    """
    text = render_yaml(source, {**relocated(source, out), **changes})
    out = Path(out)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent or Path("."))
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        # mkstemp makes the file private (0600): give it the mode of the file it replaces, else
        # that of the source (a tuned copy of a file is as readable as the file).
        os.chmod(tmp, stat.S_IMODE((out if out.exists() else Path(source)).stat().st_mode))
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
