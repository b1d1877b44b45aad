"""What an unknown key most likely means, among the keys valid where it is written.

A user coming from python-statemachine, sismic, py_trees or BehaviorTree.CPP writes
those libraries' names (`guard:`, `target:`, `on_entry:`): far from ours by spelling,
so a fuzzy match alone suggests nonsense or nothing. ``OTHER_NAMES`` maps them to
ours, and ``key_hint`` is the one place an unknown key's hint is made.
"""

from __future__ import annotations

from collections.abc import Collection

from .expressions import closest

# Another library's key -> (roombactl's, what the other library calls it). A name is
# only suggested where roombactl's key is valid: `action:` means `do:` in a transition.
OTHER_NAMES: dict[str, tuple[str, str]] = {
    # transitions (python-statemachine, sismic, transitions, SCXML)
    "cond": ("when", "a guard"),
    "condition": ("when", "a guard"),
    "guard": ("when", "a guard"),
    "if": ("when", "a guard"),
    "target": ("to", "a transition's target"),
    "dest": ("to", "a transition's target"),
    "destination": ("to", "a transition's target"),
    "next": ("to", "a transition's target"),
    "action": ("do", "a transition's action"),
    "actions": ("do", "a transition's action"),
    "effect": ("do", "a transition's action"),
    "on": ("do", "a transition's action"),
    "before": ("do", "a transition's action"),
    "after": ("do", "a transition's action"),
    # states and leaves
    "entry": ("on_enter", "an entry action"),
    "on_entry": ("on_enter", "an entry action"),
    "enter": ("on_enter", "an entry action"),
    "initialise": ("on_enter", "py_trees' initialise()"),
    "initialize": ("on_enter", "an entry action"),
    "exit": ("on_exit", "an exit action"),
    "on_leave": ("on_exit", "an exit action"),
    "leave": ("on_exit", "an exit action"),
    "update": ("each_tick", "py_trees' update()"),
    "during": ("each_tick", "a during action"),
    "on_tick": ("each_tick", "a tick action"),
    "terminate": ("on_halt", "py_trees' terminate()"),
    "on_halted": ("on_halt", "BehaviorTree.CPP's onHalted()"),
    "substates": ("states", "child states"),
    "children": ("states", "child states"),
    "transitions_out": ("transitions", "outgoing transitions"),
    # a behavior file's top level
    "type": ("kind", "the file's kind"),
    "root": ("tree", "a behavior tree's root"),
    "behavior_tree": ("tree", "a behavior tree"),
    "behaviortree": ("tree", "BehaviorTree.CPP's <BehaviorTree>"),
    "initial_state": ("initial", "the initial state"),
    # tree nodes (py_trees, BehaviorTree.CPP)
    "num_cycles": ("n", "Repeat's num_cycles"),
    "num_success": ("n", "py_trees' num_success"),
    "num_attempts": ("n", "RetryUntilSuccessful's num_attempts"),
    "num_failures": ("n", "py_trees' num_failures"),
    "duration": ("seconds", "a Timeout's duration"),
    "msec": ("seconds", "BehaviorTree.CPP's msec (roombactl counts seconds)"),
    "delay_msec": ("seconds", "BehaviorTree.CPP's delay_msec (roombactl counts seconds)"),
    "policy_name": ("policy", "a parallel's policy"),
    "failure_count": ("failures", "BehaviorTree.CPP's failure_count"),
}

# Another library's key that roombactl writes another way, by the key and, where the
# answer depends on it, its value (ANY: whatever it is): (where it is answered, the
# answer). ``where`` is a key valid in the mapping, or the mapping's node type; the answer
# may name the node type's plain (`sequence`) and reactive (`reactive_sequence`) forms.
ANY = "(any value)"
_MEMORY_TYPES = ("sequence", "selector", "fallback")
OTHER_FORMS: dict[tuple[str, object], tuple[tuple[str, ...], str]] = {
    ("memory", False): (
        (*_MEMORY_TYPES, *(f"reactive_{t}" for t in _MEMORY_TYPES)),
        "py_trees' memory=False is roombactl's type: {reactive}, which starts from its first"
        " child every tick",
    ),
    ("memory", True): (
        (*_MEMORY_TYPES, *(f"reactive_{t}" for t in _MEMORY_TYPES)),
        "py_trees' memory=True is roombactl's type: {plain}, which resumes its RUNNING child",
    ),
    ("success_count", ANY): (
        ("policy",),
        "BehaviorTree.CPP's success_count is roombactl's policy: {{successes: N}}",
    ),
    ("event", ANY): (
        ("when",),
        "roombactl has no events: a transition fires when its when: condition holds",
    ),
    ("trigger", ANY): (
        ("when",),
        "roombactl has no events: a transition fires when its when: condition holds",
    ),
    ("type", "final"): (
        ("final",),
        "sismic's type: final is roombactl's final: success or final: failure",
    ),
    ("type", "parallel"): (
        ("final",),
        "roombactl has no orthogonal (parallel) regions: one chain of states is active; a"
        " state can run a tree whose parallel node ticks several children",
    ),
}

