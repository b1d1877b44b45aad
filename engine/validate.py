"""Validate stage: loaded data -> checked Behavior, or every error at once, each located.

Pydantic checks the shape. When the shape is wrong somewhere, the pieces that are right
are still salvaged so that the cross-checks (names, targets, expressions) report on
them too: a user fixes a file in one round, not one error per round.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import re
from collections.abc import Collection, Sequence
from types import UnionType
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel, Discriminator, Tag, TypeAdapter, ValidationError

from . import compose, hierarchy, ir, limits
from . import nodes as catalogue
from .errors import BehaviorFileError, Diagnostic, UsageError, in_reading_order
from .expressions import (
    DECIMAL_COMMA,
    ExpressionError,
    InvalidConstantError,
    Scope,
    closest,
    compile_expr,
    constant_hint,
    constant_number,
    decimal_comma_message,
    evaluate_constants,
    name_spot,
    parse,
    suggest,
)
from .inputs import Bad, InputError
from .key_names import form_hint, form_meant, key_hint, key_meant, type_hint, value_hint
from .library import (
    BOOL,
    KIND_TEXT,
    NUMBER,
    ODOMETRY,
    OPTIONAL_SENSORS,
    RESERVED,
    SENSORS,
    SIM_TIME,
    SIM_TIME_LOCAL,
)
from .loader import (
    Loaded,
    PathKey,
    SourceMap,
    Spot,
    describe,
    load_file,
    load_text,
    paused_gc,
)
from .model import MODELS
from .model.common import HOOK_DRIVE, Sim
from .model.compose import Included, IncludeRef, StateTree, SubtreeRef
from .model.fsm import State

MAX_TREE_DEPTH = 24
DEFAULT_ROBOT = ir.RobotParams(0.17, 1.0, 2.0, ("bumper",), (3.2, 2.4, 0.0))


def _spec_models() -> list[type[BaseModel]]:
    from . import model
    from .model import common

    found = [*vars(model).values(), *vars(common).values(), *catalogue.models()]
    return [m for m in found if isinstance(m, type) and issubclass(m, BaseModel)]


def model_keys(model: type[BaseModel]) -> list[str]:
    """The keys a file writes for ``model``'s fields: their aliases (`with`, not the
    field `with_`), bar the internal ones no file writes."""
    internal = getattr(model, "INTERNAL_KEYS", ())
    return [f.alias or n for n, f in model.model_fields.items() if n not in internal]


_KNOWN_KEYS = sorted({key for model in _spec_models() for key in model_keys(model)})


def parse_overrides(pairs: list[str] | tuple[str, ...]) -> dict[str, str]:
    """`NAME=VALUE` strings (as given to --set) to a mapping; malformed ones are usage errors."""
    out: dict[str, str] = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise UsageError(f"--set expects NAME=VALUE, got {pair!r}")
        out[name.strip()] = value.strip()
    return out


def override_text(value: object) -> str:
    """A constant's override as ``--set`` text: a number given as one (int, float,
    numpy's) by its exact decimal, so that it round-trips; text as it is."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return str(int(value))
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return repr(float(value))
    return str(value)


def validate_file(path: str, overrides: dict[str, str] | None = None) -> ir.Behavior:
    return validate_loaded(load_file(path, salvage=True), overrides)


def validate_text(text: str, file: str = "<string>", overrides=None) -> ir.Behavior:
    return validate_loaded(load_text(text, file, salvage=True), overrides)


def validate_loaded(
    loaded: Loaded,
    overrides: dict[str, str] | None = None,
    *,
    part: _Part | None = None,
) -> ir.Behavior:
    """Check a loaded document. Raises BehaviorFileError with every diagnostic found.
    ``part``: the document is included by another one (see ``_Checker.included``)."""
    with paused_gc():  # see loader.paused_gc: a big file's checks allocate a lot
        return _validate_loaded(loaded, overrides, part)


def _validate_loaded(loaded: Loaded, overrides: dict[str, str] | None, part: _Part | None):
    data = loaded.data
    source = loaded.source
    if not isinstance(source, compose.ComposedSource | compose.ShiftedSource):
        source = compose.ComposedSource(source.file, source.values, source.keys, source.text)
    if not isinstance(data, dict):
        got = "a list" if isinstance(data, list) else f"a single value ({describe(data):.40})"
        message = f"a behavior file is a mapping with a 'kind' key, got {got}"
        raise BehaviorFileError(loaded.reportable([source.diagnostic((), message)]))
    misspelt = _kind_misspelt(data, source) if "kind" not in data else None
    if misspelt is not None and not _is_kind(data[misspelt[0]]):
        raise BehaviorFileError(loaded.reportable([misspelt[1]]))
    if misspelt is not None:  # `kidn: fsm`: said once, and the rest checked as an fsm
        data = {("kind" if k == misspelt[0] else k): v for k, v in data.items()}
    looks = _kind_by_keys(data) if "kind" not in data else None
    if looks is not None:  # no kind, but states: or tree:: said once, checked as that kind
        message = f"missing required key 'kind' (this looks like kind: {looks})"
        misspelt = ("kind", source.diagnostic(("kind",), message))
        data = {"kind": looks, **data}
    slip = _kind_slip(data, source) if "kind" in data and misspelt is None else None
    if slip is not None:  # `kind: fms`, or `kind: bt` with states:: said once, checked as that
        misspelt = ("kind", slip[1])
        data = {**data, "kind": slip[0]}
    kind = data.get("kind")
    if not isinstance(kind, str) or kind not in MODELS:  # `kind: [fsm]` is not hashable
        message = (
            "missing required key 'kind' (fsm or bt)"
            if "kind" not in data
            else f"kind must be 'fsm' or 'bt', got {describe(kind)}"
        )
        if "kind" not in data and "behavior" in data and "expect" in data:
            message += _spec_hint(source.file)
        if kind == "world" and part is None:  # `roombactl run world.yaml`: say how it is used
            message += (
                ": this is a world file: run a behavior in it with --world FILE (or world=FILE"
                " in the API), or name it in the behavior's world: key"
            )
        raise BehaviorFileError(loaded.reportable([source.diagnostic(("kind",), message)]))
    checker = _Checker(source, data, MODELS[kind])
    if part is not None:
        checker.includes, checker.forced_dt = part.includes, part.dt
        checker.override_error, checker.part = part.override_error, part
    else:
        checker.includes = compose.start(source.file)
    behavior = checker.run(overrides or {})
    errors = _one_per_comma(_one_per_reference(checker.errors))
    errors = errors if misspelt is None else [misspelt[1], *errors]
    if errors or behavior is None or loaded.problems:
        # With the load's problems (duplicate keys, refused tags: see load_text's salvage)
        raise BehaviorFileError(in_reading_order(loaded.reportable(errors)))
    return behavior


def _one_per_reference(errors: list[Diagnostic]) -> list[Diagnostic]:
    """``errors`` without a malformed name's error where the same value is also an unknown
    reference (``to: "Go Back"``: an unknown state, did you mean 'GoBack'?): one mistake,
    one line, the one that says what the name should be."""
    if not any(d.message.endswith(_NOT_A_NAME) for d in errors):
        return errors  # (nearly always: no malformed name)
    unknown: dict[tuple, list[str]] = {}
    for d in errors:
        if d.message.startswith("unknown "):
            unknown.setdefault((d.file, d.line, d.col, d.path), []).append(d.message)
    kept = []
    for d in errors:
        shown = d.message.removesuffix(_NOT_A_NAME)  # (the name, as repr() quotes it)
        others = unknown.get((d.file, d.line, d.col, d.path), ())
        if shown != d.message and any(f" {shown}" in other for other in others):
            continue
        kept.append(d)
    return kept


def _one_per_comma(errors: list[Diagnostic]) -> list[Diagnostic]:
    """``errors`` without those at a decimal comma's spot but its hint: `sim: {dt: 0,05}`
    loads dt as 0, then out of range too, a value the file does not say."""
    commas = {(d.file, d.line, d.col, d.path) for d in errors if DECIMAL_COMMA in d.message}
    if not commas:
        return errors
    return [
        d
        for d in errors
        if DECIMAL_COMMA in d.message or (d.file, d.line, d.col, d.path) not in commas
    ]


def _kind_misspelt(data: dict, source: Any) -> tuple[str, Diagnostic] | None:
    """The key written for a missing ``kind`` (`kidn: fsm`, `type: bt`), with its
    diagnostic: the one mistake, reported as the unknown key it is. With a kind for value
    the file is then checked as that kind (every other mistake at once); with another
    value the diagnostic says so too. None when there is none: ``kind`` is missing."""
    key = _kind_key(data)
    if key is None:
        return None
    value = data[key]
    message = f"unknown key {key!r}{key_hint(key, _top_keys(), data.keys())}"
    if not _is_kind(value) and value != "world":  # (`kidn: world`: the key is the mistake)
        message += f"; a file's kind is 'fsm' or 'bt', got {describe(value)}"
    return key, source.diagnostic((key,), message, key=True)


def _kind_slip(data: dict, source: Any) -> tuple[str, Diagnostic] | None:
    """The kind a file's ``kind`` value means, with its diagnostic: a near miss of one
    (`fms`, `FSM`), or the other kind than its keys say (`kind: bt` with `states:`).
    None when the value is a kind its keys agree with, or far from any."""
    value = data["kind"]
    looks = _kind_by_keys(data)
    if _is_kind(value):
        if looks is None or looks == value:
            return None
        have = ", ".join(f"{k}:" for k in _KIND_KEYS[looks] if k in data)
        message = f"kind is {value!r}, but this file looks like kind: {looks} (it has {have})"
        return looks, source.diagnostic(("kind",), message)
    meant = closest(value, MODELS) if isinstance(value, str) else None
    if meant is None or (looks is not None and looks != meant):
        return None
    message = f"kind must be 'fsm' or 'bt', got {describe(value)} (did you mean {meant!r}?)"
    return meant, source.diagnostic(("kind",), message)


# The keys only one kind's file has, by kind: a file without a kind that has one of a
# single kind's is plainly of that kind.
_KIND_KEYS = {"fsm": ("states", "initial"), "bt": ("tree", "leaves", "subtrees")}


def _kind_by_keys(data: dict) -> str | None:
    """The kind a file without ``kind`` plainly is, by its keys (`states:`, `tree:`);
    None when it has none of them, or both kinds' (or is a spec: behavior: and expect:)."""
    if "behavior" in data and "expect" in data:
        return None
    kinds = [kind for kind, keys in _KIND_KEYS.items() if any(k in data for k in keys)]
    return kinds[0] if len(kinds) == 1 else None


def _kind_key(data: dict) -> str | None:
    """The key of ``data`` (no ``kind`` of its own) that means ``kind``: the first near
    miss whose value is a kind, else the first near miss; None when there is none."""
    valid = _top_keys()
    near = [
        key
        for key in data
        if isinstance(key, str) and key not in valid and key_meant(key, ["kind"]) == "kind"
    ]
    return next((key for key in near if _is_kind(data[key])), near[0] if near else None)


def _declared_kind(data: Any) -> str | None:
    """The kind a file's data says it is (``kind``, or the key misspelling it), if any."""
    if not isinstance(data, dict):
        return None
    key = "kind" if "kind" in data else _kind_key(data)
    value = data.get(key) if key is not None else None
    return value if _is_kind(value) else None


def _is_kind(value: Any) -> bool:
    return isinstance(value, str) and value in MODELS  # (`[fsm]` is not hashable)


