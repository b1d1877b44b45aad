"""Load stage: YAML text in, plain Python data plus a map of line/column marks out.

PyYAML's own constructor forgets where values came from and happily expands alias
bombs, so we compose the node graph (linear in the text, aliases stay shared) and
build the data ourselves: counting every node we materialise, refusing duplicate
keys, and remembering the mark of every key and value by its path.

Composition uses libyaml (PyYAML's C parser) when PyYAML was built with it: the same
nodes and marks, about 15x faster than the pure-Python parser, which stays the fallback.
"""

from __future__ import annotations

import datetime
import functools
import gc
import itertools
import math
import operator
import os
import re
import stat
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TypeVar

import yaml

from . import reads
from .errors import BehaviorFileError, Diagnostic, in_reading_order

T = TypeVar("T")

# A behavior file has a few hundred nodes; these bounds only stop hostile input. Plain
# nodes are bounded by the file's size (a 5,000-state FSM is ~100,000 nodes, 0.7 MB);
# values reached through aliases and merge keys are counted apart: only they can grow
# exponentially in the size of the text (an alias bomb).
MAX_NODES = 400_000
MAX_ALIAS_VALUES = 50_000
MAX_DEPTH = 64
MAX_BYTES = 2_000_000

_BASE_LOADER: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_STR_TAG = "tag:yaml.org,2002:str"
_MERGE_TAG = "tag:yaml.org,2002:merge"
_INT_TAG = "tag:yaml.org,2002:int"
_NUMBER_TAGS = frozenset({_INT_TAG, "tag:yaml.org,2002:float"})
_MAP_TAG, _SEQ_TAG = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"
# The tags a plain key can resolve to (`1`, `yes`, `null`, `2024-01-01`): a key is the text
# the user typed whatever it resolves to, but a key tagged otherwise (`!foo A:`) is refused.
_KEY_TAGS = frozenset(
    f"tag:yaml.org,2002:{kind}" for kind in ("str", "int", "float", "bool", "null", "timestamp")
)
# YAML's types a behavior has no use for, refused as an unknown tag is: a binary value
# would pass as text (`!!binary aGVsbG8=` is 'hello'), the collections as plain ones.
_REFUSED_TAGS = {
    "tag:yaml.org,2002:binary": "binary data (!!binary); write text",
    "tag:yaml.org,2002:set": "a set (!!set); write a mapping or a list",
    "tag:yaml.org,2002:omap": "an ordered mapping (!!omap); write a mapping",
    "tag:yaml.org,2002:pairs": "pairs (!!pairs); write a mapping",
}
# What YAML counts as a line break, as its marks do.
_LINE_BREAK = re.compile("\r\n|[\n\r\x85\u2028\u2029]")
_DECIMAL = re.compile(r"[-+]?((0|[1-9][0-9]*)|[0-9]+\.[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?")


