"""Composition: subtrees, included files and machines inside trees, resolved at validation.

Everything here happens before code generation, so a composed behavior compiles to one
flat tick like any other (issue 10). Three pieces:

* ``ComposedSource``: one source map over several files. A path inside an included file
  is written ``(INCLUDE_MARK, k, *path_in_that_file)``; locating it, or making a
  diagnostic at it, asks that file's own map and adds "included from FILE:LINE:COL".
  So every stage that locates something (validation, the analysis, the generated
  code's origin comments, run-time errors) finds the right file without knowing about
  composition.
* ``Includes``: the state of one validation across files: the include stack (cycles),
  the tree the files may come from, a counter that makes each instance's locals its
  own, and which diagnostics were reported already (a file included twice is reported
  once).
* ``resolve``: an include's path, checked (relative, inside the tree, a YAML file).
* ``rename_expr`` / ``graft``: an instance's locals renamed apart (or bound to the
  includer's variables by ``remap:``) in its checked IR.
"""

from __future__ import annotations

import ast
import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import ir, reads
from .errors import Diagnostic
from .expressions import Expr
from .loader import PathKey, SourceMap, file_problem, format_path

# A path element no user key can be (keys are names, or at least not this text).
INCLUDE_MARK = "(include)"
YAML_SUFFIXES = (".yaml", ".yml")
MAX_INCLUDE_DEPTH = 16
# Parts being checked inside one another: files, and the parts of a file that are checked
# as behaviors of their own (a state's tree, an inline machine). Files alone are the
# include depth; this bounds the recursion, which a file's inline parts (up to some 30,
# within the YAML nesting limit) times 16 files would take past Python's stack. Twice
# the include depth: a chain of 16 FSM files, each running the next from a state's tree,
# is 31.
MAX_PART_DEPTH = 2 * MAX_INCLUDE_DEPTH
# The size of a behavior once expanded. Each use of an included file or of a part (a
# machine leaf's file, a state's tree, an inline machine) is checked anew, its constants
# may differ, so uses that multiply (16 files each including the next twice: 65,535
# instances) would take hours and gigabytes. Both are counted as the expansion proceeds,
# so the first use past a limit is one error and the rest is never built. Instances cost
# milliseconds each; nodes (tree nodes, subtree uses' included, and states) far less:
# 20,000 is four times a 5,000-state machine, as the code limit is four times its code.
MAX_INSTANCES = 1_000
MAX_NODES = 20_000


@dataclass
class ComposedSource(SourceMap):
    """A file's source map, plus the maps of the files it includes (see the module doc)."""

    parts: list[tuple[SourceMap, str]] = field(default_factory=list)

    def add(self, source: SourceMap, where: str) -> int:
        """Register an included file's map, included at ``where`` (FILE:LINE:COL)."""
        self.parts.append((source, where))
        return len(self.parts) - 1

    def split(self, path: PathKey) -> tuple[SourceMap, PathKey, tuple[str, ...]]:
        """(the map that owns ``path``, the path in that file, the include chain)."""
        chain: tuple[str, ...] = ()
        source: SourceMap = self
        path = tuple(path)
        while (
            isinstance(source, ComposedSource)
            and len(path) >= 2
            and path[0] == INCLUDE_MARK
            and isinstance(path[1], int)
            and path[1] < len(source.parts)
        ):
            source, where = source.parts[path[1]]
            chain = (where, *chain)
            path = path[2:]
        return source, path, chain

    def locate(self, path: PathKey, *, key: bool = False) -> tuple[int, int]:
        source, inner, _ = self.split(path)
        if source is self:
            return SourceMap.locate(self, inner, key=key)
        return source.locate(inner, key=key)

    def diagnostic(
        self, path: PathKey, message: str, *, key: bool = False, **extra: Any
    ) -> Diagnostic:
        source, inner, chain = self.split(path)
        if source is self:
            return SourceMap.diagnostic(self, inner, message, key=key, **extra)
        found = source.diagnostic(inner, message, key=key, **extra)
        for where in chain:
            found = found.included_from(where)
        return found

    def origin(self, path: PathKey) -> Origin:
        """Where ``path`` is, in the file that holds it: for the generated code's comments."""
        source, inner, chain = self.split(path)
        line, col = source.locate(inner)
        return Origin(source.file, line, col, format_path(inner), chain)


@dataclass(frozen=True)
class Origin:
    """Where a path of a composed behavior is written: the file holding it, the place and
    path there, and the include chain (innermost first), as a diagnostic has them."""

    file: str
    line: int
    col: int
    text: str  # the path in that file, as diagnostics print it
    chain: tuple[str, ...] = ()

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


def origin(source: SourceMap, path: PathKey) -> Origin:
    """Where ``path`` of a behavior whose map is ``source`` is written (any map: a plain
    one holds every path itself)."""
    found = getattr(source, "origin", None)
    if found is not None:
        return found(tuple(path))
    line, col = source.locate(tuple(path))
    return Origin(source.file, line, col, format_path(tuple(path)))