@functools.cache
def _top_keys() -> tuple[str, ...]:
    """Every key a behavior file's top level takes, whatever its kind."""
    return tuple(sorted({key for model in MODELS.values() for key in model_keys(model)}))


def _spec_hint(file: str) -> str:
    """What to do with a spec's shape given as a behavior: a spec file is run by `test`;
    other files are told apart from specs by their name (*.spec.yaml), which stdin lacks."""
    if file.endswith(".spec.yaml"):
        import shlex

        return f"; this is a spec: run it with roombactl test {shlex.quote(file)}"
    return (
        "; this looks like a spec (behavior: and expect:): specs are files named"
        " *.spec.yaml, read by name, since their behavior: path is relative to them"
    )


def pydantic_diagnostics(
    exc: ValidationError,
    data: Any,
    source: SourceMap,
    prefix: PathKey = (),
    known_keys: Sequence[str] | None = None,
    model: Any = None,
) -> list[Diagnostic]:
    """Pydantic errors to located diagnostics: union tags dropped, messages made plain.
    ``model``: what ``data`` was validated as, whose keys valid at a misspelt one's spot
    it is matched against; where they cannot be told, ``known_keys`` (default: every
    key of a behavior file)."""
    known = known_keys or _KNOWN_KEYS
    walked = [_walk(err, data, prefix) for err in _fold_unions(exc.errors(include_url=False), data)]
    # The required keys an unknown key of their mapping means: one mistake, said once.
    meant = {
        (*path[:-1], key)
        for path, _node, err, _members in walked
        if err["type"] == "extra_forbidden"
        and (key := _unknown_key_meant(err, str(path[-1]), known, model)) is not None
    }
    out, dedented = [], set()
    targets = _state_targets(data) if any(_state_key_as_state(tuple(w[0])) for w in walked) else ()
    for path, node, err, _members in walked:
        if err["type"] == "missing" and tuple(path) in meant:
            continue
        comma = _decimal_comma(tuple(path), data, len(prefix), source)
        if comma is not None:  # (the key's and its null value's errors: one mistake)
            if tuple(path) not in dedented:
                dedented.add(tuple(path))
                out.append(comma)
            continue
        found = _plain(err, tuple(path), node, source, known, model)
        state = _state_key_as_state(tuple(path))
        if (
            state is not None and state[-1] not in targets and state not in dedented
        ):  # (said once, on its first error)
            dedented.add(state)
            hint = f" (is it indented too little? it is read as a state named {state[-1]!r})"
            found = dataclasses.replace(found, message=found.message + hint)
        out.append(found)
        if err["type"] == "node_type" and isinstance(node, dict):
            out.extend(_inside_unknown(node, tuple(path), source, known_keys))
    return out


_STATE_KEYS = frozenset(State.model_fields)


def _state_key_as_state(path: PathKey) -> PathKey | None:
    """The path of the state named after a state's key (`transitions`, `drive`) that
    ``path`` is in, if any: such a key written under `states:` was dedented, and its
    errors do not say that it is read as a state."""
    for i in range(1, len(path)):
        if path[i - 1] == "states" and path[i] in _STATE_KEYS:
            return path[: i + 1]
    return None


def _state_targets(data: Any) -> set[str]:
    """The state names ``data`` goes to (`initial:`, `to:`, at any depth): a state named
    `final` that is one is a real state, not a key dedented under `states:`."""
    found: set[str] = set()
    todo = [data]
    while todo:
        node = todo.pop()
        if isinstance(node, dict):
            found.update(
                v for k, v in node.items() if k in ("initial", "to") and isinstance(v, str)
            )
            todo.extend(node.values())
        elif isinstance(node, list):
            todo.extend(node)
    return found


def _inside_unknown(node: dict, path: PathKey, source: SourceMap, known_keys) -> list[Diagnostic]:
    """The shape errors of the nodes under one of no known type, which pydantic does not
    look into: a typo in a type must not hide its subtree's mistakes (see ``Partial``)."""
    kids = [(("child",), node["child"])] if "child" in node else []
    if isinstance(node.get("children"), list):
        kids += [(("children", i), kid) for i, kid in enumerate(node["children"])]
    out = []
    for suffix, kid in kids:
        try:
            _node_adapter().validate_python(kid)
        except ValidationError as exc:
            out.extend(
                pydantic_diagnostics(exc, kid, source, (*path, *suffix), known_keys, catalogue.Node)
            )
    return out


@functools.cache
def _node_adapter() -> TypeAdapter:
    catalogue.complete()
    return TypeAdapter(catalogue.Node)


def _walk(err: dict, data: Any, prefix: PathKey) -> tuple[list, Any, dict, list[int]]:
    """Follow an error's location through the data: (the path, the value there, the
    error, and the positions of the location's parts that are no key of the data: the
    union members and tags pydantic names on the way)."""
    path, node, members = list(prefix), data, []
    loc = err["loc"]
    for i, part in enumerate(loc):
        if (isinstance(node, dict) and part in node) or (
            isinstance(node, list) and isinstance(part, int) and part < len(node)
        ):
            if err["type"] == "extra_forbidden" and i == len(loc) - 1:
                # Its mapping's keys (no hint to them) and node type (see key_names.form_hint)
                err = {**err, "present": tuple(node), "node_type": node.get("type")}
            node = node[part]
            path.append(part)
        elif err["type"] in ("missing", "extra_forbidden") and i == len(loc) - 1:
            path.append(part)
        elif part == "[key]" and path:  # the mapping key itself is wrong, not its value
            node, err = path[-1], {**err, "on_key": True}
        else:
            members.append(i)
    return path, node, err, members


# What a name is (model.common.Name, the one pattern in the models).
NAME_RULE = "letters, digits and _, not starting with a digit"
_NOT_A_NAME = f" is not a valid name ({NAME_RULE})"  # after the name, as repr() quotes it

# What a union member accepts, by the error pydantic gives a value it does not: a value
# of another type, or (string_pattern_mismatch) a string that is no name.
_ACCEPTED = {
    "string_pattern_mismatch": [f"a name ({NAME_RULE})"],
    "bool_type": ["true", "false"],
    "bool_parsing": ["true", "false"],
    "string_type": ["a string"],
    "dict_type": ["a mapping"],
    "model_type": ["a mapping"],
    "list_type": ["a list"],
    "float_type": ["a number"],
    "float_parsing": ["a number"],
    "int_type": ["a whole number"],
    "int_parsing": ["a whole number"],
}


def _accepted(err: dict) -> list[str] | None:
    if err["type"].startswith("literal_error"):  # expected: "'success' or 'failure'"
        return re.findall(r"'([^']*)'", str(err.get("ctx", {}).get("expected", ""))) or None
    return _ACCEPTED.get(err["type"])


def _fold_unions(errors: list[dict], data: Any) -> list[dict]:
    """A value that fits no member of a plain union (`final: true | success | failure`,
    `start: a-b` for a pose or a name) gets one error per member from pydantic, all at
    one spot: folded into one that says what is accepted. A value that has the shape of
    some members (a mapping, for a model) keeps only the errors found inside those; so
    does a value of some members' type that breaks a rule of theirs ``_ACCEPTED`` cannot
    say as a form: their own reasons, without the members of other types."""
    found = [(err, _walk(err, data, ())[3]) for err in errors]
    done: set[tuple] = set()
    while True:
        unions: dict[tuple, list[int]] = {}  # a union's location -> the errors under it
        for n, (err, members) in enumerate(found):
            for i in members:
                unions.setdefault(tuple(err["loc"][:i]), []).append(n)
        todo = [
            at
            for at, ns in unions.items()
            if at not in done and len({found[n][0]["loc"][len(at)] for n in ns}) > 1
        ]
        if not todo:
            return [err for err, _ in found]
        at = min(todo, key=len)  # the outermost first: an inner one may be dropped with it
        done.add(at)
        under = unions[at]
        deep = {found[n][0]["loc"][len(at)] for n in under if len(found[n][0]["loc"]) > len(at) + 1}
        if deep:
            drop = {n for n in under if found[n][0]["loc"][len(at)] not in deep}
        else:
            accepted = [_accepted(found[n][0]) for n in under]
            if any(a is None for a in accepted):  # a member's own reason: it says it
                drop = {n for n, a in zip(under, accepted, strict=True) if a is not None}
                found = [x for n, x in enumerate(found) if n not in drop]
                continue
            items = list(dict.fromkeys(item for a in accepted if a for item in a))
            what = items[0] if len(items) == 1 else f"{', '.join(items[:-1])} or {items[-1]}"
            first, members = found[under[0]]
            value = first.get("input")
            # A misspelt word (`final: succes`) among the literal members' words
            words = [
                w
                for n in under
                if found[n][0]["type"].startswith("literal_error")
                for w in _accepted(found[n][0]) or ()
            ]
            hint = value_hint(str(at[-1]) if at else "", value, words)
            merged = {
                "type": "union",
                "loc": at,
                "msg": f"expected {what}, got {describe(value)}{hint}",
                "input": value,
            }
            found[under[0]] = (merged, [i for i in members if i < len(at)])
            drop = set(under[1:])
        found = [x for n, x in enumerate(found) if n not in drop]


def _misplaced(model: Any, field: str) -> str | None:
    """Why ``field`` is not a key of the tree node it is in, when its model says (see
    SubtreeRef.MISPLACED_KEYS); a misspelling of such a key gets the same answer."""
    why: dict[str, str] = getattr(model, "MISPLACED_KEYS", {})
    if field in why:
        return why[field]
    close = closest(field, why)
    return f"unknown key {field!r}; if {close!r} is meant: {why[close]}" if close else None


def _model_at(err: dict, root: Any) -> tuple[Any, bool]:
    """(The model of the mapping an error's bad key is in, whether it is a tree node):
    found by following the location from ``root``, the model validated, else (no root,
    or the way lost) a tree node's by the tag before the key (see engine.nodes._tag).
    (None, False) when it cannot be told."""
    loc = err["loc"]
    tagged = catalogue.tagged_model(loc[-2]) if len(loc) > 1 else None
    annotation = root
    for part in loc[:-1]:
        annotation = _step(annotation, part)
    model = _step(annotation, None)  # (unwrapped: `X | None`, Annotated)
    if not (isinstance(model, type) and issubclass(model, BaseModel)):
        model = tagged
    return model, tagged is not None


def _step(annotation: Any, part: Any) -> Any:
    """The type one step into ``annotation`` along a pydantic location's ``part``: a
    field, a dict's value, a list's item, or the union member the part names (a tag, a
    model's name); with ``part`` None, the annotation unwrapped. None: lost the way."""
    origin, args = get_origin(annotation), get_args(annotation)
    if origin is Annotated:
        return _step(args[0], part)
    if origin in (Union, UnionType):
        members = [m for m in args if m is not type(None)]
        for member in members:
            tags = get_args(member)[1:] if get_origin(member) is Annotated else ()
            if any(isinstance(t, Tag) and t.tag == part for t in tags):
                return get_args(member)[0]
            if part is not None and getattr(member, "__name__", None) == part:
                return member
        return _step(members[0], part) if len(members) == 1 else None
    if part is None:
        return annotation
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        for name, info in annotation.model_fields.items():
            if part in (name, info.alias):
                return (
                    Annotated[info.annotation, *info.metadata] if info.metadata else info.annotation
                )
        return None
    if origin is dict:
        return args[1]
    if origin is list and isinstance(part, int):
        return args[0]
    return None