# Another library's node type -> (roombactl's, what the other library calls it); None:
# the answer is not a type but the text given.
OTHER_TYPES: dict[str, tuple[str | None, str]] = {
    "retryuntilsuccessful": ("retry", "BehaviorTree.CPP's RetryUntilSuccessful"),
    "retryuntilsuccesful": ("retry", "BehaviorTree.CPP's RetryUntilSuccessful"),
    "oneshot": ("run_once", "py_trees' OneShot"),
    "keeprunninguntilfailure": (
        "repeat",
        "BehaviorTree.CPP's KeepRunningUntilFailure, with n: -1",
    ),
    "sequencewithmemory": ("sequence", "BehaviorTree.CPP's SequenceWithMemory"),
    "sequencestar": ("sequence", "BehaviorTree.CPP's SequenceStar"),
    "failureissuccess": ("force_success", "py_trees' FailureIsSuccess"),
    "successisfailure": ("force_failure", "py_trees' SuccessIsFailure"),
    "subtree": (None, "a subtree is no type: it is used as {subtree: NAME}"),
}

# Another library's value for a key -> (roombactl's, what the other library calls it),
# by (the key, the value casefolded); None: roombactl has no such value, the text says why.
OTHER_VALUES: dict[tuple[str, str], tuple[str | None, str]] = {
    ("policy", "successonall"): ("all", "py_trees' SuccessOnAll"),
    ("policy", "successonone"): ("one", "py_trees' SuccessOnOne"),
    ("history", "deep"): (None, "roombactl has only shallow history: history: true"),
    ("history", "shallow"): (None, "shallow history is written history: true"),
}


def key_hint(key: str, valid: Collection[str], present: Collection[str] = ()) -> str:
    """The text after "unknown key 'K'": roombactl's name for another library's key, else
    the valid key it most likely misspells, else "" (the caller may list ``valid``).
    ``present``: the keys its mapping has; a misspelling is never taken for one of them
    (`too:` beside `to:`), and another library's name for one says it is written already
    (`guard:` beside `when:`)."""
    ours = OTHER_NAMES.get(key.casefold())
    if ours is not None and ours[0] in valid and ours[0] in present:
        return f" (roombactl's name for {ours[1]} is {ours[0]!r}, written here already)"
    meant = key_meant(key, valid, present)
    if meant is None:
        return ""
    if ours is not None and ours[0] == meant:
        return f" (did you mean {meant!r}? roombactl's name for {ours[1]})"
    return f" (did you mean {meant!r}?)"


def _form(key: str, value: object) -> tuple[tuple[str, ...], str] | None:
    """``OTHER_FORMS``' entry for ``key`` written with ``value``, if any."""
    if isinstance(value, bool | str) and (key, value) in OTHER_FORMS:
        return OTHER_FORMS[(key, value)]
    return OTHER_FORMS.get((key, ANY))


def form_hint(key: str, value: object, valid: Collection[str], node_type: object = None) -> str:
    """The text after "unknown key 'K'" for another library's key that roombactl writes
    another way (see ``OTHER_FORMS``), where it applies; else ""."""
    entry = _form(key, value)
    if entry is None or not any(w in valid or w == node_type for w in entry[0]):
        return ""
    plain = str(node_type).removeprefix("reactive_")
    return f" ({entry[1].format(plain=plain, reactive=f'reactive_{plain}')})"


def form_meant(key: str, value: object, valid: Collection[str]) -> str | None:
    """The valid key ``form_hint`` says to write instead (`when:` for `event:`), if any: a
    required key it names is not reported missing as well."""
    entry = _form(key, value)
    return next((w for w in entry[0] if w in valid), None) if entry is not None else None


def type_hint(written: str, types: Collection[str]) -> str:
    """The text after "unknown node type 'T'" (see ``_other_hint``, ``OTHER_TYPES``)."""
    return _other_hint(OTHER_TYPES.get(written.casefold().replace("_", "")), written, types)


def value_hint(key: str, value: object, accepted: Collection[str]) -> str:
    """The text after a bad value's message (see ``_other_hint``, ``OTHER_VALUES``)."""
    if not isinstance(value, str):
        return ""
    return _other_hint(OTHER_VALUES.get((key, value.casefold())), value, accepted)


def _other_hint(
    ours: tuple[str | None, str] | None, written: str, accepted: Collection[str]
) -> str:
    """The text after a wrong word's message: with ``ours``, the entry for another
    library's word, roombactl's word for it (or why there is none); else the ``accepted``
    word ``written`` most likely misspells (`succes`); else ""."""
    if ours is not None and ours[0] is None:
        return f" ({ours[1]})"
    if ours is not None and ours[0] in accepted:
        return f" (did you mean {ours[0]!r}? roombactl's name for {ours[1]})"
    close = closest(written, accepted)
    return f" (did you mean {close!r}?)" if close is not None else ""


def key_meant(key: str, valid: Collection[str], present: Collection[str] = ()) -> str | None:
    """The valid key the unknown ``key`` most likely means (the one its hint names), or
    None; never one of ``present``, its mapping's keys. A required key it means is not
    reported missing as well: `cond:` for `when:` is one mistake, said once, as the
    unknown key."""
    free = [name for name in valid if name not in present]
    ours = OTHER_NAMES.get(key.casefold())
    if ours is not None and ours[0] in free:
        return ours[0]
    return closest(key, free)