def leaf_chain(host: SourceMap, site: PathKey, inline: bool) -> tuple[str, ...]:
    """The include chain of a machine leaf's own code, as the tree it is in sees it
    (``site``: the leaf's ``fsm`` key): where that is, for a machine read from a file,
    then where the tree's file is included from."""
    at = origin(host, site)
    return at.chain if inline else (at.where, *at.chain)


def marked(index: int, path: PathKey) -> PathKey:
    """``path`` of the included file registered as ``index``, as the includer's path."""
    return (INCLUDE_MARK, index, *path)


def where_text(source: SourceMap, path: PathKey) -> str:
    line, col = source.locate(path)
    return f"{source.file}:{line}:{col}"


@dataclass
class Includes:
    """What one validation shares across the files it reads (see the module doc)."""

    root: Path  # included files must lie under this folder (the top file's)
    stack: list[tuple[str, str]] = field(default_factory=list)  # (real path, shown name)
    parts: int = 1  # the parts being checked, the top file's one (see MAX_PART_DEPTH)
    instances: int = 0
    reported: set[tuple] = field(default_factory=set)
    # The size so far (see MAX_INSTANCES): parts checked, nodes and states built, and
    # whether a limit was crossed (said once, at that use; the other uses stop silently).
    checked: int = 0
    nodes: int = 0
    too_big: bool = False

    def next_prefix(self) -> str:
        self.instances += 1
        return f"i{self.instances}_"

    def size_message(self, use: str) -> str:
        """Why this use (``use``: "include", "subtree use") makes the behavior too big
        once expanded, or ''; counted in ``checked`` and ``nodes`` beforehand."""
        for count, limit, what in (
            (self.checked, MAX_INSTANCES, "instances of included files and parts"),
            (self.nodes, MAX_NODES, "tree nodes and states"),
        ):
            if count > limit:
                return (
                    f"the behavior is too big once expanded: at this {use} it has {count:,} "
                    f"{what}, more than the limit of {limit:,} (each use counts, with the "
                    "uses inside it): use parts fewer times"
                )
        return ""

    def first_time(self, d: Diagnostic) -> bool:
        """A diagnostic of an included file, reported once however often it is included."""
        if d.finding in self.reported:
            return False
        self.reported.add(d.finding)
        return True


def start(file: str) -> Includes:
    """The composition state of a validation whose top file is ``file``."""
    if file.startswith("<"):  # text, not a file: includes are relative to the cwd
        return Includes(Path(os.path.realpath(Path.cwd())))
    includes = Includes(Path(os.path.realpath(Path(file).parent)))
    includes.stack.append((os.path.realpath(file), file))
    return includes


def resolve(includes: Includes, includer: str, text: Any) -> tuple[Path | None, str]:
    """The file an ``include:`` names, relative to the including file, or (None, why)."""
    if not isinstance(text, str) or not text.strip():
        return None, "expected a file path (relative to this file)"
    if "\x00" in text:
        return None, "a file path cannot contain NUL characters"
    if os.path.isabs(text) or text.startswith("~"):
        kind = "a home-relative (~)" if text.startswith("~") else "an absolute"
        return None, f"{text!r} is {kind} path: include files relative to this one"
    if not text.endswith(YAML_SUFFIXES):
        return None, f"{text!r} is not a YAML file (.yaml or .yml)"
    base = Path(includer).parent if not includer.startswith("<") else Path.cwd()
    # The path as written is read too (its real path is part of its stamp): a cache of
    # what was made from this file sees a link in the way pointed elsewhere.
    reads.note(base / text)
    target = Path(os.path.realpath(base / text))
    if not target.is_relative_to(includes.root):
        return None, (
            f"{text!r} lies outside the top behavior file's folder: "
            "included files must be in it or below it"
        )
    problem = file_problem(target)
    if problem:
        return None, f"{text!r} {problem}"
    if not target.exists():
        return None, f"no such file {text!r} (relative to {base.as_posix() or '.'})"
    return target, ""


def shown_name(includer: str, text: str) -> str:
    """How diagnostics name an included file: next to its includer, as a path."""
    base = Path(includer).parent if not includer.startswith("<") else Path()
    return os.path.normpath(base / text)


def cycle_message(includes: Includes, target: Path, text: str) -> str | None:
    real = str(target)
    names = [shown for path, shown in includes.stack]
    for i, (path, _) in enumerate(includes.stack):
        if path == real:
            return "include cycle: " + " -> ".join([*names[i:], names[i]])
    if len(includes.stack) >= MAX_INCLUDE_DEPTH:
        return f"includes nest deeper than {MAX_INCLUDE_DEPTH} files"
    return parts_message(includes)


def parts_message(includes: Includes) -> str | None:
    """Why one more part (a file, a state's tree, an inline machine) is refused, if it is."""
    if includes.parts >= MAX_PART_DEPTH:
        return (
            f"included files, states' trees and inline machines nest deeper than "
            f"{MAX_PART_DEPTH} parts"
        )
    return None