class _Loader(_BASE_LOADER):  # type: ignore[misc, valid-type]
    """The safe loader, with the three methods its composer calls for every node made
    cheap. The resolver runs up to a dozen regular expressions per scalar, and big files
    repeat their scalars (``bumper``, ``t > STEP``) thousands of times: its answers are
    memoised per document. The other two keep track of the path for path resolvers
    (yaml.add_path_resolver): with none registered, the tag depends on the kind, value
    and implicit flags alone, and the bookkeeping is skipped by C no-ops (not Python
    methods, which cost a call per node)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        if not self.yaml_path_resolvers:
            self.resolve = functools.lru_cache(maxsize=None)(super().resolve)
            self.descend_resolver = operator.is_  # (parent, index): ignored
            self.ascend_resolver = tuple  # (): ignored

    def dispose(self) -> None:
        super().dispose()
        self.__dict__.pop("resolve", None)  # the memo holds a bound method: a cycle


@contextmanager
def paused_gc() -> Iterator[None]:
    """Run a block with the cyclic garbage collector paused (reference counting still
    frees everything acyclic at once). Loading and validating a big file allocates
    hundreds of thousands of containers that all stay alive, and the collector would
    rescan them again and again: a third of a 5,000-state file's validation time.
    Nested blocks and a collector already off are left as they were."""
    if not gc.isenabled():
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.enable()


PathKey = tuple[str | int, ...]


@dataclass(frozen=True)
class Spot:
    """A place inside a string value: the character at ``offset`` of ``text`` (the value
    as loaded), with the message to give when a diagnostic can be put there (one that
    need not say where in the value it is)."""

    text: str
    offset: int
    message: str
    # A bracket never closed: the file may show that a comma cut the value short (see
    # SourceMap.cut_by_comma), and the diagnostic then says so (FLOW_COMMA_HINT).
    unclosed: bool = False


FLOW_COMMA_HINT = " (inside a YAML {...} or [...] a comma ends the value: quote the expression)"


@dataclass
class SourceMap:
    """Where each value (and each mapping key) of a loaded document sits in its file."""

    file: str
    values: dict[PathKey, tuple[int, int]] = field(default_factory=dict)
    keys: dict[PathKey, tuple[int, int]] = field(default_factory=dict)
    # The document's text, to find a character inside a value (see ``column_of``), and
    # its lines, split on first use.
    text: str = field(default="", repr=False, compare=False)
    _lines: list[str] | None = field(default=None, init=False, repr=False, compare=False)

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

    def column_of(self, path: PathKey, spot: Spot) -> int | None:
        """The file column of ``spot``'s character, in the value at ``path``; None when
        the text there is not the value character for character: a block (``|``, ``>``)
        or multi-line scalar, an escape before the spot, a tag. A quoted value starts
        one column after its mark. An offset just past the end is the column after it."""
        mark = self.values.get(tuple(path))
        if mark is None or not self.text:
            return None
        line, col = mark
        raw = self._line(line)
        start = col - 1
        if raw[start : start + 1] in ("'", '"'):
            start += 1
        shown = min(spot.offset + 1, len(spot.text))
        if raw[start : start + shown] != spot.text[:shown]:
            return None
        return start + spot.offset + 1

    def _line(self, line: int) -> str:
        """The text of the file's line ``line`` (from 1); '' past its end."""
        if self._lines is None:
            self._lines = _LINE_BREAK.split(self.text)
        return self._lines[line - 1] if 0 < line <= len(self._lines) else ""

    def cut_by_comma(self, path: PathKey, value: str) -> bool:
        """Whether the value at ``path`` (``value``, as loaded) is a plain scalar that a
        comma ended: inside a flow collection, {...} or [...], a comma ends an unquoted
        value, so `{turn: uniform(-pi, pi)}` loads `uniform(-pi`. A quoted or block
        value, or one a comma does not follow in the file, was not cut."""
        mark = self.values.get(tuple(path))
        if mark is None or not self.text:
            return False
        raw = self._line(mark[0])
        start = mark[1] - 1
        if raw[start : start + 1] in ("'", '"', "|", ">"):
            return False
        if raw[start : start + len(value)] != value:  # (over several lines, tagged)
            return False
        return raw[start + len(value) :].lstrip(" \t").startswith(",")

    def diagnostic(
        self,
        path: PathKey,
        message: str,
        *,
        key: bool = False,
        spot: Spot | None = None,
        **extra: Any,
    ) -> Diagnostic:
        """The diagnostic at ``path``'s key or value; with a ``spot`` inside the value, at
        that character with the spot's message, when the file shows where it is (else at
        the value, with ``message``). A bracket never closed in a value a comma cut
        short says so (FLOW_COMMA_HINT)."""
        if spot is not None and spot.unclosed and not key and self.cut_by_comma(path, spot.text):
            message += FLOW_COMMA_HINT
            spot = replace(spot, message=spot.message + FLOW_COMMA_HINT)
        line, col = self.locate(path, key=key)
        column = self.column_of(path, spot) if spot is not None and not key else None
        if spot is not None and column is not None:
            col, message = column, spot.message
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
    # Mistakes that did not stop the load (duplicate keys, refused tags; see load_text's
    # salvage): the caller reports them with its own findings.
    problems: list[Diagnostic] = field(default_factory=list)
    # The (start, end) marks of each node whose tag was refused: a finding inside one is
    # about the stand-in value (see _Builder.refuse_tag), which its refusal covers.
    refused: list[tuple[tuple[int, int], tuple[int, int]]] = field(default_factory=list)

    def reportable(self, findings: list[Diagnostic]) -> list[Diagnostic]:
        """The load's problems and the ``findings`` not about a refused node's stand-in."""
        spans, file = self.refused, self.source.file
        kept = [
            d
            for d in findings
            if d.file != file or not any(a <= (d.line, d.col) < b for a, b in spans)
        ]
        return [*self.problems, *kept]

    def checked(self, check: Callable[[], T]) -> T:
        """What ``check`` makes of this load (a world, a spec), its mistakes (raised as a
        BehaviorFileError) reported with the load's problems in one pass, in reading order;
        the load's problems alone when ``check`` finds nothing."""
        try:
            made = check()
        except BehaviorFileError as exc:
            raise BehaviorFileError(in_reading_order(self.reportable(exc.diagnostics))) from None
        if self.problems:
            raise BehaviorFileError(in_reading_order(self.problems))
        return made


