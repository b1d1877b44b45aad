"""The interface every behavior-tree node kind implements, and what the stages hand it.

A kind is one class in one module of this package; ``engine.nodes`` collects them into
the catalogue. Each kind owns everything about itself: its pydantic model, how its
parameters are checked, the code it generates (halting included), its outcome rule for
the static analysis, whether a child's failure passes through it, and its title in
``graph``. The stages (validate, compile, analysis, graph, docs, schema) only ever ask
the catalogue, so adding a kind is adding a module.

This module imports nothing from the stages (they import it): what a kind needs from
them arrives as arguments (``TreeBuilder``, ``TreeCompiler``, ``OutcomeContext``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

from pydantic import Field

from ..model.common import Name, Spec

if TYPE_CHECKING:
    from .. import ir
    from ..compile.base import Writer
    from ..loader import PathKey

# Tick statuses in generated code (the local ``st``), and their names in the analysis.
RUNNING_CODE, SUCCESS_CODE, FAILURE_CODE = 0, 1, 2
SUCCESS, FAILURE, RUNNING = "SUCCESS", "FAILURE", "RUNNING"
ORDER = (SUCCESS, FAILURE, RUNNING)
Outcomes = frozenset[str]

CATEGORIES = ("leaf", "composite", "decorator")


def instance_ports(node: ir.Node) -> dict[str, str]:
    """The ``with:`` overrides and ``remap:`` bindings of the instance a leaf is (a machine
    leaf, an included file's leaf), as written (``NAME = VALUE; ...``), as BehaviorTree.CPP
    ports: the file alone would run with its own constants and private variables."""
    ports = {}
    for key in ("with", "remap"):
        pairs = node.params.get(key)
        if pairs:
            ports[key] = "; ".join(f"{name} = {value}" for name, value in pairs.items())
    return ports


class NodeSpec(Spec):
    """What every inline tree node may say about itself (leaves add their own fields)."""

    name: Name | None = Field(None, description="Optional name, shown in tree paths.")


class CompositeSpec(NodeSpec):
    children: list[Node] = Field(  # noqa: F821 - resolved when the catalogue is built
        min_length=1, description="Ticked in order: leaf names or inline nodes."
    )


class DecoratorSpec(NodeSpec):
    child: Node = Field(description="The decorated node.")  # noqa: F821


class TreeBuilder(Protocol):
    """What validation offers a kind while it checks a node's parameters."""

    dt: float

    def error(self, path: PathKey, message: str) -> None: ...
    def ranged(self, value: Any, path: PathKey, field: str, fallback: float) -> float: ...
    def whole(self, value: Any, path: PathKey) -> int | None: ...
    def whole_problem(self, value: int, field: str) -> str | None: ...
    def uses_time(self) -> None: ...


class TreeCompiler(Protocol):
    """What code generation offers a kind."""

    dt: float

    def node(self, out: Writer, node: ir.Node) -> None: ...
    def halt(self, out: Writer, node: ir.Node) -> None: ...
    def state(self, node: ir.Node, role: str, initial: str) -> str: ...
    def scratch(self, node: ir.Node, role: str) -> str: ...
    def event(self, out: Writer, node: ir.Node, what: str) -> None: ...
    def hook(self, out: Writer, hook: ir.Hook | None) -> None: ...
    def where(self, out: Writer, node: ir.Node, what: str = "") -> None: ...
    def extra_names(self, node: ir.Node, names: list[str], is_leaf: list[bool]) -> int: ...
    def extra_labels(self, labels: list[str], owners: list[str]) -> int: ...


class OutcomeContext(Protocol):
    """What the analysis offers a kind's outcome rule: conditions as interval DNFs."""

    dt: float

    def dnf(self, expr: Any) -> Any: ...


class Explainer(Protocol):
    """The analysis' explanations, for a kind that refines why it cannot do something."""

    def no(self, node: ir.Node, outcome: str) -> str: ...
    def text(self, node: ir.Node) -> str: ...
    def can(self, node: ir.Node, outcome: str) -> bool: ...


def whole_ticks(seconds: float, dt: float) -> int:
    """A duration in whole ticks, at least one: a float sum of dt would make 0.1 s at
    dt = 1/60 last 7 ticks instead of 6."""
    return max(1, math.ceil(seconds / dt - 1e-9))


def first_paragraph(text: str | None) -> str:
    return " ".join((text or "").strip().split("\n\n")[0].split())


class NodeKind:
    """One kind of tree node. Subclasses set the class attributes and override the hooks;
    the defaults are those of a plain decorator that passes everything through.

    The class docstring's first paragraph is the kind's row in docs/nodes.md: it must pin
    the semantics (memory, what a re-tick does, halting) as py_trees' Selector does."""

    type: ClassVar[str]
    aliases: ClassVar[tuple[str, ...]] = ()
    category: ClassVar[str]  # one of CATEGORIES
    order: ClassVar[int]  # place in the catalogue's table and type lists
    model: ClassVar[type[Spec]]  # the inline node's pydantic model
    params: ClassVar[str] = ""  # the docs table's parameter column, e.g. "`seconds`"
    py_trees: ClassVar[str]
    btcpp: ClassVar[str]
    symbol: ClassVar[str] = ""  # graph: BehaviorTree.CPP / Groot style glyph
    # graph --format btcpp: the BehaviorTree.CPP v4 element (a leaf: its TreeNodesModel
    # kind; the leaf itself is written as an element named by its ID).
    btcpp_element: ClassVar[str]
    # "Decorator" or "Control" for a kind BehaviorTree.CPP does not build in: the export
    # declares it in its TreeNodesModel, with these port docs, for the user to register.
    btcpp_custom: ClassVar[str] = ""
    btcpp_port_docs: ClassVar[dict[str, str]] = {}

    @property
    def types(self) -> tuple[str, ...]:
        return (self.type, *self.aliases)

    @classmethod
    def semantics(cls) -> str:
        return first_paragraph(cls.__doc__)

    # -- validate --------------------------------------------------------------------------
    def build(self, b: TreeBuilder, spec: Any, node: ir.Node, path: PathKey) -> None:
        """Check the spec's parameters and store them in ``node.params``."""

    def check(self, b: TreeBuilder, node: ir.Node, path: PathKey) -> None:
        """Checks that need the built children (e.g. parallel's one-driver rule)."""

    # -- compile ---------------------------------------------------------------------------
    def emit(self, c: TreeCompiler, out: Writer, node: ir.Node) -> None:
        raise NotImplementedError

    def halt(self, c: TreeCompiler, out: Writer, node: ir.Node) -> None:
        """Reset this node's own state (its children are halted by the caller)."""

    def reads_time(self, node: ir.Node) -> bool:
        """Whether the generated code reads the simulated time ``time_``."""
        return False

    # -- analysis --------------------------------------------------------------------------
    def outcomes(self, node: ir.Node, kids: list[Outcomes], ctx: OutcomeContext) -> set[str]:
        raise NotImplementedError

    def ticked_children(self, node: ir.Node, kids: list[Outcomes]) -> list[ir.Node]:
        """The children it can ever tick, given what each can return."""
        return list(node.children)

    def blocking(self, node: ir.Node, kids: list[Outcomes]) -> tuple[ir.Node, str] | None:
        """The child that keeps the later ones from ever being ticked, and the outcome it
        would need (for the unreachable-child warning)."""
        return None

    def passes_failure(self, node: ir.Node, child: ir.Node) -> bool:
        """Does a FAILURE of ``child`` make this node fail too?"""
        raise NotImplementedError

    def why_not(self, node: ir.Node, outcome: str, why: Explainer) -> str | None:
        """Why the node can never return ``outcome``; None: the generic explanation."""
        return None

    def why_never_finishes(self, node: ir.Node, why: Explainer) -> str:
        return why.no(node, SUCCESS) if node.children or node.is_leaf else "it has no children"

    def findings(self, node: ir.Node, why: Explainer, warn) -> None:
        """Kind-specific warnings for a node that can be ticked: ``warn(check, path, msg)``."""

    # -- graph -----------------------------------------------------------------------------
    def title(self, node: ir.Node) -> str:
        """The headline in ``graph``: a decorator by its type and parameter; its generated
        name (e.g. timeout3) says nothing its type does not."""
        name = "" if node.name == f"{node.type}{node.index}" else f" {node.name}"
        detail = self.detail(node)
        return f"{node.type}{' ' + detail if detail else ''}{name}"

    def detail(self, node: ir.Node) -> str:
        """The parameter shown in the title, e.g. "2 s"."""
        return ""

    def btcpp_ports(self, node: ir.Node) -> dict[str, str]:
        """The node's own ports in BehaviorTree.CPP XML, as attribute texts."""
        return {}


class TimedDecorator(NodeKind):
    """What the decorators with a `seconds` parameter share (timeout, delay, cooldown): the
    range check, the duration in whole ticks, failure passing through, the title's "2 s"
    and the BehaviorTree.CPP port in milliseconds."""

    category = "decorator"
    params = "`seconds`"
    btcpp_msec_port: ClassVar[str] = "msec"

    def build(self, b: TreeBuilder, spec: Any, node: ir.Node, path: PathKey) -> None:
        node.params["seconds"] = b.ranged(spec.seconds, (*path, "seconds"), "timeout.seconds", 1.0)
        node.params["ticks"] = whole_ticks(node.params["seconds"], b.dt)

    def passes_failure(self, node: ir.Node, child: ir.Node) -> bool:
        return True

    def detail(self, node: ir.Node) -> str:
        return f"{node.params['seconds']:g} s"

    def btcpp_ports(self, node: ir.Node) -> dict[str, str]:
        return {self.btcpp_msec_port: str(round(node.seconds * 1000))}