# -- instances: locals renamed apart ------------------------------------------------------------


class _Renamer(ast.NodeTransformer):
    def __init__(self, mapping: dict[str, str]) -> None:
        self.mapping = mapping

    def visit_Name(self, node: ast.Name) -> ast.Name:
        new = self.mapping.get(node.id)
        return ast.copy_location(ast.Name(new, node.ctx), node) if new else node


def rename_expr(expr: Expr | None, mapping: dict[str, str]) -> Expr | None:
    """``expr`` over renamed locals (its user-level text and names are unchanged)."""
    if expr is None or not mapping:
        return expr
    tree = ast.parse(expr.source, mode="eval")
    source = ast.unparse(_Renamer(mapping).visit(tree))
    return expr if source == expr.source else dataclasses.replace(expr, source=source)


def mark_path(path: PathKey, index: int | None) -> PathKey:
    return marked(index, path) if index is not None and path else path


@dataclass
class Instance:
    """How a checked subtree becomes one instance: its locals renamed by ``mapping``, and
    (read from another file) its YAML paths marked as that file's ``source_index``."""

    mapping: dict[str, str]
    source_index: int | None = None

    def expr(self, expr: Expr | None) -> Expr | None:
        return rename_expr(expr, self.mapping)

    def path(self, path: PathKey) -> PathKey:
        return mark_path(path, self.source_index)

    def assigns(self, assigns: list[ir.Assign]) -> list[ir.Assign]:
        return [
            ir.Assign(
                a.name, self.mapping.get(a.local, a.local), self.expr(a.expr), self.path(a.path)
            )
            for a in assigns
        ]

    def drive(self, drive: ir.Drive | None) -> ir.Drive | None:
        if drive is None:
            return None
        linear, angular = self.expr(drive.linear), self.expr(drive.angular)
        return ir.Drive(linear, angular, self.path(drive.path), drive.written)

    def hook(self, hook: ir.Hook) -> ir.Hook:
        return ir.Hook(self.assigns(hook.assigns), self.drive(hook.drive))

    def graft(self, root: ir.Node, path: str, name: str | None) -> None:
        """Place the subtree at tree path ``path`` (its nodes' paths below it), its root
        renamed ``name`` (None: keep it)."""
        old = root.path
        for node in root.walk():
            node.path = path + node.path[len(old) :]
            node.yaml_path = self.path(node.yaml_path)
            node.definition_path = self.path(node.definition_path)
            node.on_enter = self.hook(node.on_enter)
            node.on_exit = self.hook(node.on_exit)
            node.on_halt = self.hook(node.on_halt)
            node.each_tick = self.assigns(node.each_tick)
            node.drive = self.drive(node.drive)
            node.failure = self.expr(node.failure)
            node.success = self.expr(node.success)
            node.when = self.expr(node.when)
            node.timer = self.mapping.get(node.timer, node.timer)
            if "bindings" in node.params:  # includes inside it: where they are, for us
                node.params["bindings"] = [
                    dataclasses.replace(b, path=self.path(b.path)) for b in node.params["bindings"]
                ]
            inner = node.params.get("rename")
            if inner is not None:  # a machine leaf: its own map, through ours
                node.params["rename"] = {k: self.mapping.get(v, v) for k, v in inner.items()}
        if name is not None:
            root.name = name


@dataclass
class ShiftedSource(SourceMap):
    """The source map of a part of a file checked as a behavior of its own (an inline
    machine): its paths are relative to ``prefix`` in ``base``."""

    base: SourceMap | None = None
    prefix: PathKey = ()

    def full(self, path: PathKey) -> PathKey:
        """The path in the base map (a file this part includes is the base's part)."""
        if path and path[0] == INCLUDE_MARK:
            return tuple(path)
        return (*self.prefix, *path)

    def add(self, source: SourceMap, where: str) -> int:
        assert isinstance(self.base, ComposedSource | ShiftedSource)
        return self.base.add(source, where)

    def locate(self, path: PathKey, *, key: bool = False) -> tuple[int, int]:
        assert self.base is not None
        return self.base.locate(self.full(path), key=key)

    def diagnostic(
        self, path: PathKey, message: str, *, key: bool = False, **extra: Any
    ) -> Diagnostic:
        assert self.base is not None
        return self.base.diagnostic(self.full(path), message, key=key, **extra)

    def origin(self, path: PathKey) -> Origin:
        assert self.base is not None
        return origin(self.base, self.full(path))


def stem_name(text: str) -> str:
    """An instance name from a file name: escape-move.yaml -> escape_move."""
    stem = Path(str(text)).name
    for suffix in YAML_SUFFIXES:
        stem = stem.removesuffix(suffix)
    name = "".join(c if c.isalnum() and c.isascii() else "_" for c in stem) or "included"
    return f"_{name}" if name[0].isdigit() else name