class _Builder:
    def __init__(self, source: SourceMap, merges: bool = True) -> None:
        self.source = source
        self.count = 0  # values built from the text's own nodes
        self.aliased = 0  # values built again through an alias or a merge key
        self.seen: set[int] = set()  # id() of every node built once already
        self.scalars = yaml.constructor.SafeConstructor()
        self.merged: dict[int, list[tuple[yaml.Node, yaml.Node]]] = {}  # by id(node)
        self.merges = merges  # False: the document has no merge key (see _load_text)
        self.problems: list[Diagnostic] = []  # duplicate keys, refused tags: it goes on
        self.duplicates: set[tuple[int, int]] = set()  # their marks
        self.refused: dict[tuple[int, int], tuple[int, int]] = {}  # start -> end mark

    def duplicate(self, key_node: yaml.Node, here: PathKey) -> None:
        """A key met twice in one mapping: reported, its second value dropped (the first
        stays, with its marks), and the load goes on to find every other mistake."""
        line, col = _mark(key_node)
        if (line, col) in self.duplicates:
            return  # the same mapping again, through an alias: reported once
        self.duplicates.add((line, col))
        first_line, first_col = self.source.keys[here]
        message = f"duplicate key {here[-1]!r} (first at {first_line}:{first_col})"
        self.problems.append(Diagnostic(self.source.file, line, col, format_path(here), message))

    def fail(self, node: yaml.Node | None, message: str, path: PathKey = ()) -> BehaviorFileError:
        line, col = _mark(node) if node is not None else (1, 1)
        return BehaviorFileError(
            [Diagnostic(self.source.file, line, col, format_path(path), message)]
        )

    def charge(self, node: yaml.Node, n: int, aliased: bool) -> None:
        if aliased:
            self.aliased += n
            if self.aliased > MAX_ALIAS_VALUES:
                raise self.fail(
                    node,
                    f"aliases and merge keys expand to more than {MAX_ALIAS_VALUES} values "
                    "(an alias bomb?); refusing to load it",
                )
        else:
            self.count += n
            if self.count > MAX_NODES:
                raise self.too_many(node)

    def too_many(self, node: yaml.Node) -> BehaviorFileError:
        return self.fail(node, f"document has more than {MAX_NODES} values; refusing to load it")

    def build(self, node: yaml.Node, path: PathKey, depth: int, aliased: bool = False) -> Any:
        # The composer hands out the anchored node itself for every alias: a node met a
        # second time, and everything under it, is an alias expansion.
        seen = self.seen
        if id(node) in seen:
            aliased = True
        else:
            seen.add(id(node))
        self.charge(node, 1, aliased)
        if depth > MAX_DEPTH:
            raise self.fail(node, f"document nests deeper than {MAX_DEPTH} levels")
        mark = node.start_mark
        self.source.values[path] = (mark.line + 1, mark.column + 1)
        if isinstance(node, yaml.MappingNode):
            self.collection_tag(node, path)
            return self._mapping(node, path, depth, aliased)
        if isinstance(node, yaml.SequenceNode):
            self.collection_tag(node, path)
            return [
                self.build(item, (*path, i), depth + 1, aliased)
                for i, item in enumerate(node.value)
            ]
        return self._scalar(node, path)

    def refuse_tag(self, node: yaml.Node, path: PathKey, why: str | None = None) -> None:
        """A node with a tag the file may not use (see _REFUSED_TAGS), or no known tag:
        reported (once, met again through an alias), and the load goes on to find every
        other mistake, the node built as if untagged (a scalar as its text)."""
        start = _mark(node)
        if start in self.refused:
            return
        end = node.end_mark
        self.refused[start] = (end.line + 1, end.column + 1)
        if why is None:
            why = _REFUSED_TAGS.get(node.tag)
            why = why or f"could not determine a constructor for the tag {node.tag!r}"
        message = why if why.startswith("bad value") else f"bad value: {why}"
        self.problems.append(Diagnostic(self.source.file, *start, format_path(path), message))

    def collection_tag(self, node: yaml.Node, path: PathKey) -> None:
        """A mapping or a list is built as one whatever its tag: refuse any other tag."""
        if node.tag != (_MAP_TAG if isinstance(node, yaml.MappingNode) else _SEQ_TAG):
            self.refuse_tag(node, path)

    def _scalar(self, node: yaml.Node, path: PathKey) -> Any:
        if node.tag == _STR_TAG:
            return node.value  # the common case, without the constructor's bookkeeping
        if node.tag in _REFUSED_TAGS:
            self.refuse_tag(node, path)
            return node.value
        if node.tag in _NUMBER_TAGS and not _DECIMAL.fullmatch(node.value):
            # YAML 1.1 also reads 0x10, 0o17, 017, 1_000 and 1:30 as numbers; behaviors
            # take decimal numbers only (as expressions and --set do): kept as the text,
            # it is reported where a number is expected.
            return node.value
        try:
            return self.scalars.construct_object(node)
        except yaml.MarkedYAMLError as exc:  # e.g. an unknown tag such as `!foo`
            self.refuse_tag(node, path, exc.problem or exc.context)
        except yaml.YAMLError as exc:
            self.refuse_tag(node, path, f"bad value: {_one_line(str(exc))}")
        except (ValueError, OverflowError) as exc:  # e.g. a timestamp out of range
            if node.tag == _INT_TAG:  # (decimal digits: only past Python's 4300-digit limit)
                shown = digits_text(node.value.lstrip("+"))
                self.refuse_tag(node, path, f"bad value {shown}: the number is too large")
                return node.value
            self.refuse_tag(node, path, f"bad value {node.value!r}: {_one_line(str(exc))}")
        except Exception:  # the constructor slips on an explicit tag's bad text:
            # `!!bool maybe` is a KeyError, `!!timestamp abc` an AttributeError
            kind = node.tag.rsplit(":", 1)[-1]
            self.refuse_tag(node, path, f"bad value {node.value!r}: not a valid !!{kind}")
        # Refused (reported, the load goes on): built as its text.
        return node.value

    def _mapping(
        self, node: yaml.MappingNode, path: PathKey, depth: int, aliased: bool
    ) -> dict[str, Any]:
        out: dict[str, Any] = {}
        keys, values, seen = self.source.keys, self.source.values, self.seen
        # A plain (unaliased) scalar value is built right here, exactly as build() would
        # build it: most values of a behavior file are, and a call per value is most of
        # the time of loading a big file.
        inline = not aliased and depth + 1 <= MAX_DEPTH
        for key_node, value_node in self._merged_pairs(node) if self.merges else node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise self.fail(key_node, "mapping keys must be plain names, not collections", path)
            # Keys are names: `On`, `yes` or `1` must stay the string the user typed.
            key = str(key_node.value)
            here = (*path, key)
            if key_node.tag not in _KEY_TAGS:
                self.refuse_tag(key_node, here)
            if key in out:
                self.duplicate(key_node, here)
                continue
            mark = key_node.start_mark
            keys[here] = (mark.line + 1, mark.column + 1)
            if inline and type(value_node) is yaml.ScalarNode and id(value_node) not in seen:
                seen.add(id(value_node))
                self.count += 1
                if self.count > MAX_NODES:
                    raise self.too_many(value_node)
                mark = value_node.start_mark
                values[here] = (mark.line + 1, mark.column + 1)
                out[key] = (
                    value_node.value
                    if value_node.tag == _STR_TAG
                    else self._scalar(value_node, here)
                )
            else:
                out[key] = self.build(value_node, here, depth + 1, aliased)
        return out

    def _merged_pairs(self, node: yaml.MappingNode) -> list[tuple[yaml.Node, yaml.Node]]:
        """Expand ``<<: *anchor`` merge keys; explicit keys win over merged ones.

        Memoised per node and charged to the node budget: shared anchors merged into each
        other would otherwise expand exponentially (a merge-key alias bomb)."""
        if not any(key.tag == _MERGE_TAG for key, _ in node.value):
            return node.value  # no merge key: nothing to expand (nearly every mapping)
        known = self.merged.get(id(node))
        if known is not None:
            return known
        pairs = self._expand_merges(node)
        if len(pairs) != len(node.value):
            self.charge(node, len(pairs), aliased=True)
        self.merged[id(node)] = pairs
        return pairs

    def _expand_merges(self, node: yaml.MappingNode) -> list[tuple[yaml.Node, yaml.Node]]:
        own, merged = [], []
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE_TAG:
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