# What a leaf that is already an instance carries (its own include's ports, a subtree's
# SubTree): an include around it is then a SubTree of its own.
_INSTANCE_PARAMS = frozenset({"with", "remap", "bindings"})

# The keys that make a mapping without a type a tree node: {subtree: S}, {include: F}, ...
_REFERENCE_KEYS = ("subtree", "include", "fsm", "type")


def _reference_slip(node: dict) -> tuple[str, str] | None:
    """(the key, the message) when a mapping with no type has a slip of a reference key."""
    for key in node:
        if isinstance(key, str) and key not in _REFERENCE_KEYS:
            close = closest(key, _REFERENCE_KEYS)
            if close is not None:
                return key, f"unknown key {key!r} (did you mean {close!r}?)"
    return None


def _valid_here(own: Sequence[str] | None, known: Sequence[str]) -> Sequence[str]:
    """The keys an unknown key may be a slip of: those valid where it is written, never
    another part's (`cond:` in a transition was "did you mean 'seconds'?"); ``known``
    where its mapping's model cannot be told."""
    return own if own is not None else known


def _unknown_key_meant(err: dict, field: str, known: Sequence[str], root: Any) -> str | None:
    """The key the unknown key ``field`` (an extra_forbidden error) means, as its message
    says (see ``_plain``); None when it names none (or its key is a misplaced one)."""
    model, _is_node = _model_at(err, root)
    if _misplaced(model, field) is not None:
        return None
    own = model_keys(model) if model is not None else None
    valid = _valid_here(own, known)
    return form_meant(field, err.get("input"), valid) or key_meant(
        field, valid, err.get("present", ())
    )


def _plain(
    err: dict, path: PathKey, node: Any, source: SourceMap, known: Sequence[str], root: Any
) -> Diagnostic:
    kind, field = err["type"], str(path[-1]) if path else ""
    if kind == "missing":
        # Through the source map, as every other error: a state's tree says its prefix
        # (states.A.tree.child). The key has no place, so it is located at its mapping.
        return source.diagnostic(path, f"missing required key {field!r}")
    if kind == "extra_forbidden":
        model, is_node = _model_at(err, root)
        why = _misplaced(model, field)
        if why is not None:
            return source.diagnostic(path, why, key=True)
        own = model_keys(model) if model is not None else None
        valid = _valid_here(own, known)
        hint = form_hint(field, node, valid, err.get("node_type"))
        if hint and field in known:  # (`type: final` in a state: a real key elsewhere)
            return source.diagnostic(path, f"key {field!r} does not belong here{hint}", key=True)
        hint = hint or key_hint(field, valid, err.get("present", ()))
        listed = f" ({'this node takes' if is_node else 'valid keys here'}: {', '.join(own or ())})"
        if not hint and field in known:  # a real key, in the wrong place
            return source.diagnostic(
                path, f"key {field!r} does not belong here{listed if own else ''}", key=True
            )
        if not hint and own is not None:
            hint = listed
        return source.diagnostic(path, f"unknown key {field!r}{hint}", key=True)
    message = err["msg"]
    # A tagged union's unknown type: a tree node's (the catalogue's types), or one whose
    # discriminator carries its own in the error's context (a world's obstacles).
    ctx = {"what": "node", "types": catalogue.NODE_TYPES} if kind == "node_type" else err.get("ctx")
    if kind == "node_type" and isinstance(node, dict) and "type" not in node:
        slip = _reference_slip(node)  # {subtre: S}: a slip of subtree, include or fsm
        if slip is not None:
            return source.diagnostic((*path, slip[0]), slip[1], key=True)
    if ctx and "types" in ctx and isinstance(node, dict) and "type" in node:
        got, types = node["type"], ctx["types"]
        return source.diagnostic(
            (*path, "type"),
            f"unknown {ctx['what']} type {got!r}{type_hint(str(got), types)}; "
            f"types: {', '.join(types)}",
        )
    if kind == "leaf_type" and isinstance(node, dict) and "type" in node:
        got = node["type"]
        hint = suggest(str(got), catalogue.LEAF_TYPES)
        return source.diagnostic(
            (*path, "type"),
            f"a leaf's type is 'action' (default) or 'condition', got {describe(got)}{hint}",
        )
    if kind == "union":  # see _fold_unions
        return source.diagnostic(path, err["msg"])
    if kind == "string_pattern_mismatch":
        message = f"{node!r}{_NOT_A_NAME}"
        if err.get("on_key"):
            return source.diagnostic(path, message, key=True)
    elif kind == "bool_parsing":  # (`history: deep`: another library's value)
        message = f"expected true or false, got {describe(node)}{value_hint(field, node, ())}"
    elif kind == "dict_type":
        message = f"expected a mapping, got {describe(node)}"
    elif kind == "list_type":
        message = f"expected a list, got {describe(node)}"
    elif kind.startswith("literal_error"):
        message = f"{message[0].lower()}{message[1:]}, got {describe(node)}"
    elif kind == "value_error":
        message = message.removeprefix("Value error, ")
    elif kind == "model_type":
        message = f"expected a mapping, got {describe(node)}"
    elif kind == "too_short":
        message = "needs at least one item"
    elif kind in ("int_from_float", "int_parsing", "int_type"):
        message = f"must be a whole number, got {describe(node)}"
    elif kind == "string_type":  # (`name: 123`, `include: [a]`: YAML took it for another type)
        message = f"expected text, got {describe(node)}"
        if field == "name":
            message += f" (a name: {NAME_RULE})"
    else:
        message = f"{message[0].lower()}{message[1:]}" if message else kind
        if not isinstance(node, dict | list):
            message += f", got {describe(node)}"
    return source.diagnostic(path, message)


# The number a string value ends in, as `t > 0` of `{when: t > 0,5, to: B}` does.
_ENDS_IN_NUMBER = re.compile(r"(?<![\w.])[0-9]+$")


def _decimal_comma(path: PathKey, data: Any, skip: int, source: SourceMap) -> Diagnostic | None:
    """The diagnostic, at the number, for a decimal comma in a flow mapping: `{linear:
    -0,1}` loads as `{linear: -0, 1: null}`, `{when: t > 0,5}` as `{when: t > 0, 5:
    null}` and `constants: {A: -0,5}` as `{A: -0, 5: null}`, the key unknown or no name.
    ``path`` is the error's (its first ``skip`` parts lead to ``data``). None when its
    last key is no such digits after a number."""
    key = path[-1] if path else None
    digits = str(key) if isinstance(key, int) and not isinstance(key, bool) else key
    if not (isinstance(digits, str) and digits.isdigit()):
        return None
    mapping = data
    for part in path[skip:-1]:
        ok = isinstance(mapping, dict) and part in mapping
        ok = ok or (isinstance(mapping, list) and isinstance(part, int) and part < len(mapping))
        if not ok:
            return None
        mapping = mapping[part]
    if not isinstance(mapping, dict) or key not in mapping or mapping[key] is not None:
        return None
    keys = list(mapping)
    place = keys.index(key)
    if not place:
        return None
    name = keys[place - 1]  # the key before it, with its value: the number's start
    value = mapping[name]
    at = (*path[:-1], name)
    tail = f" (inside a YAML {{...}} a comma ends the value, and {digits} is read as a key)"
    if isinstance(value, str):
        number = _ENDS_IN_NUMBER.search(value)
        if number is None or not source.cut_by_comma(at, value):
            return None
        message = decimal_comma_message(f"{number.group()},{digits}") + tail
        return source.diagnostic(at, message, spot=Spot(value, number.start(), message))
    if not isinstance(value, int) or isinstance(value, bool):
        return None
    # YAML reads -0 as 0: the file says whether a sign was written
    whole = next((w for w in ("-0", "+0") if value == 0 and source.cut_by_comma(at, w)), None)
    return source.diagnostic(at, decimal_comma_message(f"{whole or value},{digits}") + tail)


# What too_big calls a use of a part, by its key.
_USES = {"include": "include", "fsm": "machine leaf", "tree": "state's tree"}

# A setting's expression (a duration, a speed, a with: value) and a count's (repeat's n,
# a whole-number field) are evaluated before the run (see _Checker.number): what the run
# reads or draws is refused, saying so, and a sensor or a variable as what it is, not as
# an unknown name.
_CONSTANT = "{} takes a constant expression (numbers, constants, with: values)"
_SETTING = _CONSTANT.format("this field")
_COUNT = _CONSTANT.format("a whole-number field")


def _taken(name: str, what: str) -> str:
    """Why a constant, variable or state cannot be called ``name``, one of RESERVED."""
    return f"{name!r} is {RESERVED[name]}: {what} needs another name"


def _names_in(value: Any) -> set[str]:
    """The names an expression mentions (none if it does not parse: reported elsewhere)."""
    import ast

    try:
        tree = parse(value)
    except ExpressionError:
        return set()
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}


def salvage_fields(model: type[BaseModel], data: dict) -> dict[str, Any]:
    """The fields of ``data`` that pass (see ``_salvage``); behavior and world files."""
    out: dict[str, Any] = {}
    for name, info in model.model_fields.items():
        key = info.alias or name
        if key in data:
            # pydantic moves a field's Annotated metadata (the discriminator) to .metadata
            annotation = (
                Annotated[info.annotation, *info.metadata] if info.metadata else (info.annotation)
            )
            value, ok = _salvage(annotation, data[key])
            if ok:
                out[name] = value
        elif not info.is_required():
            out[name] = info.get_default(call_default_factory=True)
    return out


def _salvage(annotation: Any, value: Any) -> tuple[Any, bool]:
    """The valid part of ``value``: bad list items become None, bad dict entries are dropped,
    bad optional fields take their defaults, a broken tree node becomes a ``Partial``.
    Used only to cross-check a file that has shape errors, so that its other mistakes
    are reported in the same round."""
    try:
        return TypeAdapter(annotation).validate_python(value), True
    except ValidationError:
        pass
    origin, args = get_origin(annotation), get_args(annotation)
    if origin is Annotated:
        inner, *meta = args
        chooser = next((m for m in meta if isinstance(m, Discriminator)), None)
        if chooser is not None and callable(chooser.discriminator):
            tag = chooser.discriminator(value)
            for member in get_args(inner):
                if any(isinstance(m, Tag) and m.tag == tag for m in get_args(member)[1:]):
                    return _salvage(get_args(member)[0], value)
            if chooser.custom_error_type == "node_type" and isinstance(value, dict):
                return Partial.of(None, value), True  # an unknown type: its children
            return None, False
        return _salvage(inner, value)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        split = getattr(annotation, "split_input", None)  # a hook: written as one mapping
        if split is not None:
            value = split(value)
        if not isinstance(value, dict):
            return None, False
        fields = salvage_fields(annotation, value)
        required = [n for n, f in annotation.model_fields.items() if f.is_required()]
        if any(n not in fields for n in required):
            if _CHILD_KEYS & annotation.model_fields.keys():  # a composite or decorator
                return Partial.of(annotation, value, fields), True
            return None, False
        return annotation.model_construct(**fields), True
    if origin in (Union, UnionType) and value is not None:  # `states: ... | None`
        for member in args:
            if member is not type(None) and get_origin(member) is dict:
                return _salvage(member, value)
        return None, False
    if origin is dict and isinstance(value, dict):
        entries = {k: _salvage(args[1], v) for k, v in value.items()}
        return {k: v for k, (v, ok) in entries.items() if ok}, True
    if origin is list and isinstance(value, list):
        return [v if ok else None for v, ok in (_salvage(args[0], v) for v in value)], True
    return None, False


