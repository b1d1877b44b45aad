"""Load stage: YAML text in, plain Python data plus a map of line/column marks out.

PyYAML's own constructor forgets where values came from and happily expands alias
bombs, so we compose the node graph (linear in the text, aliases stay shared) and
build the data ourselves: counting every node we materialise, refusing duplicate
keys, and remembering the mark of every key and value by its path.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .errors import BehaviorFileError, Diagnostic

# A behavior file has a few hundred nodes; these bounds only stop hostile input.
MAX_NODES = 50_000
MAX_DEPTH = 64
MAX_BYTES = 2_000_000

PathKey = tuple[str | int, ...]


@dataclass
class SourceMap:
    """Where each value (and each mapping key) of a loaded document sits in its file."""

    file: str
    values: dict[PathKey, tuple[int, int]] = field(default_factory=dict)
    keys: dict[PathKey, tuple[int, int]] = field(default_factory=dict)

    def locate(self, path: PathKey, *, key: bool = False) -> tuple[int, int]:
        """The (line, col) of ``path``, or of its nearest ancestor that has a mark."""
        path = tuple(path)
        while True:
            if key and path in self.keys:
                return self.keys[path]
            if path in self.values:
                return self.values[path]
            if not path:
                return (1, 1)
            path = path[:-1]

    def diagnostic(
        self, path: PathKey, message: str, *, key: bool = False, **extra: Any
    ) -> Diagnostic:
        line, col = self.locate(path, key=key)
        return Diagnostic(self.file, line, col, format_path(path), message, **extra)


def format_path(path: PathKey) -> str:
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


@dataclass
class Loaded:
    data: Any
    source: SourceMap


class _Builder:
    def __init__(self, source: SourceMap) -> None:
        self.source = source
        self.count = 0
        self.scalars = yaml.constructor.SafeConstructor()
        self.merged: dict[int, list[tuple[yaml.Node, yaml.Node]]] = {}  # by id(node)

    def fail(self, node: yaml.Node | None, message: str) -> BehaviorFileError:
        line, col = _mark(node) if node is not None else (1, 1)
        return BehaviorFileError([Diagnostic(self.source.file, line, col, "", message)])

    def build(self, node: yaml.Node, path: PathKey, depth: int) -> Any:
        self.count += 1
        if self.count > MAX_NODES:
            raise self.fail(
                node,
                f"document expands to more than {MAX_NODES} values "
                "(an alias bomb?); refusing to load it",
            )
        if depth > MAX_DEPTH:
            raise self.fail(node, f"document nests deeper than {MAX_DEPTH} levels")
        self.source.values[path] = _mark(node)
        if isinstance(node, yaml.MappingNode):
            return self._mapping(node, path, depth)
        if isinstance(node, yaml.SequenceNode):
            return [self.build(item, (*path, i), depth + 1) for i, item in enumerate(node.value)]
        try:
            return self.scalars.construct_object(node)
        except yaml.YAMLError as exc:
            raise self.fail(node, f"bad scalar: {exc}") from None
        except (ValueError, OverflowError) as exc:  # e.g. a timestamp out of range
            raise self.fail(node, f"bad scalar {node.value!r}: {exc}") from None

    def _mapping(self, node: yaml.MappingNode, path: PathKey, depth: int) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key_node, value_node in self._merged_pairs(node):
            if not isinstance(key_node, yaml.ScalarNode):
                raise self.fail(key_node, "mapping keys must be plain names, not collections")
            # Keys are names: `On`, `yes` or `1` must stay the string the user typed.
            key = str(key_node.value)
            if key in out:
                raise self.fail(key_node, f"duplicate key {key!r}")
            self.source.keys[(*path, key)] = _mark(key_node)
            out[key] = self.build(value_node, (*path, key), depth + 1)
        return out

    def _merged_pairs(self, node: yaml.MappingNode) -> list[tuple[yaml.Node, yaml.Node]]:
        """Expand ``<<: *anchor`` merge keys; explicit keys win over merged ones.

        Memoised per node and charged to the node budget: shared anchors merged into each
        other would otherwise expand exponentially (a merge-key alias bomb)."""
        known = self.merged.get(id(node))
        if known is not None:
            return known
        pairs = self._expand_merges(node)
        self.count += len(pairs)
        if self.count > MAX_NODES:
            raise self.fail(
                node,
                f"document expands to more than {MAX_NODES} values "
                "(an alias bomb?); refusing to load it",
            )
        self.merged[id(node)] = pairs
        return pairs

    def _expand_merges(self, node: yaml.MappingNode) -> list[tuple[yaml.Node, yaml.Node]]:
        own, merged = [], []
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                sources = (
                    value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
                )
                for src in sources:
                    if not isinstance(src, yaml.MappingNode):
                        raise self.fail(src, "'<<' merge needs a mapping")
                    merged.extend(self._merged_pairs(src))
            else:
                own.append((key_node, value_node))
        own_keys = {k.value for k, _ in own if isinstance(k, yaml.ScalarNode)}
        seen: set[str] = set()
        result = []
        for key_node, value_node in merged:
            name = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
            if name in own_keys or name in seen:
                continue
            seen.add(name)
            result.append((key_node, value_node))
        return result + own


def _mark(node: yaml.Node) -> tuple[int, int]:
    mark = node.start_mark
    return (mark.line + 1, mark.column + 1)


def load_text(text: str, file: str = "<string>") -> Loaded:
    """Parse one YAML document, keeping marks. Raises BehaviorFileError, never anything else."""
    source = SourceMap(file)
    try:
        nodes = list(yaml.compose_all(text, Loader=yaml.SafeLoader))
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = exc.problem or exc.context or "invalid YAML"
        context = f" ({exc.context})" if exc.context and exc.problem else ""
        raise BehaviorFileError(
            [Diagnostic(file, line, col, "", f"invalid YAML: {problem}{context}")]
        ) from None
    except yaml.YAMLError as exc:
        raise BehaviorFileError([Diagnostic(file, 1, 1, "", f"invalid YAML: {exc}")]) from None
    except RecursionError:
        raise BehaviorFileError(
            [Diagnostic(file, 1, 1, "", "invalid YAML: nesting is too deep")]
        ) from None
    nodes = [n for n in nodes if n is not None]
    if not nodes:
        raise BehaviorFileError([Diagnostic(file, 1, 1, "", "the file is empty")])
    if len(nodes) > 1:
        line, col = _mark(nodes[1])
        raise BehaviorFileError(
            [Diagnostic(file, line, col, "", "expected one YAML document, found several")]
        )
    builder = _Builder(source)
    try:
        data = builder.build(nodes[0], (), 0)
    except RecursionError:
        raise BehaviorFileError(
            [Diagnostic(file, 1, 1, "", "invalid YAML: nesting is too deep")]
        ) from None
    return Loaded(data, source)


def load_file(path: str | Path, name: str | None = None) -> Loaded:
    """Read and parse a file; unreadable, oversized or non-UTF-8 files get located errors.
    ``name`` is what diagnostics call it (default: the path; ``<stdin>`` for a pipe)."""
    name = str(path) if name is None else name
    try:
        # Read at most one byte past the limit: /dev/zero or a pipe never ends.
        with open(path, "rb") as stream:
            raw = stream.read(MAX_BYTES + 1)
    except IsADirectoryError:
        raise BehaviorFileError(
            [Diagnostic(name, 0, 0, "", "is a directory, not a file")]
        ) from None
    except OSError as exc:
        raise BehaviorFileError(
            [Diagnostic(name, 0, 0, "", f"cannot read file: {exc.strerror or exc}")]
        ) from None
    if len(raw) > MAX_BYTES:
        raise BehaviorFileError(
            [Diagnostic(name, 1, 1, "", f"file is larger than {MAX_BYTES} bytes")]
        )
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise BehaviorFileError(
            [Diagnostic(name, line, col, "", "file is not UTF-8 text (binary data?)")]
        ) from None
    if "\x00" in text:
        offset = text.index("\x00")
        line = text.count("\n", 0, offset) + 1
        col = offset - (text.rfind("\n", 0, offset) + 1) + 1
        raise BehaviorFileError(
            [Diagnostic(name, line, col, "", "file contains NUL bytes (binary data?)")]
        )
    return load_text(text, name)