class _PlainBuilder(_Builder):
    """The builder for a document without anchors and merge keys (nearly every behavior
    file), which builds each node exactly once, at a path of its own: nothing to track,
    and the node budget is the number of marks recorded, in build order. ``check`` runs
    when the build ends or fails, and reports what the plain builder would have reported
    first: the value past the budget, before any later error."""

    def check(self) -> None:
        values = self.source.values
        if len(values) > MAX_NODES:
            line, col = next(itertools.islice(values.values(), MAX_NODES, None))
            message = f"document has more than {MAX_NODES} values; refusing to load it"
            # Only the duplicate keys the other builder would have met before stopping.
            before = [p for p in self.problems if (p.line, p.col) < (line, col)]
            raise BehaviorFileError([*before, Diagnostic(self.source.file, line, col, "", message)])

    def build(self, node: yaml.Node, path: PathKey, depth: int, aliased: bool = False) -> Any:
        mark = node.start_mark
        self.source.values[path] = (mark.line + 1, mark.column + 1)  # counted (see check)
        if depth > MAX_DEPTH:
            raise self.fail(node, f"document nests deeper than {MAX_DEPTH} levels")
        if isinstance(node, yaml.MappingNode):
            self.collection_tag(node, path)
            return self._mapping(node, path, depth, False)
        if isinstance(node, yaml.SequenceNode):
            self.collection_tag(node, path)
            return [self.build(item, (*path, i), depth + 1) for i, item in enumerate(node.value)]
        return self._scalar(node, path)

    def _mapping(
        self, node: yaml.MappingNode, path: PathKey, depth: int, aliased: bool
    ) -> dict[str, Any]:
        out: dict[str, Any] = {}
        keys, values = self.source.keys, self.source.values
        inline = depth + 1 <= MAX_DEPTH  # a scalar value is built here (see _Builder)
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise self.fail(key_node, "mapping keys must be plain names, not collections", path)
            key = str(key_node.value)
            here = (*path, key)
            if key_node.tag not in _KEY_TAGS:
                self.refuse_tag(key_node, here)
            if key in out:
                self.duplicate(key_node, here)
                continue
            mark = key_node.start_mark
            keys[here] = (mark.line + 1, mark.column + 1)
            if inline and type(value_node) is yaml.ScalarNode:
                mark = value_node.start_mark
                values[here] = (mark.line + 1, mark.column + 1)
                out[key] = (
                    value_node.value
                    if value_node.tag == _STR_TAG
                    else self._scalar(value_node, here)
                )
            else:
                out[key] = self.build(value_node, here, depth + 1)
        return out


