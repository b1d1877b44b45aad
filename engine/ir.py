"""The checked behavior: what validation hands to the compiler and the static analysis.

Plain dataclasses with every name resolved, every constant folded and every expression
compiled to Python source over the generated code's locals. Nothing here is pydantic.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .expressions import Expr
from .loader import PathKey, SourceMap


@dataclass
class Assign:
    name: str
    local: str  # the generated code's variable
    expr: Expr
    path: PathKey


@dataclass
class Drive:
    linear: Expr
    angular: Expr
    path: PathKey
    # The keys the file wrote (an unwritten one is 0): the BehaviorTree.CPP export writes
    # only those as ports, the expressions as written.
    written: tuple[str, ...] = ("linear", "angular")


@dataclass
class Hook:
    """What runs at one moment of a state's or leaf's life (on_enter): the assignments in
    order, then the drive, if any."""

    assigns: list[Assign] = field(default_factory=list)
    drive: Drive | None = None

    def __bool__(self) -> bool:
        return bool(self.assigns) or self.drive is not None

    def exprs(self):
        yield from (a.expr for a in self.assigns)
        if self.drive is not None:
            yield from (self.drive.linear, self.drive.angular)

    @property
    def text(self) -> str:
        """The hook on one line, as written: its assignments in order, then its drive."""
        parts = [assigns_text(self.assigns)] if self.assigns else []
        if self.drive is not None:
            parts.append(f"drive ({self.drive.linear.text}, {self.drive.angular.text})")
        return "; ".join(parts)


def assigns_text(assigns: list[Assign]) -> str:
    """Assignments on one line, as written, in order: ``a = a + 1; b = t``."""
    return "; ".join(f"{a.name} = {a.expr.text}" for a in assigns)


@dataclass
class Transition:
    index: int  # global index over the machine, used as the event code
    owner: int  # source state index
    condition: Expr
    target: int
    target_name: str
    path: PathKey
    do: list[Assign] = field(default_factory=list)  # run when it fires

    @property
    def label(self) -> str:
        return f"{self.condition.text} → {self.target_name}"


@dataclass
class State:
    index: int
    name: str
    on_enter: Hook
    drive: Drive | None
    transitions: list[Transition]
    final: bool  # final: true (no way out), or a final state (outcome set)
    path: PathKey
    on_exit: Hook = field(default_factory=Hook)
    # Hierarchy (engine.hierarchy): states are listed parents first (pre-order).
    parent: int | None = None  # the enclosing compound state; None at the top
    children: list[int] = field(default_factory=list)  # a compound state's, in order
    initial: int | None = None  # a compound state's initial child
    history: bool = False  # re-entered: enter the child active when it was left
    outcome: str | None = None  # a final state's: "success" or "failure"
    depth: int = 0  # 0 at the top; each level has its own timer
    qualified: str = ""  # the path shown in traces and summaries: Clean/Spiral
    # A state that runs a tree (its `tree:`): the checked tree, as a behavior of its own
    # whose locals are this machine's (engine.compose), and the local of tree_status.
    tree: Behavior | None = None
    tree_status: str = ""

    @property
    def compound(self) -> bool:
        return bool(self.children)

    @property
    def display(self) -> str:
        return self.qualified or self.name


@dataclass
class Fsm:
    states: list[State]
    initial: int

    @property
    def nested(self) -> bool:
        """Whether any state is compound (a flat machine compiles as it always has)."""
        return any(s.children for s in self.states)

    def chain(self, index: int) -> list[State]:
        """The state and its ancestors, outermost first."""
        out = []
        at: int | None = index
        while at is not None:
            out.append(self.states[at])
            at = self.states[at].parent
        return out[::-1]

    def top(self) -> list[State]:
        return [s for s in self.states if s.parent is None]


@dataclass
class Binding:
    """An instance the BehaviorTree.CPP export writes as a SubTree: a use of a
    ``subtrees:`` entry (no bindings), or an include's ``with:`` and ``remap:`` as written,
    when the included tree is not one plain leaf (whose own ports carry them); these are
    the SubTree's ports, and the export locates what it cannot write."""

    with_: dict[str, Any]  # {CONSTANT: value or expression, as written}
    remap: dict[str, str]  # {their_variable: my_variable}
    path: PathKey  # the include or subtree node, in the includer's terms
    file_name: str  # the included behavior's name, or the subtree's: its SubTree's ID
    own_name: str  # the tree's root, as its own file or subtrees: entry names it
    subtree: bool = False  # a subtrees: entry's use: file_name is the user's own name