_CHILD_KEYS = frozenset({"child", "children"})


@dataclasses.dataclass(frozen=True)
class Partial:
    """A tree node whose own fields are wrong (an unknown type, a bad or missing
    parameter, a missing child), salvaged for the mistakes below it: pydantic has said
    what is wrong with the node itself, and a typo in a type must not hide its subtree.

    ``children``: (path suffix, salvaged node) of the ``child``/``children`` it was
    written with, whether its type takes them or not. ``spec``: a decorator whose only
    missing field is its child, whose parameters its kind can still check."""

    children: list[tuple[PathKey, Any]]
    spec: BaseModel | None
    name: str
    # The name written on a node of unknown type (no spec to hold it), so that it is
    # claimed all the same: a second use of it is reported in the same pass.
    written: str | None = None

    @classmethod
    def of(cls, model: type[BaseModel] | None, value: dict, fields: dict | None = None):
        children: list[tuple[PathKey, Any]] = []
        if "child" in value:
            children.append((("child",), _salvage(catalogue.Node, value["child"])[0]))
        if isinstance(value.get("children"), list):
            kids = _salvage(list[catalogue.Node], value["children"])[0]
            children.extend((("children", i), kid) for i, kid in enumerate(kids))
        spec = None
        fields = fields or {}
        if model is not None and "children" not in model.model_fields:
            required = [n for n, f in model.model_fields.items() if f.is_required()]
            if all(n in fields for n in required if n != "child"):
                spec = model.model_construct(**fields)  # (a kind's build never reads child)
        if (
            model is None
            and isinstance(value.get("type"), str)
            and isinstance(value.get("name"), str)
        ):
            # (Only a node with a type, however wrong: a mapping without one may be a leaf
            # reference written as a mapping, `{name: Go}`, one mistake said once.)
            return cls(children, None, value["name"] or "node", value["name"] or None)
        return cls(children, spec, str(fields.get("name") or "node"))


def _scope_key(scope: Scope) -> tuple:
    """What an expression's compiled form depends on in its scope (see _Checker.expr)."""
    return (
        tuple(scope.variables.items()),
        scope.timer,
        scope.sim_time,
        scope.allow_draws,
        scope.where,
        id(scope.constants),
        scope.invalid,
        tuple(scope.name_functions),
    )


class _ExprUse:
    """What each use of a compiled expression adds to the checker, worked out once per
    expression: the optional sensors it reads that the robot lacks, the sensors it reads,
    whether it reads time, and whether it folded to a number that is not finite."""

    __slots__ = ("missing", "non_finite", "reads_time", "sensors")

    def __init__(self, expr, robot_sensors: tuple[str, ...]) -> None:
        names = expr.names
        self.missing = [n for n in names if n in OPTIONAL_SENSORS and n not in robot_sensors]
        self.sensors = frozenset(n for n in names if n in SENSORS)
        self.reads_time = SIM_TIME in names
        self.non_finite = (
            expr.kind == NUMBER and expr.constant is not None and not math.isfinite(expr.constant)
        )


class _Part:
    """What an including file hands the validation of a file it includes."""

    def __init__(self, includes: compose.Includes, dt: float, override_error) -> None:
        self.includes, self.dt, self.override_error = includes, dt, override_error