def digits_text(value: object) -> str:
    """A huge number for a message: its first digits and how many there are. (Integers
    longer than Python's 4300-digit limit reach expressions as text: the load refuses
    them, and ast.parse would, past the 2000-character limit on an expression.)"""
    text = str(value)
    return text if len(text) <= 20 else f"{text[:10]}... ({len(text)} digits)"


def describe(value: Any) -> str:
    """A loaded value as YAML writes it, for a message's "got ...": never a Python repr
    (``None``, ``True``, ``datetime.date(2024, 1, 1)``). Text stays quoted."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, datetime.datetime):  # (a datetime is a date too: test it first)
        return f"a date and time {value.isoformat(sep=' ')}"
    if isinstance(value, datetime.date):
        return f"a date {value.isoformat()}"
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else ".inf" if value > 0 else "-.inf"
    if isinstance(value, str | int | float):
        return repr(value)
    return f"a {type(value).__name__}"


def _mark(node: yaml.Node) -> tuple[int, int]:
    mark = node.start_mark
    return (mark.line + 1, mark.column + 1)


def _one_line(text: str) -> str:
    """PyYAML's messages span lines ("in <unicode string>, line 3 ..."): keep the first."""
    return text.strip().splitlines()[0] if text.strip() else "invalid"


def _position(text: str, offset: int) -> tuple[int, int]:
    """1-based (line, column) of a character offset."""
    offset = max(0, min(offset, len(text)))
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def load_text(text: str, file: str = "<string>", *, salvage: bool = False) -> Loaded:
    """Parse one YAML document, keeping marks. Raises BehaviorFileError, never anything else.
    Every duplicate key is reported; ``salvage``: in ``Loaded.problems`` instead of raised,
    the first value kept, for a caller that reports them with its own findings."""
    with paused_gc():
        loaded = _load_text(text, file)
    if loaded.problems and not salvage:
        raise BehaviorFileError(in_reading_order(loaded.problems))
    return loaded