@dataclass
class Node:
    """A behavior-tree node. Leaves (action, condition) and inner nodes share one shape;
    what each kind means is in its unit of ``engine.nodes``."""

    index: int
    type: str  # a catalogue type as written: action, condition, sequence, fallback, ...
    name: str
    path: str  # tree path, e.g. "root/node1/MoveForward"
    yaml_path: PathKey  # where the node sits in the file
    children: list[Node] = field(default_factory=list)
    # leaves
    on_enter: Hook = field(default_factory=Hook)
    each_tick: list[Assign] = field(default_factory=list)
    drive: Drive | None = None
    failure: Expr | None = None
    success: Expr | None = None
    on_exit: Hook = field(default_factory=Hook)
    on_halt: Hook = field(default_factory=Hook)
    when: Expr | None = None  # condition leaves
    timer: str = ""  # the local holding an action leaf's `t`
    definition: str | None = None  # the `leaves:` entry it instantiates, if any
    definition_path: PathKey = ()
    # inner nodes: their checked parameters, by name (repeat's n, timeout's seconds, ...)
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def kind(self):
        """The node's unit in the catalogue (``engine.nodes``)."""
        from .nodes import kind_of

        return kind_of(self.type)

    @property
    def is_leaf(self) -> bool:
        return self.kind.category == "leaf"

    @property
    def base_type(self) -> str:
        """The catalogue's own name for the type, aliases folded (fallback -> selector)."""
        return self.kind.type

    @property
    def n(self) -> int:  # repeat / retry count, -1 forever
        return self.params.get("n", 0)

    @property
    def seconds(self) -> float:  # timeout, delay, cooldown
        return self.params.get("seconds", 0.0)

    def hooks(self) -> list[Hook]:
        return [self.on_enter, self.on_exit, self.on_halt]

    def walk(self):
        yield self
        for child in self.children:
            yield from child.walk()


@dataclass
class RobotParams:
    radius: float
    max_linear_speed: float
    max_angular_speed: float
    sensors: tuple[str, ...]  # optional sensors the robot has (bumper, wall_distance, ...)
    start: tuple[float, float, float] | str  # pose, or a world start-pose name


@dataclass
class Behavior:
    kind: str  # "fsm" or "bt"
    name: str
    file: str
    source: SourceMap
    constants: dict[str, float]
    constant_paths: dict[str, PathKey]
    variables: list[Assign]  # behavior-wide variables and their initial values
    locals: list[str]  # every local variable the generated code must initialise
    local_kinds: dict[str, str]  # their types: "number" or "bool"
    robot: RobotParams
    dt: float
    duration: float
    seed: int
    world: Any  # world name, file path or inline mapping: the simulator resolves it
    ignore: dict[str, str]
    sensors_read: frozenset[str]  # sensors any expression reads
    reads_time: bool  # any expression reads `time`
    fsm: Fsm | None = None
    tree: Node | None = None
    leaf_definitions: dict[str, PathKey] = field(default_factory=dict)
    subtree_definitions: dict[str, PathKey] = field(default_factory=dict)  # `subtrees:`
    subtrees_used: frozenset[str] = frozenset()  # those the tree builds an instance of
    # Constants named anywhere but in other constants (folded numbers included), and
    # which constants each constant's own expression names: for unused-constant.
    constants_used: frozenset[str] = frozenset()
    constant_deps: dict[str, frozenset[str]] = field(default_factory=dict)

    def leaves(self) -> list[Node]:
        return [n for n in self.tree.walk() if n.is_leaf] if self.tree else []

    def nodes(self) -> list[Node]:
        return list(self.tree.walk()) if self.tree else []


def behavior_exprs(behavior: Behavior, *, machines: bool = True):
    """Every compiled expression of a behavior (for function and draw discovery). A
    machine leaf's are over the machine's own locals; ``machines=False`` leaves them out
    (see ``machine_leaves``)."""
    yield from _own_exprs(behavior)
    if machines:
        for node in machine_leaves(behavior):
            yield from behavior_exprs(node.params["machine"])


def machine_leaves(behavior: Behavior):
    """The machine leaves (``{fsm: ...}``, checked) of the behavior's tree and of its
    states' trees, not those inside the machines: a machine's expressions name its own
    locals, which the leaf's ``params["rename"]`` maps to the behavior's."""
    for node in behavior.nodes():
        if node.params.get("machine") is not None:
            yield node
    if behavior.fsm:
        for s in behavior.fsm.states:
            if s.tree is not None:
                yield from machine_leaves(s.tree)


def _own_exprs(behavior: Behavior):
    """The behavior's expressions bar its machine leaves' (its states' trees included:
    they are over this behavior's locals)."""
    yield from (a.expr for a in behavior.variables)
    if behavior.fsm:
        for s in behavior.fsm.states:
            yield from s.on_enter.exprs()
            yield from s.on_exit.exprs()
            yield from (a.expr for t in s.transitions for a in t.do)
            if s.drive:
                yield from (s.drive.linear, s.drive.angular)
            yield from (t.condition for t in s.transitions)
            if s.tree is not None:
                yield from _own_exprs(s.tree)
    for n in behavior.nodes():
        for hook in n.hooks():
            yield from hook.exprs()
        yield from (a.expr for a in n.each_tick)
        if n.drive:
            yield from (n.drive.linear, n.drive.angular)
        yield from (e for e in (n.failure, n.success, n.when) if e is not None)