class _Checker:
    """One validation pass over one document, collecting every error."""

    def __init__(self, source: SourceMap, data: dict, model: type[BaseModel]) -> None:
        self.source, self.data, self.model = source, data, model
        self.errors: list[Diagnostic] = []
        self.sensor_names: dict[str, str] = {}
        self.robot_sensors: tuple[str, ...] = ("bumper",)
        self.sensors_read: set[str] = set()
        self.reads_time = False
        self.locals: list[str] = []
        self.local_kinds: dict[str, str] = {}  # local -> NUMBER or BOOL
        self.assigned_by = self.assigners()
        # Constants, and variables named as a built-in, whose definition is an error:
        # reported once, where they are defined; their uses say nothing more.
        self.bad_names: set[str] = set()
        self.misnamed: set[str] = set()  # variables named as a constant or built-in
        self.constants_used: set[str] = set()  # by anything but other constants
        self.constant_deps: dict[str, frozenset[str]] = {}
        self.compiled: dict[tuple, tuple] = {}  # expression cache (see expr)
        self.scopes: dict[tuple, Scope] = {}  # see owner_scope
        self.scope_keys: dict[int, tuple] = {}  # id(a cached scope) -> _scope_key(it)
        # Composition (engine.compose): shared with the files this one includes.
        self.includes: compose.Includes | None = None
        self.part: _Part | None = None  # set when this file is included by another
        self.forced_dt: float | None = None  # an included file runs at its includer's dt
        self.override_error = None  # (name, message) -> None: `with:` errors, located
        self.extra_variables: list[ir.Assign] = []  # included instances' own variables
        self.subtrees_used: frozenset[str] = frozenset()  # the tree's instances (bt)
        self.raw_constants: dict[str, Any] = {}
        self.state_dt = 1 / 60
        self.compound_constants: dict[str, float] | None = None  # constants + outcomes

    def error(
        self, path: PathKey, message: str, *, key: bool = False, spot: Spot | None = None
    ) -> None:
        self.errors.append(self.source.diagnostic(path, message, key=key, spot=spot))

    # -- shape ---------------------------------------------------------------------------
    def shape(self) -> dict[str, Any]:
        """Validate with pydantic; on failure, salvage the fields (and entries) that pass."""
        if self.model is not MODELS["fsm"]:
            catalogue.complete()  # (a machine's models need none of the tree's)
        try:
            spec = self.model.model_validate(self.data)
            return {name: getattr(spec, name) for name in self.model.model_fields}
        except ValidationError as exc:
            self.errors.extend(pydantic_diagnostics(exc, self.data, self.source, model=self.model))
        return salvage_fields(self.model, self.data)

    # -- whole document ------------------------------------------------------------------
    def run(self, overrides: dict[str, str]) -> ir.Behavior | None:
        fields = self.shape()
        constants = self.constants(fields.get("constants", {}), overrides)
        # A sensor or a variable in a robot or sim number is said to change while the
        # behavior runs, not to be an unknown name.
        self.sensor_names = {name: name for name in SENSORS}
        names = list(fields.get("variables", {}))
        robot = self.robot(fields.get("robot"), constants, names)
        dt, duration, seed = self.sim(fields.get("sim"), constants, robot, names)
        if self.forced_dt is not None:
            dt = self.forced_dt
        variables = self.variables(fields.get("variables", {}), constants)
        name = fields.get("name") or "behavior"
        behavior = ir.Behavior(
            kind=self.data["kind"],
            name=str(name),
            file=self.source.file,
            source=self.source,
            constants=constants,
            constant_paths={k: ("constants", k) for k in constants},
            variables=variables,
            locals=self.locals,
            local_kinds=self.local_kinds,
            robot=robot,
            dt=dt,
            duration=duration,
            seed=seed,
            world=fields.get("world"),
            ignore=dict(fields.get("ignore", {})),
            sensors_read=frozenset(),
            reads_time=False,
        )
        globals_ = {a.name: a.local for a in variables}
        if behavior.kind == "fsm":
            self.state_dt = dt  # a state's tree runs at the machine's dt
            behavior.fsm = self.fsm(fields, constants, globals_)
        else:
            behavior.tree, behavior.leaf_definitions = self.bt(fields, constants, globals_, dt)
            behavior.subtree_definitions = {n: ("subtrees", n) for n in fields.get("subtrees", {})}
            behavior.subtrees_used = self.subtrees_used
        behavior.variables.extend(self.extra_variables)
        behavior.sensors_read = frozenset(self.sensors_read)
        behavior.constants_used = frozenset(self.constants_used)
        behavior.constant_deps = self.constant_deps
        behavior.reads_time = self.reads_time
        if behavior.kind == "fsm" and behavior.fsm is None:
            return None
        if behavior.kind == "bt" and behavior.tree is None:
            return None
        return behavior

    def constants(self, raw: dict[str, Any], overrides: dict[str, str]) -> dict[str, float]:
        raw = dict(raw)
        wrong: list[Bad] = []  # the overrides' mistakes: every one, in one usage error
        for name, value in list(overrides.items()):
            if name not in raw:
                known = constant_hint(name, raw)
                if self.override_error is not None:
                    self.override_error(name, f"unknown constant{known}")
                    continue
                wrong.append(Bad("set", f"unknown constant{known}", key=name))
                continue
            raw[name] = value
        self.raw_constants = raw
        for name in raw:
            if name in RESERVED:
                self.error(("constants", name), _taken(name, "a constant"), key=True)
        self.constant_deps = {
            name: frozenset(_names_in(value) & raw.keys()) for name, value in raw.items()
        }
        values, errors = evaluate_constants(raw)
        for name, value in values.items():
            if not math.isfinite(value):
                errors[name] = ExpressionError(f"must be a finite number, got {value}")
        for name, error in errors.items():
            message = str(error)
            if name in overrides and self.override_error is not None:
                self.override_error(name, message)
                continue
            if name in overrides:  # the override is wrong, not the file
                wrong.append(Bad("set", message, key=name, value=overrides[name]))
                continue
            self.error(("constants", name), message, spot=error.spot)
        if wrong:
            raise InputError(wrong)
        # Reported once where they are defined; their uses say so instead of "unknown name".
        self.bad_names |= set(errors)
        return values

    def number(
        self,
        value: Any,
        path: PathKey,
        constants: dict[str, float],
        variables: Sequence[str] = (),
        takes: str = _SETTING,
    ) -> float | None:
        """The constant number at ``path``, or None after reporting why not (``takes``:
        what the field takes, _SETTING or _COUNT): a sensor or a variable (``variables``,
        those in scope there) is named as what it is."""
        self.constants_used |= _names_in(value) & constants.keys()
        running = {
            name: f"changes while the behavior runs: {takes}"
            for name in [*self.sensor_names, *variables]
        }
        try:
            return constant_number(value, constants, where=f"here: {takes}", hints=running)
        except ExpressionError as exc:
            self.error(path, str(exc), spot=exc.spot)
            return None

    def ranged(
        self,
        value: Any,
        path: PathKey,
        constants: dict[str, float],
        field: str,
        fallback: float,
        variables: Sequence[str] = (),
    ) -> tuple[float, bool]:
        """The number at ``path`` checked against ``limits.BEHAVIOR[field]``: (value, True),
        or (``fallback``, False) after reporting why not."""
        number = self.number(value, path, constants, variables)
        if number is None:
            return fallback, False
        problem = limits.BEHAVIOR[field].problem(number)
        if problem:
            self.error(path, problem)
            return fallback, False
        return number, True

    def whole(
        self, value: Any, path: PathKey, constants: dict[str, float], variables: Sequence[str]
    ) -> int | None:
        """The whole number at ``path`` (a count: repeat's ``n``, parallel's thresholds), or
        None after reporting why not. It is a constant expression, evaluated per instance
        (an include's ``with:`` sets it), so the generated code holds the number itself: a
        sensor, a variable, time or a draw is an error that says it must be a constant."""
        number = self.number(value, path, constants, variables, _COUNT)
        if number is None:
            return None
        if number != int(number):
            self.error(path, f"must be a whole number, got {limits.number_text(number)}")
            return None
        return int(number)

    def sim(
        self,
        sim: Any,
        constants: dict[str, float],
        robot: ir.RobotParams,
        variables: Sequence[str],
    ) -> tuple:
        """(dt, duration, seed), each in range, and together a run of at least one and at
        most MAX_STEPS steps, whose moves the contact code sub-steps a bounded number of
        times. ``variables``: the behavior's, named as such if used."""
        sim = sim or Sim()
        dt, dt_ok = self.ranged(sim.dt, ("sim", "dt"), constants, "sim.dt", 1 / 60, variables)
        duration, duration_ok = self.ranged(
            sim.duration, ("sim", "duration"), constants, "sim.duration", 60.0, variables
        )
        seed = sim.seed
        problem = limits.BEHAVIOR["sim.seed"].problem(seed)
        if problem:
            self.error(("sim", "seed"), problem)
            seed = 0
        if dt_ok and duration_ok:
            if limits.short_run_problem(duration, dt):
                self.error(("sim", "duration"), limits.short_run_problem(duration, dt))
            elif duration / dt > limits.MAX_STEPS:
                self.error(
                    ("sim", "duration"),
                    f"{duration:g} s at dt = {dt:g} s is {duration / dt:.3g} steps, more than "
                    f"{limits.MAX_STEPS:,}: shorten the run or lengthen sim.dt",
                )
        step = robot.max_linear_speed * dt
        if dt_ok and step > limits.MAX_STEP_RADII * robot.radius:
            self.error(
                ("robot", "max_linear_speed"),
                f"the robot could move {step:g} m in one step (max_linear_speed x sim.dt), "
                f"more than {limits.MAX_STEP_RADII} times its radius ({robot.radius:g} m): "
                "lower the speed or sim.dt",
            )
        return dt, duration, seed

    def robot(
        self, robot: Any, constants: dict[str, float], variables: Sequence[str]
    ) -> ir.RobotParams:
        """The robot's parameters, each in range (``variables``: the behavior's, named as
        such if used)."""
        from .model import Robot

        robot = robot or Robot()
        base = ("robot",)

        def ranged(value: Any, path: PathKey, field: str, fallback: float) -> float:
            return self.ranged(value, path, constants, field, fallback, variables)[0]

        radius = ranged(robot.radius, (*base, "radius"), "robot.radius", DEFAULT_ROBOT.radius)
        vmax = ranged(
            robot.max_linear_speed,
            (*base, "max_linear_speed"),
            "robot.max_linear_speed",
            DEFAULT_ROBOT.max_linear_speed,
        )
        wmax = ranged(
            robot.max_angular_speed,
            (*base, "max_angular_speed"),
            "robot.max_angular_speed",
            DEFAULT_ROBOT.max_angular_speed,
        )
        sensors = []
        for i, name in enumerate(robot.sensors):
            if not isinstance(name, str):
                continue  # a malformed item (`5`): its shape error is reported already
            if name in ODOMETRY:
                continue  # odometry is always there; listing it is harmless
            if name not in OPTIONAL_SENSORS:
                self.error(
                    (*base, "sensors", i),
                    f"unknown sensor {name!r}{suggest(name, OPTIONAL_SENSORS)}; "
                    f"available: {', '.join(OPTIONAL_SENSORS)}",
                )
            elif name not in sensors:
                sensors.append(name)
        self.robot_sensors = tuple(sensors)
        if isinstance(robot.start, str):
            start: tuple[float, float, float] | str = robot.start
        else:
            coords = [
                ranged(
                    getattr(robot.start, axis), (*base, "start", axis), f"robot.start.{axis}", 0.0
                )
                for axis in ("x", "y", "theta")
            ]
            start = tuple(coords)  # type: ignore[assignment]
        return ir.RobotParams(radius, vmax, wmax, self.robot_sensors, start)

    def variables(self, raw: dict[str, Any], constants: dict[str, float]) -> list[ir.Assign]:
        out = []
        for name, value in raw.items():
            path = ("variables", name)
            if name == HOOK_DRIVE:
                self.error(path, f"{name!r} is reserved: in on_enter it sets the command", key=True)
                continue
            if name in RESERVED or name in constants:
                why = _taken(name, "a variable") if name in RESERVED else None
                self.error(path, why or f"{name!r} is already a constant", key=True)
                self.misnamed.add(name)
                if why:  # its uses would each say that it is a function, sensor, ...
                    self.bad_names.add(name)
                continue
            scope = Scope(constants=constants, allow_draws=False, where="in variables")
            # The type (number or true/false) is the initial value's, for good.
            expr = self.expr(value, path, scope, None)
            if expr is not None:
                out.append(self.new_local(name, f"var_{name}", expr, path))
        return out

    def new_local(self, name: str, local: str, expr, path: PathKey) -> ir.Assign:
        if local not in self.locals:
            self.locals.append(local)
        self.local_kinds.setdefault(local, expr.kind)
        return ir.Assign(name, local, expr, path)

    def assigners(self) -> dict[str, str]:
        """Which state or leaf assigns each variable (the first one found), read from the
        raw document before anything is compiled: for the "declare it" error."""
        out: dict[str, str] = {}
        data = self.data

        def hooks_of(owner: str, spec: Any) -> None:
            if not isinstance(spec, dict):
                return
            for key in ("on_enter", "each_tick", "on_exit", "on_halt"):
                hook = spec.get(key)
                if isinstance(hook, dict):
                    for name in hook:
                        if name != HOOK_DRIVE:
                            out.setdefault(str(name), owner)
            transitions = spec.get("transitions")
            for tr in transitions if isinstance(transitions, list) else []:
                if isinstance(tr, dict) and isinstance(tr.get("do"), dict):
                    for name in tr["do"]:
                        out.setdefault(str(name), owner)

        for key in ("states", "leaves"):
            if isinstance(data.get(key), dict):
                for owner, spec in data[key].items():
                    hooks_of(str(owner), spec)
        # The tree, depth first in document order (a stack, not a recursive closure: a
        # closure that calls itself is a reference cycle, freed only by the collector).
        stack: list[tuple[Any, int]] = [(data.get("tree"), 0)]
        while stack:
            spec, depth = stack.pop()
            if isinstance(spec, dict) and depth <= MAX_TREE_DEPTH:
                if spec.get("type") == "action" and isinstance(spec.get("name"), str):
                    hooks_of(spec["name"], spec)
                children = spec.get("children")
                below = [spec.get("child"), *(children if isinstance(children, list) else [])]
                stack.extend((child, depth + 1) for child in reversed(below))
        return out

    def expr(self, value: Any, path: PathKey, scope: Scope, expect: str):
        # Big machines repeat their expressions (`bumper`, `t > STEP`) in thousands of
        # states: compile each text once per scope. Expr is never mutated once built.
        part = self.scope_keys.get(id(scope))
        key = (type(value), value, expect, part if part is not None else _scope_key(scope))
        entry = self.compiled.get(key)
        if entry is None:
            try:
                compiled = compile_expr(value, scope, expect=expect)
            except InvalidConstantError as exc:
                entry = (exc, None)
            except ExpressionError as exc:
                entry = (exc, None)
            else:
                entry = (compiled, _ExprUse(compiled, self.robot_sensors))
            self.compiled[key] = entry
        cached, use = entry
        if use is None:
            if not isinstance(cached, InvalidConstantError):  # else its own error says it
                self.error(path, str(cached), spot=cached.spot)
            return None
        for name in use.missing:
            message = f"the robot has no sensor {name!r}: add it to robot.sensors"
            self.error(path, message, spot=name_spot(cached, name, message))
        if use.sensors:
            self.sensors_read |= use.sensors
        if cached.constants_used:
            self.constants_used |= cached.constants_used
        self.reads_time = self.reads_time or use.reads_time
        if use.non_finite and not cached.constants_used & self.bad_names:
            self.error(path, f"must be a finite number, got {cached.constant}")
        return cached

    def owner_scope(
        self, constants, globals_, owner_locals, timer: str | None, where: str = "here"
    ) -> Scope:
        """The scope of a state's or leaf's expressions. Scopes are shared, so never
        changed once made: a big machine's thousands of states mostly see the same one."""
        variables = {**globals_, **owner_locals}
        kinds = {name: self.local_kinds.get(local, NUMBER) for name, local in variables.items()}
        key = (
            id(constants),  # constants and sensor_names: held by the cached scope
            id(self.sensor_names),
            len(self.bad_names),  # it only grows
            timer,
            where,
            tuple(variables.items()),
            tuple(kinds.values()),
        )
        scope = self.scopes.get(key)
        if scope is None:
            scope = self.scopes[key] = Scope(
                constants=constants,
                invalid=frozenset(self.bad_names),
                sensors=self.sensor_names,
                variables=variables,
                kinds=kinds,
                # Names assigned elsewhere: unfiltered, since an expression's name is
                # looked up among its variables first (expressions._Checker.visit_Name).
                elsewhere=self.assigned_by,
                hints=hierarchy.HINTS,
                timer=timer,
                sim_time=SIM_TIME_LOCAL,
                where=where,
            )
            self.scope_keys[id(scope)] = _scope_key(scope)
        return scope

    def hook(
        self,
        spec,
        path: PathKey,
        constants,
        globals_,
        owner: str,
        timer: str,
        owner_locals: dict[str, str],
    ) -> ir.Hook:
        """Compile a lifecycle hook (``on_enter``): its assignments in order, then its drive,
        which may read them. Variables it assigns that are not behavior-wide become the
        owner's locals (added to ``owner_locals``)."""
        assigns = self.assignments(
            spec.assignments, path, constants, globals_, owner, timer, owner_locals
        )
        if spec.drive is None:
            return ir.Hook(assigns, None)
        scope = self.owner_scope(constants, globals_, owner_locals, timer)
        return ir.Hook(assigns, self.drive(spec.drive, (*path, HOOK_DRIVE), scope))

    def assignments(
        self,
        assignments: dict[str, Any],
        path: PathKey,
        constants,
        globals_,
        owner: str,
        timer: str,
        owner_locals: dict[str, str],
    ) -> list[ir.Assign]:
        """A hook's assignments (or a transition's ``do:``), in order: see ``hook``."""
        assigns: list[ir.Assign] = []
        if not assignments:
            return assigns
        where = f"in {path[-1]}"
        for name, value in assignments.items():
            here = (*path, name)
            if name in RESERVED or name in constants:
                if name not in self.misnamed:  # once: at the declaration, or here
                    what = RESERVED.get(name) or "a constant"
                    self.error(here, f"cannot assign {name!r}: it is {what}", key=True)
                    self.misnamed.add(name)
                continue
            scope = self.owner_scope(constants, globals_, owner_locals, timer, where)
            local = globals_.get(name) or owner_locals.get(name) or f"var_{name}_{owner}"
            expr = self.expr(value, here, scope, self.local_kinds.get(local))
            if name not in globals_:
                owner_locals[name] = local
            if expr is not None:
                assigns.append(self.new_local(name, local, expr, here))
        return assigns

    def drive(self, drive, path: PathKey, scope: Scope) -> ir.Drive | None:
        if drive is None:
            return None
        linear = self.expr(drive.linear, (*path, "linear"), scope, NUMBER)
        angular = self.expr(drive.angular, (*path, "angular"), scope, NUMBER)
        if linear is None or angular is None:
            return None
        written = tuple(k for k in ("linear", "angular") if k in drive.model_fields_set)
        return ir.Drive(linear, angular, path, written)

    # -- FSM -----------------------------------------------------------------------------
    def fsm(self, fields: dict, constants, globals_) -> ir.Fsm | None:
        """The machine, its compound states flattened parents first (``engine.hierarchy``):
        names unique across it, transitions naming any state."""
        raw_names = hierarchy.raw_state_names(self.data.get("states"))
        specs: list[tuple[str, Any, PathKey, int | None, int]] = []  # name, spec, path, parent
        self.collect_states(fields.get("states") or {}, ("states",), None, 0, specs, {})
        assert self.includes is not None
        self.includes.nodes += len(specs)  # (the size once expanded: see too_big)
        index_of = {name: i for i, (name, *_rest) in enumerate(specs)}
        compound = any(spec.states for _n, spec, *_r in specs)
        if compound:
            self.hierarchy_names(constants, globals_)
        initial_index = self.initial_state(
            fields.get("initial"), ("initial",), index_of, raw_names, None, specs
        )
        states, transition_index = [], 0
        for index, (name, spec, path, parent, depth) in enumerate(specs):
            timer = hierarchy.timer_local(depth)
            owner_locals: dict[str, str] = {}
            on_enter = self.hook(
                spec.on_enter, (*path, "on_enter"), constants, globals_, name, timer, owner_locals
            )
            scope = self.owner_scope(constants, globals_, owner_locals, timer)
            drive = self.drive(spec.drive, (*path, "drive"), scope)
            if spec.on_enter.drive is not None:
                self.hook_drive_check(spec, path, parent, specs)
            on_exit = self.hook(
                spec.on_exit, (*path, "on_exit"), constants, globals_, name, timer, owner_locals
            )
            if spec.on_exit.assignments:  # (else the same scope: nothing new to see)
                scope = self.owner_scope(constants, globals_, owner_locals, timer)
            if spec.states:
                scope = self.compound_scope(scope, index)
            state_tree = None
            if spec.tree is not None:
                state_tree = self.state_tree(spec, path, name, constants, globals_)
                scope = self.tree_scope(scope, index)
            self.final_checks(spec, path, parent)
            transitions = []
            for i, tr in enumerate(spec.transitions):
                if tr is None:
                    continue
                tpath = (*path, "transitions", i)
                cond = self.expr(tr.when, (*tpath, "when"), scope, BOOL)
                do = self.assignments(
                    tr.do, (*tpath, "do"), constants, globals_, name, timer, owner_locals
                )
                if tr.to not in index_of:
                    if tr.to not in raw_names:  # else malformed: its own error says why
                        self.error(
                            (*tpath, "to"),
                            f"unknown state {tr.to!r}{_state_hint(tr.to, raw_names)}",
                        )
                    continue
                if cond is not None:
                    transitions.append(
                        ir.Transition(
                            transition_index, index, cond, index_of[tr.to], tr.to, tpath, do
                        )
                    )
                    transition_index += 1
            final = spec.final
            state = ir.State(
                index, name, on_enter, drive, transitions, final is not False, path, on_exit
            )
            state.parent, state.depth, state.history = parent, depth, spec.history
            if state_tree is not None:
                state.tree, state.tree_status = state_tree, f"ts_{index}"
            state.outcome = final if isinstance(final, str) else None
            if parent is not None:
                state.qualified = f"{states[parent].display}/{name}"
                states[parent].children.append(index)
            if spec.states:
                state.initial = self.initial_state(
                    spec.initial, (*path, "initial"), index_of, raw_names, index, specs
                )
            elif (spec.initial is not None or spec.history) and "states" not in (
                self.raw_at(path) or {}  # states: written but malformed says so itself
            ):
                key = "initial" if spec.initial is not None else "history"
                self.error(
                    (*path, key), f"only a compound state (one with states:) has {key}", key=True
                )
            states.append(state)
        if initial_index is not None and states and states[initial_index].outcome:
            self.error(
                ("initial",),
                "the initial state is a final state: the run would end before its first step",
            )
        if initial_index is None or not states:
            return None
        if any(s.children and s.initial is None for s in states):
            return None
        return ir.Fsm(states, initial_index)

    def collect_states(
        self, states: dict, base: PathKey, parent: int | None, depth: int, specs: list, seen: dict
    ) -> None:
        """Append (name, spec, path, parent index, depth) of ``states`` and, after each
        compound state, of its own states to ``specs``; names must be unique machine-wide
        (``seen``: name -> its path)."""
        for name, spec in states.items():
            path = (*base, name)
            if name in RESERVED:
                self.error(path, _taken(name, "a state"), key=True)
            if name in seen:
                line, col = self.source.locate(seen[name], key=True)
                self.error(
                    path,
                    f"state name {name!r} is used twice in the machine (also at "
                    f"{line}:{col}): names are unique, so a transition can name any state",
                    key=True,
                )
                continue
            seen[name] = path
            specs.append((name, spec, path, parent, depth))
            if spec.states:
                self.collect_states(
                    spec.states, (*path, "states"), len(specs) - 1, depth + 1, specs, seen
                )

    def initial_state(self, initial, path: PathKey, index_of, raw_names, parent, specs):
        """The index of ``initial``, which must be one of ``parent``'s own children (the
        top-level states for None); None after reporting why not."""
        if initial is None:
            if parent is not None:
                self.error(
                    path[:-1],
                    f"compound state {specs[parent][0]!r} needs an initial: one of its states",
                    key=True,
                )
            return None
        kids = [n for n, _s, _p, par, _d in specs if par == parent]
        raw = self.raw_at((*path[:-1], "states")) if parent is not None else self.data.get("states")
        raw_kids = list(raw) if isinstance(raw, dict) else kids
        if initial in kids:
            return index_of[initial]
        if initial in raw_kids:
            return None  # the state exists but is malformed; its own error says why
        if not isinstance(self.data.get("states"), dict):
            return None
        where = "a top-level state" if parent is None else f"one of {specs[parent][0]}'s states"
        if initial in index_of:
            self.error(path, f"initial must be {where} ({', '.join(raw_kids)}), got {initial!r}")
        else:
            self.error(path, f"unknown state {initial!r}{_state_hint(initial, raw_kids)}")
        return None

    def raw_at(self, path: PathKey) -> Any:
        node: Any = self.data
        for part in path:
            node = node.get(part) if isinstance(node, dict) else None
        return node

    def hook_drive_check(self, spec, path: PathKey, parent, specs) -> None:
        """An on_enter drive never takes effect when a drive of the state, or of an
        enclosing state, runs on the very tick it is entered."""
        owner = None if spec.drive is None else "the state's own drive"
        at = parent
        while owner is None and at is not None and not spec.states:
            if specs[at][1].drive is not None:
                owner = f"the drive of its enclosing state {specs[at][0]}"
            at = specs[at][3]
        if owner is not None:
            self.error(
                (*path, "on_enter", HOOK_DRIVE),
                f"never takes effect: {owner} runs on the tick it is entered and replaces "
                "it; keep one of the two",
                key=True,
            )

    def final_checks(self, spec, path: PathKey, parent) -> None:
        """A final state (success or failure) ends its enclosing state: it has nothing to
        do or leave by."""
        if not isinstance(spec.final, str):
            return
        for key in ("transitions", "drive", "states"):
            if getattr(spec, key):
                self.error(
                    (*path, key),
                    f"a final state ({spec.final}) has no {key}: it ends "
                    + ("the run" if parent is None else "its enclosing state"),
                    key=True,
                )

    def hierarchy_names(self, constants, globals_) -> None:
        """done, outcome, success and failure mean a compound state's progress in its
        transitions: a constant or variable of that name would be hidden there."""
        for name in hierarchy.NAMES:
            for key, table in (("constants", constants), ("variables", globals_)):
                if name in table:
                    self.error(
                        (key, name),
                        f"{name!r} is taken in a machine with compound states: its "
                        "transitions read done, outcome, success and failure; rename it",
                        key=True,
                    )

    def state_tree(self, spec, path: PathKey, name: str, constants, globals_):
        """The tree a state runs (``tree:``), checked as a part of this machine: its
        leaves' locals renamed apart, this file's constants and variables in sight."""
        for key in ("drive", "states"):
            if getattr(spec, key):
                self.error(
                    (*path, key),
                    f"a state that runs a tree has no {key}: its tree drives",
                    key=True,
                )
        part = StateTree.model_construct(with_={}, remap={}, name=name, tree=spec.tree)
        dt = self.forced_dt if self.forced_dt is not None else self.state_dt
        found = self.included(part, path, "bt", constants, globals_, dt)
        if found is None or found[0].tree is None:
            return None
        behavior, instance, _ = found
        instance.graft(behavior.tree, behavior.tree.path, None)
        return behavior

    def tree_scope(self, scope: Scope, index: int) -> Scope:
        """A tree state's transitions also read tree_status (0 while its tree runs, then
        success or failure)."""
        local = f"ts_{index}"
        if local not in self.locals:
            self.locals.append(local)
        self.local_kinds[local] = NUMBER
        # (replace: every other field, host extensions' names included, stays the state's)
        return dataclasses.replace(
            scope,
            constants={**scope.constants, **hierarchy.OUTCOMES},
            variables={**scope.variables, hierarchy.TREE_STATUS: local},
            kinds={**scope.kinds, hierarchy.TREE_STATUS: NUMBER},
        )

    def compound_scope(self, scope: Scope, index: int) -> Scope:
        done, outcome = f"d_{index}", f"o_{index}"
        self.local_kinds[done], self.local_kinds[outcome] = BOOL, NUMBER
        variables = {**scope.variables, hierarchy.DONE: done, hierarchy.OUTCOME: outcome}
        if self.compound_constants is None:
            self.compound_constants = {**scope.constants, **hierarchy.OUTCOMES}
        return dataclasses.replace(
            scope,
            constants=self.compound_constants,
            variables=variables,
            kinds={**scope.kinds, hierarchy.DONE: BOOL, hierarchy.OUTCOME: NUMBER},
        )

    # -- BT ------------------------------------------------------------------------------
    def bt(self, fields: dict, constants, globals_, dt: float):
        leaves = fields.get("leaves") or {}
        definitions = {name: ("leaves", name) for name in leaves}
        tree = fields.get("tree")
        if tree is None:
            return None, definitions
        builder = _TreeBuilder(self, leaves, constants, globals_, dt)
        builder.subtrees = fields.get("subtrees") or {}
        root = builder.build(tree, ("tree",), "", 0)
        self.subtrees_used = frozenset(builder.used_subtrees)  # (before the unused are built)
        builder.check_unused(tree)
        if root is not None:  # subtrees and includes came in: number the nodes afresh
            for i, node in enumerate(root.walk()):
                node.index = i
        return root, definitions

    # -- composition (engine.compose) ----------------------------------------------------
    def included(
        self, spec: Included, path: PathKey, kind: str, constants, globals_, dt: float
    ) -> tuple[ir.Behavior, compose.Instance, str] | None:
        """Check the behavior an include (``include:`` or ``fsm:``) names, as a part of
        this one: a separate instance whose locals are its own, bar those ``remap:``
        binds to this file's variables. Its errors join this file's, located in its own
        file and followed by where it was included from."""
        includes = self.includes
        assert includes is not None
        key = {IncludeRef: "include", StateTree: "tree"}.get(type(spec), "fsm")
        target = getattr(spec, key)
        here = (*path, key)
        includes.checked += 1
        if self.too_big(here, _USES[key]):
            return None
        overrides: dict[str, Any] = {}
        for name, value in spec.with_.items():
            number = self.number(value, (*path, "with", name), constants, list(globals_))
            if number is not None:
                overrides[name] = number

        def override_error(name: str, message: str) -> None:
            self.error((*path, "with", name), message, key=message.startswith("unknown"))

        part = _Part(includes, dt, override_error)
        chain: str | None = None
        remap = dict(spec.remap)
        if isinstance(target, dict):  # inline: this file's constants and variables
            if key == "tree":  # a state's tree
                data = {"kind": "bt", "name": str(spec.name or "tree"), "tree": target}
            else:
                data = {"kind": "fsm", "name": str(spec.name or "fsm"), **target}
            if data["kind"] != ("bt" if key == "tree" else "fsm"):
                self.error((*here, "kind"), "an inline machine is a kind: fsm")
                return None
            data["constants"] = {
                **constants,
                **((key != "tree" and target.get("constants")) or {}),
            }
            raw_own = target.get("variables") if key != "tree" else None
            own = raw_own if isinstance(raw_own, dict) else {}
            shared = {n: local for n, local in globals_.items() if n not in own}
            # Its own copy of each of this file's variables, bound to it by remap: the
            # initial value only gives the type.
            data["variables"] = {
                **{n: self.local_kinds.get(loc) == BOOL and False for n, loc in shared.items()},
                **own,
            }
            for n, loc in shared.items():
                if self.local_kinds.get(loc) != BOOL:
                    data["variables"][n] = 0.0
            remap = {**{n: n for n in shared}, **remap}
            data.setdefault("robot", {"sensors": list(self.robot_sensors)})
            # The part's paths start at its own key: a state's `tree`, under the state's
            # path (not under `tree` again); a machine's `states`, under its `fsm`.
            prefix = path if key == "tree" else here
            too_deep = compose.parts_message(includes)
            if too_deep:
                self.error(here, too_deep)
                return None
            source = compose.ShiftedSource(self.source.file, base=self.source, prefix=prefix)
            shown = self.source.file
            loaded = Loaded(data, source)
        else:
            found, why = compose.resolve(includes, self.source.file, target)
            if found is None:
                self.error(here, why)
                return None
            shown = compose.shown_name(self.source.file, target)
            cycle = compose.cycle_message(includes, found, shown)
            if cycle:
                self.error(here, cycle)
                return None
            chain = compose.where_text(self.source, here)
            try:
                loaded = load_file(found, shown, salvage=True)
            except BehaviorFileError as exc:
                self.include_errors(exc.diagnostics, chain)
                return None
            got = _declared_kind(loaded.data)
            if got is not None and got != kind:
                use = "{fsm: FILE}" if got == "fsm" else "{include: FILE}"
                self.error(
                    here,
                    f"{shown} is a {'state machine' if got == 'fsm' else 'tree'} "
                    f"(kind: {got}); use {use}",
                )
                return None
        # The stack holds files (cycles, and the include depth): an inline part (a state's
        # tree, an inline machine) is in this file, so a machine leaf in a state's tree,
        # `tree: {fsm: next.yaml}`, is one level, as an include is.
        if chain is not None:
            includes.stack.append((str(found), shown))
        includes.parts += 1
        try:
            behavior = validate_loaded(loaded, overrides, part=part)
        except BehaviorFileError as exc:
            self.include_errors(exc.diagnostics, chain)
            return None
        finally:
            includes.parts -= 1
            if chain is not None:
                includes.stack.pop()
        index = None
        if chain is not None and isinstance(
            self.source, compose.ComposedSource | compose.ShiftedSource
        ):
            index = self.source.add(behavior.source, chain)
        return behavior, self.instance(behavior, spec, path, remap, globals_, index, shown), shown

    def too_big(self, here: PathKey, use: str) -> bool:
        """Whether the behavior is too big once expanded, with this use (at ``here``) of a
        part counted (compose.MAX_INSTANCES): said once, at the use that crosses a limit;
        every use after it stops without a word, so nothing more is built."""
        includes = self.includes
        assert includes is not None
        if includes.too_big:
            return True
        message = includes.size_message(use)
        if message:
            includes.too_big = True
            self.error(here, message)
        return bool(message)

    def include_errors(self, found: list[Diagnostic], chain: str | None) -> None:
        assert self.includes is not None
        for d in found:
            d = d.included_from(chain) if chain is not None else d
            # A file included several times is reported once: by the top file, which
            # sees every error of every file it includes.
            if chain is None or self.part is not None or self.includes.first_time(d):
                self.errors.append(d)

    def instance(
        self, behavior: ir.Behavior, spec: Included, path: PathKey, remap, globals_, index, shown
    ) -> compose.Instance:
        """The instance's renaming: a fresh prefix on every local, bar the variables
        ``remap`` binds to this file's; its variables and locals join this file's."""
        assert self.includes is not None
        prefix = self.includes.next_prefix()
        mapping = {local: prefix + local for local in behavior.locals}
        declared = {a.name: a.local for a in behavior.variables}
        bound: set[str] = set()
        for theirs, mine in remap.items():
            at = (*path, "remap", theirs)
            if theirs not in declared:
                hint = suggest(theirs, declared) or (
                    f" (its variables: {', '.join(declared)})" if declared else ""
                )
                self.error(at, f"{theirs!r} is not a variable of {shown}{hint}", key=True)
            elif mine not in globals_:
                self.error(
                    at,
                    f"{mine!r} is not a variable of this file{suggest(mine, globals_)}: "
                    "declare it under variables:",
                )
            elif (kind := behavior.local_kinds.get(declared[theirs], NUMBER)) != (
                own := self.local_kinds.get(globals_[mine], NUMBER)
            ):
                self.error(
                    at,
                    f"{theirs!r} is {KIND_TEXT[kind]} in {shown} but {mine!r} is "
                    f"{KIND_TEXT[own]} here",
                )
            else:
                mapping[declared[theirs]] = globals_[mine]
                bound.add(declared[theirs])
        instance = compose.Instance(mapping, index)
        joined = instance.assigns([a for a in behavior.variables if a.local not in bound])
        if isinstance(behavior.source, compose.ShiftedSource):
            # An inline part's paths are relative to it; its variables join this file's,
            # located by this file's map: shift them (else `variables.k` at 1:1).
            joined = [dataclasses.replace(a, path=behavior.source.full(a.path)) for a in joined]
        self.extra_variables.extend(joined)
        for local in behavior.locals:
            if local not in bound:
                self.locals.append(mapping[local])
                self.local_kinds[mapping[local]] = behavior.local_kinds.get(local, NUMBER)
        missing = [
            n
            for n in sorted(behavior.sensors_read)
            if n in OPTIONAL_SENSORS and n not in self.robot_sensors
        ]
        for name in missing:
            key = "include" if isinstance(spec, IncludeRef) else "fsm"
            self.error((*path, key), f"reads sensor {name!r}: add it to this file's robot.sensors")
        self.sensors_read |= behavior.sensors_read
        self.reads_time |= behavior.reads_time
        if index is None:  # inline: it named this file's constants
            self.constants_used |= behavior.constants_used
        return instance