def _load_text(text: str, file: str) -> Loaded:
    source = SourceMap(file, text=text)
    loader = None
    try:
        loader = _Loader(text)
        nodes = []
        while loader.check_node():  # as yaml.compose_all, keeping the loader
            nodes.append(loader.get_node())
        # Whether a mapping may have a merge key, so the builder looks for them: `<<`,
        # or an explicit tag (`!!merge`, also spelled `!<tag:yaml.org,2002:%6derge>`).
        merges = "<<" in text or ("!" in text and ("merge" in text or "%" in text))
    except yaml.MarkedYAMLError as exc:
        raise BehaviorFileError([_yaml_error(source, exc)]) from None
    except yaml.reader.ReaderError as exc:  # a control character: located, not at 1:1
        char = chr(exc.character) if isinstance(exc.character, int) else str(exc.character)
        # libyaml counts bytes of UTF-8, PyYAML characters: the reader stops at the first
        # such character, so find it in the text instead.
        found = text.find(char) if char else -1
        line, col = _position(text, found if found >= 0 else exc.position)
        raise BehaviorFileError(
            [Diagnostic(file, line, col, "", f"invalid YAML: character {char!r} is not allowed")]
        ) from None
    except yaml.YAMLError as exc:
        message = f"invalid YAML: {_one_line(str(exc))}"
        raise BehaviorFileError([Diagnostic(file, 1, 1, "", message)]) from None
    except RecursionError:
        raise BehaviorFileError(
            [Diagnostic(file, 1, 1, "", "invalid YAML: nesting is too deep")]
        ) from None
    finally:
        if loader is not None:
            loader.dispose()
    nodes = [n for n in nodes if n is not None and not _empty_document(n)]
    if not nodes:
        raise BehaviorFileError([Diagnostic(file, 1, 1, "", "the file is empty")])
    # A second document is one mistake among others: the first is still checked in full.
    extra = [_second_document(source, nodes[0], nodes[1])] if len(nodes) > 1 else []
    # No anchor (`&name`), so no alias, and no merge key: each node is built once.
    plain = not merges and "&" not in text
    builder = _PlainBuilder(source, merges) if plain else _Builder(source, merges)
    try:
        data = builder.build(nodes[0], (), 0)
    except BehaviorFileError as exc:
        if isinstance(builder, _PlainBuilder):
            builder.check()  # the budget was passed before this error: that one first
        # The load stops here; the duplicate keys before this point are reported too.
        raise BehaviorFileError([*builder.problems, *exc.diagnostics, *extra]) from None
    except RecursionError:
        raise BehaviorFileError(
            [Diagnostic(file, 1, 1, "", "invalid YAML: nesting is too deep")]
        ) from None
    if isinstance(builder, _PlainBuilder):
        builder.check()
    return Loaded(data, source, [*builder.problems, *extra], list(builder.refused.items()))


