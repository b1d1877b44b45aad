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