_LISTED_STATES = 10  # an unknown state's message lists at most this many


def _state_hint(name: str, states: Collection[str]) -> str:
    """The text after "unknown state 'S'": the state it most likely misspells, else the
    states there are (the first few), as an unknown node type or key lists the valid ones."""
    hint = suggest(name, states)
    if hint or not states:
        return hint
    shown = list(states)[:_LISTED_STATES]  # (in the file's order)
    more = ", …" if len(states) > _LISTED_STATES else ""
    return f"; states: {', '.join(shown)}{more}"


def _subtree_uses(specs: list[Any]) -> set[str]:
    """The subtrees these (checked) tree specs use, each listed once: a stack, not a
    recursion, as a chain of subtrees may be any length."""
    out: set[str] = set()
    stack = list(specs)
    while stack:
        spec = stack.pop()
        if isinstance(spec, SubtreeRef):
            out.add(spec.subtree)
        elif isinstance(spec, Partial):
            stack.extend(child for _suffix, child in spec.children)
        elif isinstance(spec, BaseModel):
            children = getattr(spec, "children", None)
            stack.extend(children if isinstance(children, list) else [getattr(spec, "child", None)])
    return out


class _TreeBuilder:
    """Builds the IR tree; each node kind checks its own parameters (``engine.nodes``)."""

    def __init__(self, checker: _Checker, leaves: dict, constants, globals_, dt: float) -> None:
        self.checker, self.leaves, self.constants, self.globals = (
            checker,
            leaves,
            constants,
            globals_,
        )
        self.dt = dt
        self.count = 0
        self.names: dict[str, PathKey] = {}
        self.paths: set[str] = set()
        self.uses: dict[str, int] = {}  # tree path -> last #n given to it
        self.reserved: set[str] = set()  # the paths of written names not built yet
        self.referenced: set[str] = set()
        self.timers: set[str] = set()
        self.timer_uses: dict[str, int] = {}  # leaf name -> last number its timer took
        raw_leaves = checker.data.get("leaves")
        self.raw_leaf_names = list(raw_leaves) if isinstance(raw_leaves, dict) else []
        self.subtrees: dict[str, Any] = {}
        self.stack: list[str] = []  # the subtrees being built, innermost last (cycles)
        self.used_subtrees: set[str] = set()
        # Building, for its errors, an unused subtree another tree uses: a chain too deep
        # through it was cut (and said so) where it first went too deep.
        self.depth_said = False

    # What a node kind may ask for while it checks its parameters (nodes.base.TreeBuilder).
    def error(self, path: PathKey, message: str) -> None:
        self.checker.error(path, message)

    def ranged(self, value: Any, path: PathKey, field: str, fallback: float) -> float:
        """A number checked against ``limits.BEHAVIOR[field]`` (``fallback`` if wrong)."""
        return self.checker.ranged(
            value, path, self.constants, field, fallback, list(self.globals)
        )[0]

    def whole(self, value: Any, path: PathKey) -> int | None:
        """A count from a constant expression (None if wrong, after saying why)."""
        return self.checker.whole(value, path, self.constants, list(self.globals))

    def whole_problem(self, value: int, field: str) -> str | None:
        return limits.BEHAVIOR[field].problem(value)

    def uses_time(self) -> None:
        self.checker.reads_time = True

    def check_unused(self, tree: Any) -> None:
        """Compile the leaf definitions the tree never uses, for their errors only: what
        they read must not make the run compute sensors, nor add locals to its code."""
        checker = self.checker
        kept = (len(checker.locals), set(checker.sensors_read), checker.reads_time)
        extra = len(checker.extra_variables)
        for name, spec in self.leaves.items():
            if name not in self.referenced:
                self.leaf(spec, name, ("leaves", name), "", self.count, ("leaves", name))
                self.count += 1
        used_by_others = _subtree_uses([tree, *self.subtrees.values()])
        for name, spec in self.subtrees.items():  # an unused subtree: for its errors
            if name not in self.used_subtrees:
                self.stack.append(name)
                names, self.names = self.names, {}
                self.depth_said = name in used_by_others
                self.build(spec, ("subtrees", name), f"({name})", 1)
                self.depth_said = False
                self.stack.pop()
                self.names = names
        del checker.locals[kept[0] :]
        del checker.extra_variables[extra:]
        checker.sensors_read, checker.reads_time = kept[1], kept[2]

    def unique_path(self, parent: str, name: str, explicit: bool = False) -> str:
        """Tree paths name what is active in traces, so a leaf used twice under one parent
        gets ``Name#2`` for its second use. A name written in the file (``explicit``)
        keeps its path: only names a node takes from elsewhere (a leaf's definition, an
        include's file, a subtree, its type) are numbered, around the written ones."""
        path = f"{parent}/{name}" if parent else name
        if explicit and path in self.reserved:
            self.reserved.discard(path)  # (a second use of it: claim says it is twice)
            if path not in self.paths:
                self.paths.add(path)
                return path
        # The next free number per path, not a scan from 2: ten thousand uses of one
        # leaf would take quadratic time.
        candidate, n = path, self.uses.get(path, 1)
        while candidate in self.paths or candidate in self.reserved:
            n += 1
            candidate = f"{path}#{n}"
        self.uses[path] = n
        self.paths.add(candidate)
        return candidate

    def claim(self, name: str, path: PathKey) -> None:
        if name in self.names:
            locate = self.checker.source.locate
            there = locate(self.names[name])
            also = (
                "this node again, through a YAML alias: give each use its own name, or make "
                "it a leaf definition and name it in each place"
                if there == locate(path)  # (an alias: both uses are the anchor's text)
                else f"also at {there[0]}:{there[1]}"
            )
            self.checker.error(path, f"name {name!r} is used twice in the tree ({also})")
        elif name in self.leaves and path[:1] != ("leaves",):
            self.checker.error(path, f"name {name!r} is already a leaf definition")
        self.names.setdefault(name, path)

    def build(self, spec, path: PathKey, parent: str, depth: int) -> ir.Node | None:
        checker = self.checker
        if depth > MAX_TREE_DEPTH:
            if not self.depth_said:
                checker.error(path, f"the tree is deeper than {MAX_TREE_DEPTH} levels")
            return None
        index = self.count
        self.count += 1
        checker.includes.nodes += 1  # (the size once expanded: see _Checker.too_big)
        if spec is None:
            return None
        if isinstance(spec, str):
            if spec not in self.leaves:
                if spec not in self.raw_leaf_names:
                    hint = suggest(spec, self.raw_leaf_names)
                    checker.error(path, f"unknown leaf {spec!r}{hint}")
                return None
            node = self.leaf(self.leaves[spec], spec, path, parent, index, ("leaves", spec))
            node.definition = spec
            self.referenced.add(spec)
            return node
        if isinstance(spec, SubtreeRef):
            return self.subtree(spec, path, parent, depth)
        if isinstance(spec, Partial):
            self.partial(spec, path, parent, depth)
            return None
        if isinstance(spec, IncludeRef):
            return self.include(spec, path, parent)
        if getattr(spec, "type", None) == "fsm":
            name = spec.name or self.instance_name(spec.fsm, index)
            if spec.name:
                self.claim(spec.name, (*path, "name"))
            return self.machine(spec, name, path, parent, index, path, bool(spec.name))
        if getattr(spec, "type", None) in catalogue.LEAF_TYPES:
            self.claim(spec.name, (*path, "name"))
            return self.leaf(spec, spec.name, path, parent, index, path, explicit=True)
        kind = spec.type
        name = spec.name or f"{kind}{index}"
        if spec.name:
            self.claim(spec.name, (*path, "name"))
        tree_path = self.unique_path(parent, name, explicit=bool(spec.name))
        node = ir.Node(index, kind, name, tree_path, path)
        children = getattr(spec, "children", None)
        pairs = (
            [((*path, "children", i), c) for i, c in enumerate(children)]
            if children is not None
            else [((*path, "child"), spec.child)]
        )
        # The names written on the children keep their paths, whichever comes first: an
        # include's or a subtree's default name is numbered around them.
        for _child_path, child in pairs:
            written = getattr(child, "name", None) if isinstance(child, BaseModel) else None
            if written and f"{tree_path}/{written}" not in self.paths:
                self.reserved.add(f"{tree_path}/{written}")
        for child_path, child in pairs:
            built = self.build(child, child_path, tree_path, depth + 1)
            if built is not None:
                node.children.append(built)
        node.kind.build(self, spec, node, path)
        if len(node.children) == len(pairs):  # a broken child reports itself
            node.kind.check(self, node, path)
        return node

    def partial(self, spec: Partial, path: PathKey, parent: str, depth: int) -> None:
        """A broken node (see ``Partial``), built for the errors of its children and of
        its parameters; it is no node of the tree (its own errors stop the run)."""
        tree_path = self.unique_path(parent, spec.name)
        if spec.written is not None and spec.written not in self.leaves:
            # (A leaf's name, `{type: leaf, name: Go}`: the leaf meant, not a second one.)
            self.claim(spec.written, (*path, "name"))
        for suffix, child in spec.children:
            self.build(child, (*path, *suffix), tree_path, depth + 1)
        if spec.spec is not None:
            if spec.spec.name:
                self.claim(spec.spec.name, (*path, "name"))
            kind = catalogue.kind_of(spec.spec.type)
            kind.build(
                self, spec.spec, ir.Node(-1, spec.spec.type, spec.name, tree_path, path), path
            )

    # -- composition ---------------------------------------------------------------------
    def instance_name(self, target: Any, index: int) -> str:
        return compose.stem_name(target) if isinstance(target, str) else f"fsm{index}"

    def subtree(self, spec: SubtreeRef, path: PathKey, parent: str, depth: int):
        """A separate instance of a subtree of this file: its nodes keep their own state
        and its leaves their own timers and locals; its root takes the instance's name."""
        name = spec.subtree
        if name not in self.subtrees:
            raw = self.checker.data.get("subtrees")
            known = list(raw) if isinstance(raw, dict) else []
            if name not in known:  # else it is malformed, and its own error says why
                self.error((*path, "subtree"), f"unknown subtree {name!r}{suggest(name, known)}")
            return None
        if name in self.stack:
            cycle = " -> ".join([*self.stack[self.stack.index(name) :], name])
            self.error((*path, "subtree"), f"subtree cycle: {cycle}")
            return None
        if self.checker.too_big((*path, "subtree"), "subtree use"):
            return None
        instance = spec.name or name
        self.used_subtrees.add(name)
        if spec.name:
            self.claim(spec.name, (*path, "name"))
        tree_path = self.unique_path(parent, instance, explicit=bool(spec.name))
        self.stack.append(name)
        names, self.names = self.names, {}  # names are unique within an instance
        try:
            root = self.build(self.subtrees[name], ("subtrees", name), tree_path, depth + 1)
        finally:
            self.stack.pop()
            self.names = names
        if root is not None:
            own_name = root.name  # as its definition under subtrees: names it
            compose.Instance({}).graft(root, tree_path, None if root.is_leaf else instance)
            # The BehaviorTree.CPP export writes it as <SubTree ID="NAME">, outermost first
            # (a subtree whose root is an include or another subtree: theirs inside).
            binding = ir.Binding({}, {}, path, name, own_name, subtree=True)
            root.params.setdefault("bindings", []).insert(0, binding)
        return root

    def include(self, spec: IncludeRef, path: PathKey, parent: str):
        """An instance of another file's tree, its root named after the file."""
        found = self.checker.included(spec, path, "bt", self.constants, self.globals, self.dt)
        if found is None or found[0].tree is None:
            return None
        behavior, instance, shown = found
        name = spec.name or compose.stem_name(spec.include)
        if spec.name:
            self.claim(spec.name, (*path, "name"))
        tree_path = self.unique_path(parent, name, explicit=bool(spec.name))
        root = behavior.tree
        own_name = root.path.rsplit("/", 1)[-1]  # as the included file names it
        instance.graft(root, tree_path, None if root.is_leaf else name)
        root.params["included"] = shown  # graph draws the instance as a cluster
        # For the BehaviorTree.CPP export. A plain leaf is the instance: its ports say how
        # it is included. Any other root (a composite, a machine leaf, whose ports say how
        # it includes its machine, a leaf whose ports an inner include took) becomes a
        # SubTree whose ports say it, outermost include first (graph.bt_btcpp).
        if not (spec.with_ or spec.remap):
            pass
        elif root.is_leaf and root.type != "fsm" and not set(root.params) & _INSTANCE_PARAMS:
            root.params["with"], root.params["remap"] = dict(spec.with_), dict(spec.remap)
        else:
            binding = ir.Binding(dict(spec.with_), dict(spec.remap), path, behavior.name, own_name)
            root.params.setdefault("bindings", []).insert(0, binding)
        return root

    def machine(
        self, spec, name: str, path: PathKey, parent: str, index: int, def_path, explicit=False
    ):
        """A state machine as a leaf (``engine.nodes.machine``); ``explicit``: its name is
        written at the use (see unique_path)."""
        tree_path = self.unique_path(parent, name, explicit)
        node = ir.Node(index, "fsm", name, tree_path, path, definition_path=def_path)
        found = self.checker.included(spec, def_path, "fsm", self.constants, self.globals, self.dt)
        if found is None or found[0].fsm is None:
            node.params["machine"] = None
            return None
        node.params["machine"], instance, _ = found
        node.params["rename"] = instance.mapping
        # As written, for the BehaviorTree.CPP export (nodes.base.instance_ports).
        node.params["with"], node.params["remap"] = dict(spec.with_), dict(spec.remap)
        return node

    def leaf(
        self,
        spec,
        name: str,
        path: PathKey,
        parent: str,
        index: int,
        def_path: PathKey,
        explicit: bool = False,
    ) -> ir.Node:
        """A leaf: one written in the tree (``explicit``: its name is the use's, see
        unique_path), or a use of a definition under ``leaves:``."""
        checker = self.checker
        if spec.type == "fsm":  # a machine defined under leaves:
            return self.machine(spec, name, path, parent, index, def_path)
        tree_path = self.unique_path(parent, name, explicit)
        node = ir.Node(index, spec.type, name, tree_path, path, definition_path=def_path)
        if spec.type == "condition":
            # A condition finishes on every tick, so it has no time of its own.
            where = "in a condition leaf (it finishes every tick; use time)"
            scope = checker.owner_scope(self.constants, self.globals, {}, None, where)
            node.when = checker.expr(spec.when, (*def_path, "when"), scope, BOOL)
            return node
        timer = node.timer = self.timer_local(name)
        checker.locals.append(timer)
        owner_locals: dict[str, str] = {}

        def hook(key: str, hook_spec) -> ir.Hook:
            return checker.hook(
                hook_spec,
                (*def_path, key),
                self.constants,
                self.globals,
                timer.removeprefix("t_"),
                timer,
                owner_locals,
            )

        node.on_enter = hook("on_enter", spec.on_enter)
        node.each_tick = checker.assignments(
            spec.each_tick,
            (*def_path, "each_tick"),
            self.constants,
            self.globals,
            timer.removeprefix("t_"),
            timer,
            owner_locals,
        )
        scope = checker.owner_scope(self.constants, self.globals, owner_locals, timer)
        node.drive = checker.drive(spec.drive, (*def_path, "drive"), scope)
        if spec.failure is not None:
            node.failure = checker.expr(spec.failure, (*def_path, "failure"), scope, BOOL)
        if spec.success is not None:
            node.success = checker.expr(spec.success, (*def_path, "success"), scope, BOOL)
        node.on_exit = hook("on_exit", spec.on_exit)
        node.on_halt = hook("on_halt", spec.on_halt)
        return node

    def timer_local(self, name: str) -> str:
        """A leaf's timer local: ``t_Name``, numbered when a leaf is used more than once."""
        # The next free number per name, as in unique_path: a scan from 2 took quadratic
        # time for a leaf used thousands of times (a subtree's, in each of its uses).
        n = self.timer_uses.get(name, 1)
        local = f"t_{name}" if n == 1 else f"t_{name}_{n}"
        while local in self.timers:
            n += 1
            local = f"t_{name}_{n}"
        self.timer_uses[name] = n
        self.timers.add(local)
        return local