def _yaml_error(source: SourceMap, exc: yaml.MarkedYAMLError) -> Diagnostic:
    """The diagnostic for text that is not YAML, in PyYAML's words, after the likely cause
    where they hide it: a tab in a line's indentation, a line indented wrong."""
    mark = exc.problem_mark or exc.context_mark
    line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
    problem = exc.problem or exc.context or "invalid YAML"
    context = f" ({exc.context})" if exc.context and exc.problem else ""
    raw = source._line(line)
    indent = len(raw) - len(raw.lstrip(" \t"))
    if "\t" in raw[:indent] and col <= indent + 1:
        # (libyaml: "found character that cannot start any token" or "found a tab
        # character that violates indentation", PyYAML "found character '\t' ...")
        col = raw.index("\t") + 1
        message = "a tab cannot indent YAML; use spaces"
    elif raw[col - 1 : col] == "\t":  # (PyYAML, not libyaml, refuses `key:<tab>value`)
        message = "a tab is not allowed here in YAML; use spaces"
    elif _in_plain_text(exc, raw, indent, col) and _misindented(source, exc, line, indent):
        # `description: The lab's machine` going on over lines with `... Note: it stops`
        why = "': ' inside unquoted text that goes on over lines starts a key; quote the text"
        message = f"invalid YAML: {why} ({problem})"
    elif _misindented(source, exc, line, indent):
        why, start = "", exc.context_mark
        if exc.context is None:  # a key on a line deeper than the one before it
            why = ": this line is indented deeper than the one before it"
        elif exc.problem_mark is not None and start is not None and start.column != col - 1:
            why = (
                ": the keys of one mapping line up, and this one's first key is at "
                f"{start.line + 1}:{start.column + 1}"
            )
        words = f"{problem} {exc.context}" if exc.context else problem
        message = f"invalid YAML, probably an indentation mistake{why} ({words})"
    else:
        message = f"invalid YAML: {problem}{context}"
    return Diagnostic(source.file, line, col, "", message)


def _misindented(source: SourceMap, exc: yaml.MarkedYAMLError, line: int, indent: int) -> bool:
    """Whether the error is likely a line indented too much or too little: one that ends a
    block mapping before its end (libyaml "did not find expected key", PyYAML "expected
    <block end>"), or a key ("mapping values are not allowed") on a line indented deeper
    than the line before it, which opens no block (it does not end with ':')."""
    problem = exc.problem or ""
    if exc.context == "while parsing a block mapping":
        return problem.startswith(("did not find expected key", "expected <block end>"))
    if not problem.startswith("mapping values are not allowed"):
        return False
    # The line before, past blank lines (a value continued over lines may hold some).
    before = next((text for n in range(line - 1, 0, -1) if (text := source._line(n)).strip()), None)
    if before is None or before.rstrip().endswith(":"):
        return False
    return indent > len(before) - len(before.lstrip(" "))


def _in_plain_text(exc: yaml.MarkedYAMLError, raw: str, indent: int, col: int) -> bool:
    """Whether a "mapping values" error's colon (at ``col`` of the line ``raw``) comes after
    words, not after a single key (`by the TA. Note: it`): a plain value written over lines
    that holds ': ', not a key indented too deep (`    angular: 1`)."""
    problem = exc.problem or ""
    return problem.startswith("mapping values are not allowed") and any(
        char.isspace() for char in raw[indent : col - 1].strip()
    )


def _empty_document(node: yaml.Node) -> bool:
    """Whether a document holds nothing: a ``---`` followed by comments or blank lines
    only, as YAML tools that read several documents skip it (an explicit ``~`` or
    ``null`` is a value, not nothing)."""
    return (
        type(node) is yaml.ScalarNode
        and node.value == ""
        and not node.style
        and node.tag == "tag:yaml.org,2002:null"
    )


_DOCUMENT_START = re.compile(r"---(?=[ \t]|$)")


def _second_document(source: SourceMap, first: yaml.Node, second: yaml.Node) -> Diagnostic:
    """The mistake of a second document, at its ``---`` line (its first value may be lines
    further on): the last marker line before its first value (empty documents between the
    two have markers of their own)."""
    line, col = _mark(second)
    for number in range(line, first.end_mark.line, -1):
        if _DOCUMENT_START.match(source._line(number)):
            line, col = number, 1
            break
    message = "a second YAML document starts here: a file holds one document"
    return Diagnostic(source.file, line, col, "", message)


_NOT_REGULAR = {
    stat.S_IFIFO: "a FIFO",
    stat.S_IFSOCK: "a socket",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
}


def file_problem(path: str | Path) -> str:
    """Why ``path`` cannot be read as a behavior, world, spec or trace file although it
    exists: it is a directory, or no regular file (reading a FIFO waits forever for a
    writer, /dev/zero never ends). '' for a regular file, and for a missing one (its
    reader says so in its own words). Symbolic links are followed."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return ""
    return _mode_problem(mode)


def _mode_problem(mode: int) -> str:
    if stat.S_ISREG(mode):
        return ""
    if stat.S_ISDIR(mode):
        return "is a directory, not a file"
    kind = _NOT_REGULAR.get(stat.S_IFMT(mode))
    return "is not a regular file" + (f" ({kind})" if kind else "")


def load_file(path: str | Path, name: str | None = None, *, salvage: bool = False) -> Loaded:
    """Read and parse a file; unreadable, oversized or non-UTF-8 files get located errors.
    ``name`` is what diagnostics call it (default: the path; ``<stdin>`` for a pipe);
    ``salvage`` as for load_text."""
    name = str(path) if name is None else name
    problem = file_problem(path)
    if problem:
        raise BehaviorFileError([Diagnostic(name, 0, 0, "", problem)])
    reads.note(path)  # an output of this command that is this file is refused, unwritten
    try:
        # Not blocking: a FIFO put in the file's place since file_problem looked would
        # wait forever for a writer; fstat then says what was opened.
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with open(fd, "rb") as stream:
            problem = _mode_problem(os.fstat(fd).st_mode)
            # Read at most one byte past the limit: a file growing as it is read.
            raw = b"" if problem else stream.read(MAX_BYTES + 1)
    except IsADirectoryError:
        raise BehaviorFileError(
            [Diagnostic(name, 0, 0, "", "is a directory, not a file")]
        ) from None
    except OSError as exc:
        raise BehaviorFileError(
            [Diagnostic(name, 0, 0, "", f"cannot read file: {exc.strerror or exc}")]
        ) from None
    if problem:
        raise BehaviorFileError([Diagnostic(name, 0, 0, "", problem)])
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
    return load_text(text, name, salvage=salvage)
