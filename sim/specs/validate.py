"""Load and check specs: ``*.spec.yaml`` files and ``expect:`` blocks in behavior files.

Specs are checked like behavior files: every mistake at once, each located as
``FILE:LINE:COL: path: message`` with a did-you-mean where one fits; expressions compile
against the behavior they are about (names.spec_scope), so a state, a variable or a
constant that does not exist there is an error here, before anything runs.
"""

from __future__ import annotations

import ast
import dataclasses
import math
import os
from collections.abc import Container, Iterable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

from roombactl.engine.errors import (
    BehaviorFileError,
    Diagnostic,
    UsageError,
    in_reading_order,
    printable,
)
from roombactl.engine.expressions import (
    Expr,
    ExpressionError,
    compile_expr,
    constant_number,
    parse,
    suggest,
)
from roombactl.engine.filecache import FileCache
from roombactl.engine.inputs import NOTHING, InputError, Naming
from roombactl.engine.key_names import key_hint, key_meant
from roombactl.engine.library import BOOL, NUMBER, OPTIONAL_SENSORS
from roombactl.engine.limits import run_length_problem, seed_problem
from roombactl.engine.loader import (
    Loaded,
    PathKey,
    SourceMap,
    Spot,
    describe,
    file_problem,
    format_path,
    load_file,
)
from roombactl.engine.model.common import shown_text

from .collect import discover
from .model import FAULTS, FORMS, Comparison, Expectation, RunSettings, Spec, spec_label
from .names import NAME_FUNCTIONS, spec_scope

SPEC_KEYS = ("behavior", "name", "description", "seeds", "duration", "world", "set", "expect")
SETTING_KEYS = ("seeds", "duration", "world", "set")
EXPECTATION_KEYS = (
    "name",
    "description",
    *FORMS,
    "within",
    "then",
    "expect",
    "for",
    *SETTING_KEYS,
)
MAX_DURATION = 86_400.0  # a day of simulated time per run
MAX_SEEDS = 10_000
_FLIP = {"<": ">", "<=": ">=", ">": "<", ">=": "<=", "==": "==", "!=": "!="}
_OPS = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}


class _Checker:
    def __init__(self, source: SourceMap) -> None:
        self.source = source
        self.errors: list[Diagnostic] = []
        self.prepared: dict[tuple, Any] = {}
        # Who gave the behavior in place of the spec's behavior: (the CLI's --behavior,
        # the API's behavior=), to name it their way; None: the spec's own.
        self.given: Naming | None = None

    def invalid(self, behavior_file: str) -> str:
        given = f" (given with {self.given.of('behavior')})" if self.given else ""
        return f"the behavior file {behavior_file}{given} is invalid"

    def error(
        self,
        path: PathKey,
        message: str,
        *,
        key: bool = False,
        spot: Spot | None = None,
        unread: bool = False,
    ) -> None:
        """A diagnostic at ``path``; ``unread``: about what ``path`` names, whose key the
        spec has but was not read (a given behavior replaces behavior:), so at the file's
        start, as for a spec without that key, not at a value that played no part."""
        if unread:
            line, col = self.source.locate(())
            self.errors.append(Diagnostic(self.source.file, line, col, format_path(path), message))
            return
        self.errors.append(self.source.diagnostic(path, message, key=key, spot=spot))

    def keys(self, data: dict, known: tuple[str, ...], path: PathKey) -> set[str]:
        """Report ``data``'s unknown keys; returns the keys they mean (see key_meant),
        which are then not reported missing too: one mistake, one line."""
        unknown = [name for name in data if name not in known]
        for name in unknown:
            hint = key_hint(name, known, data)
            self.error((*path, name), f"unknown key {name!r}{hint}", key=True)
        return {key for name in unknown if (key := key_meant(str(name), known, data)) is not None}

    def attempt(
        self,
        behavior_file: str,
        settings: RunSettings,
        blame: PathKey,
        why: str,
        *,
        unread: bool = False,
    ):
        """The behavior as these settings run it (cached): a Prepared; the UsageError its
        settings raise (for the caller to locate); or None, its file's own errors recorded,
        and at ``blame`` that ``why`` (``unread``: see ``error``). Where its errors are
        listed, above or below that line, depends on how the two files' names sort
        (in_reading_order, the one sort): hence no direction in the words."""
        from roombactl.sim.api import prepare

        key = (behavior_file, settings.overrides, settings.world)
        if key in self.prepared:
            return self.prepared[key]
        result: Any = None
        try:
            result = prepare(
                behavior_file, overrides=dict(settings.overrides), world=settings.world
            )
        except BehaviorFileError as exc:
            from roombactl.sim.api import STDIN, STDIN_NAME

            name = STDIN_NAME if behavior_file == STDIN else behavior_file
            own = [d for d in exc.diagnostics if d.file == name]
            self.errors.extend(own)
            if len(own) < len(exc.diagnostics) or not own:
                self.errors.extend(d for d in exc.diagnostics if d.file != name)
            if any(d.file != self.source.file for d in exc.diagnostics):
                self.error(blame, f"{why} (see its errors)", unread=unread)
        except UsageError as exc:
            result = exc
        self.prepared[key] = result
        return result

    def prepare(self, behavior_file: str, settings: RunSettings, path: PathKey):
        """The behavior as an expectation's settings run it; None, with errors, if it fails.
        Its world and set were checked where they are written (``_settings``)."""
        # A behavior given in place of the spec's: its key, if any, played no part.
        why, unread = self.invalid(behavior_file), self.given is not None
        result = self.attempt(behavior_file, settings, ("behavior",), why, unread=unread)
        if isinstance(result, UsageError):  # pragma: no cover - the settings were checked
            self.error(path, str(result))
            return None
        return result

    def world_ok(self, behavior_file: str, world: str, path: PathKey) -> bool:
        """Whether the behavior can run in ``world`` (a name or file), else why, at ``path``."""
        result = self.attempt(
            behavior_file, RunSettings(world, 1.0), path, f"the behavior cannot run in {world}"
        )
        if isinstance(result, UsageError):
            self.located(result, "world", path)
        return result is not None and not isinstance(result, UsageError)

    def overrides_ok(
        self, behavior_file: str, settings: RunSettings, path: PathKey, own: Container[str]
    ) -> bool:
        """Whether the behavior takes ``settings.overrides``; if not, each bad one at its name
        in ``path`` (the ``set:`` mapping), not only the first that the engine stops at.
        ``own``: the names written at ``path``; the others are inherited (see ``located``)."""
        result = self.attempt(behavior_file, settings, path, self.invalid(behavior_file))
        if not isinstance(result, UsageError):
            return result is not None
        alone = 0
        for name, value in settings.overrides:
            one = RunSettings(settings.world, 1.0, ((name, value),))
            found = self.attempt(behavior_file, one, path, "")
            if isinstance(found, UsageError):
                alone += 1
                self.located(found, "set", path, own)
        if not alone:  # each is fine alone, not together: each named where it is set
            self.located(result, "set", path, own)
        return False

    def located(
        self, exc: UsageError, input: str, path: PathKey, own: Container[str] | None = None
    ) -> None:
        """The mistakes in a setting (engine.inputs.InputError), each said at the spec's
        own key for it, which names the setting: so the message says only what is wrong.
        An item's (a constant of ``set:``) is at its name (``path``.NAME): at the key when
        the name is wrong, at the value when the value is; an item not in ``own`` (one an
        expectation inherits from its spec's set) is not written there: it is said at
        ``path``, named."""
        bads = exc.problems(input) if isinstance(exc, InputError) else []
        for bad in bads:
            if bad.key is None:
                self.error(path, bad.problem)
            elif own is not None and str(bad.key) not in own:
                self.error(path, f"{bad.key} (from the spec's set): {bad.problem}")
            else:
                self.error((*path, str(bad.key)), bad.problem, key=bad.value is NOTHING)
        if not bads:  # (no other error is expected here: said as it is, at the setting)
            self.error(path, str(exc))

    # -- values -----------------------------------------------------------------------------
    def number(
        self, value: Any, path: PathKey, constants: dict[str, float], *, low: float, high: float
    ) -> float | None:
        try:
            number = constant_number(value, constants, where="here")
        except ExpressionError as exc:
            self.error(path, str(exc), spot=exc.spot)
            return None
        if not (low <= number <= high):
            self.error(path, f"must be between {low:g} and {high:g}, got {number:g}")
            return None
        return number

    def seeds(self, value: Any, path: PathKey) -> tuple[int, ...] | None:
        from roombactl.sim.compare import parse_seeds

        if isinstance(value, bool):
            self.error(path, "expected a seed, a range like 0-19, or a list of seeds")
            return None
        if isinstance(value, int):
            value = [value]
        if isinstance(value, list):
            if not value or not all(isinstance(s, int) and not isinstance(s, bool) for s in value):
                self.error(path, "expected a list of whole numbers >= 0")
                return None
            wrong = next((s for s in value if seed_problem(s)), None)
            if wrong is not None:  # (the range of sim.seed and --seed)
                self.error(path, seed_problem(wrong))
                return None
            seeds = sorted(set(value))
        elif isinstance(value, str):
            try:
                seeds = parse_seeds(value)
            except ValueError as exc:
                self.error(path, str(exc))
                return None
        else:
            self.error(path, "expected a seed, a range like 0-19, or a list of seeds")
            return None
        if len(seeds) > MAX_SEEDS:
            self.error(path, f"at most {MAX_SEEDS} seeds")
            return None
        return tuple(seeds)

    def worlds(self, value: Any, path: PathKey) -> list[str] | None:
        items = value if isinstance(value, list) else [value]
        if not items or not all(isinstance(w, str) and w.strip() for w in items):
            self.error(path, "expected a world name or file, or a list of them")
            return None
        base = Path(self.source.file).parent
        out = []
        for w in items:
            if w.endswith((".yaml", ".yml")) and not os.path.isabs(w):
                w = os.path.relpath(base / w)  # relative to the spec, as the CLI sees it
            out.append(w)
        return out

    def overrides(self, value: Any, path: PathKey) -> tuple[tuple[tuple[str, str], ...], bool]:
        """The overrides whose values have the right type, and whether all do."""
        if not isinstance(value, dict):
            self.error(path, "expected a mapping of constant names to values")
            return (), False
        out = []
        for name, v in value.items():
            if isinstance(v, bool) or not isinstance(v, int | float | str):
                self.error((*path, name), "expected a number or an expression over constants")
                continue
            out.append((str(name), repr(float(v)) if isinstance(v, int | float) else v))
        return tuple(sorted(out)), len(out) == len(value)

    def expr(self, value: Any, path: PathKey, scope, expect: str) -> Expr | None:
        try:
            return compile_expr(value, scope, expect=expect)
        except ExpressionError as exc:
            message = str(exc)
            unknown = message.removeprefix("unknown name ").split(" ")[0].strip("'")
            if not message.startswith("unknown name "):
                pass
            elif unknown == "coverage":
                message = (
                    "coverage is known at an instant only: use at: T with expect: coverage >= F"
                )
            elif "did you mean" not in message and suggest(unknown, ["coverage"]):
                message += " (did you mean 'coverage'? it is known at an instant only: at: T)"
            elif unknown in OPTIONAL_SENSORS:
                message = (
                    f"the behavior never reads {unknown}, so its runs do not compute it; "
                    "a spec can read the sensors its behavior reads"
                )
            spot = exc.spot
            if spot is not None and message != str(exc):  # the spot says the new message
                spot = dataclasses.replace(spot, message=message)
            self.error(path, message, spot=spot)
            return None


def check_spec(path: str, prepared: Any = None) -> list[Diagnostic]:
    """Every mistake in a spec file, or in a behavior file's ``expect:`` block, located;
    nothing runs. ``prepared``: the behavior file already prepared with its own settings
    (sim.api.Prepared), so that it is not validated twice."""
    try:
        load_spec(path, prepared=prepared)
    except BehaviorFileError as exc:
        return list(exc.diagnostics)
    return []


def load_spec(
    path: str,
    *,
    prepared: Any = None,
    behavior: str | None = None,
    naming: Naming = Naming.CLI,
) -> Spec:
    """One spec file, or one behavior file's expect: block. Raises BehaviorFileError.
    ``prepared``: see ``check_spec``. ``behavior``: a behavior file (relative to here)
    checked in place of the spec's own (``test --behavior``, named as ``naming`` says)."""
    from roombactl.sim.api import STDIN, STDIN_NAME, _stdin_path

    # (Its load's problems, duplicate keys and refused tags, with its other mistakes.)
    loaded = (
        load_file(_stdin_path(), name=STDIN_NAME, salvage=True)
        if path == STDIN
        else load_file(path, salvage=True)
    )
    return loaded.checked(lambda: _spec(loaded, path, prepared, behavior, naming))


def _spec(
    loaded: Loaded,
    path: str,
    prepared: Any,
    given: str | None = None,
    naming: Naming = Naming.CLI,
) -> Spec:
    source, data = loaded.source, loaded.data
    checker = _Checker(source)
    if prepared is not None:  # the behavior is this file, as its own settings run it
        checker.prepared[(path, (), None)] = prepared
    if not isinstance(data, dict):
        raise BehaviorFileError(
            [source.diagnostic((), "a spec is a mapping with 'behavior' and 'expect' keys")]
        )
    inline = data.get("kind") in ("fsm", "bt")
    behavior_file: str | None = path
    defaults_data: dict = {}
    meant: set[str] = set()
    if not inline:
        meant = checker.keys(data, SPEC_KEYS, ())
        defaults_data = data
        if given is None:
            behavior_file = _behavior_file(checker, data, path, meant)
    if given is not None:  # (its behavior: key, if any, is not read: this one replaces it)
        behavior_file, checker.given = os.path.relpath(given), naming
    entries = data.get("expect")
    if not isinstance(entries, list) or not entries:
        message = (
            "missing required key 'expect' (a list of expectations)"
            if "expect" not in data
            else "expected a non-empty list of expectations"
        )
        if "expect" in data or "expect" not in meant:
            checker.error(("expect",), message)
        entries = []
    base = None
    if behavior_file is not None:
        base = checker.prepare(behavior_file, RunSettings(None, 1.0), ("behavior",))
    if base is None:  # what does not depend on the behavior is still checked
        defaults = _settings(checker, defaults_data, (), None, None, None)
        for i, entry in enumerate(entries):
            _expectation(checker, entry, ("expect", i), None, None, defaults, 0)
        raise BehaviorFileError(in_reading_order(checker.errors))
    behavior = base.behavior
    assert behavior_file is not None
    defaults = _settings(checker, defaults_data, (), behavior_file, behavior, None)
    spec = Spec(
        file=path,
        behavior_file=behavior_file,
        behavior_name=behavior.name,
        kind=behavior.kind,
        default_world=base.world.name,
        given=given is not None,
    )
    for i, entry in enumerate(entries):
        spec.expectations.extend(
            _expectation(
                checker,
                entry,
                ("expect", i),
                behavior_file,
                behavior,
                defaults,
                len(spec.expectations),
            )
        )
    if checker.errors:
        raise BehaviorFileError(in_reading_order(checker.errors))
    return spec


def _behavior_file(checker: _Checker, data: dict, path: str, meant: Container[str]) -> str | None:
    """The spec's behavior file, relative to here; None, with an error, if there is none
    (the unknown key's when one of ``meant``, what the unknown keys mean, is behavior)."""
    ref = data.get("behavior")
    if "behavior" not in data and "behavior" in meant:
        return None
    if not isinstance(ref, str) or not ref.strip():
        checker.error(
            ("behavior",),
            "missing required key 'behavior' (the behavior file this spec is about)"
            if "behavior" not in data
            else "expected the path of a behavior file",
        )
        return None
    behavior_file = os.path.relpath(Path(path).parent / ref)
    if not Path(behavior_file).is_file():
        problem = file_problem(behavior_file)  # a FIFO, say: reading it would hang
        why = f"{behavior_file} {problem}" if problem else f"no such behavior file: {behavior_file}"
        checker.error(("behavior",), why)
        return None
    return behavior_file


def _settings(checker: _Checker, data: dict, path: PathKey, behavior_file, behavior, parent):
    """(seeds, worlds, duration, overrides) from ``data``, falling back to ``parent``; a
    set adds to the parent's, per constant. A world or a set the behavior cannot run with
    is reported here, where it is written, and replaced by the parent's: what inherits it
    is still checked, and not blamed for it. With no behavior (None: its file is missing
    or invalid), only what does not depend on it is checked: the forms of the values, a
    duration's range when it is a plain number."""
    if parent is None:
        known = behavior is not None
        parent = (
            (behavior.seed,) if known else (),
            [None],
            behavior.duration if known else 1.0,
            (),
        )
    seeds, worlds, duration, overrides = parent
    if "seeds" in data:
        seeds = checker.seeds(data["seeds"], (*path, "seeds")) or seeds
    if "world" in data:
        where = (*path, "world")
        listed = isinstance(data["world"], list)
        given = checker.worlds(data["world"], where) or []
        good = [
            w
            for i, w in enumerate(given)
            if behavior is not None
            and checker.world_ok(behavior_file, w, (*where, i) if listed else where)
        ]
        worlds = good if good and len(good) == len(given) else worlds
    if "set" in data:
        got, typed = checker.overrides(data["set"], (*path, "set"))
        # An expectation's set adds to its spec's, constant by constant (its own value
        # wins): narrowing one constant must not drop the others the spec sets.
        merged = tuple(sorted({**dict(overrides), **dict(got)}.items()))
        fine = behavior is not None and checker.overrides_ok(
            behavior_file, RunSettings(worlds[0], 1.0, merged), (*path, "set"), dict(got)
        )
        if typed and fine:
            overrides = merged
    value = data.get("duration")
    if "duration" in data and (behavior is not None or not isinstance(value, str)):
        # (an expression may name the behavior's constants: it waits for the behavior)
        constants = behavior.constants if behavior is not None else {}
        where = (*path, "duration")
        number = checker.number(value, where, constants, low=1e-3, high=MAX_DURATION)
        if number is not None and behavior is not None:
            problem = run_length_problem(number, behavior.dt)
            if problem:  # (at most MAX_STEPS at the behavior's dt, as --duration)
                checker.error(where, problem)
                number = None
        duration = number if number is not None else duration
    return seeds, worlds, duration, overrides


def _expectation(checker, entry, path, behavior_file, behavior, defaults, first_index):
    source = checker.source
    if not isinstance(entry, dict):
        checker.error(path, "an expectation is a mapping, e.g. {always: not bumper}")
        return []
    meant = checker.keys(entry, EXPECTATION_KEYS, path)
    forms = [f for f in FORMS if f in entry]
    if not forms:
        if not meant & set(FORMS):  # (`nevr:` says it means never)
            checker.error(
                path, "an expectation needs one of: " + ", ".join(FORMS) + " (e.g. always: ...)"
            )
        return []
    if len(forms) > 1:
        checker.error(
            (*path, forms[1]), f"one form per expectation: {forms[0]} and {forms[1]}", key=True
        )
        return []
    form = forms[0]
    for key, owners in (
        ("then", ("after",)),
        ("within", ("eventually", "after")),
        ("expect", ("at",)),
    ):
        if key in entry and form not in owners:
            checker.error(
                (*path, key), f"{key!r} belongs with {' or '.join(owners)}, not {form}", key=True
            )
    for key, owner in (("then", "after"), ("within", "after"), ("expect", "at")):
        if form == owner and key not in entry and key not in meant:
            line, col = source.locate(path)
            checker.errors.append(
                Diagnostic(
                    source.file,
                    line,
                    col,
                    source_path(path, key),
                    f"missing required key {key!r} for {owner}",
                )
            )
    seeds, worlds, duration, overrides = _settings(
        checker, entry, path, behavior_file, behavior, defaults
    )
    name = entry.get("name")
    if name is not None and not isinstance(name, str):
        checker.error((*path, "name"), "expected text")
        name = None
    if name is not None:
        try:
            shown_text(name)
        except ValueError as exc:
            checker.error((*path, "name"), str(exc))
            name = None
    out = []
    formed = False  # some world gave the form: its quantifier is checked with it
    if behavior is None and form == "no_faults":  # (the one form that needs no behavior)
        _faults(checker, entry["no_faults"], path)
    if behavior is None:  # (an invalid behavior: what it needs not is still checked)
        _syntax(checker, entry, path)
    for world in worlds if behavior is not None else []:
        settings = RunSettings(world, float(duration), tuple(overrides))
        prepared = checker.prepare(behavior_file, settings, path)
        if prepared is None:
            continue
        b = prepared.behavior
        exp = _form(checker, entry, path, form, b, settings)
        if exp is None:
            continue
        exp.index = first_index + len(out)
        exp.seeds = tuple(seeds)
        exp.line = source.locate(path)[0]
        exp.path = path
        exp.places = {key: source.locate((*path, key)) for key in EXPRESSION_KEYS if key in entry}
        exp.name = name or exp.text
        if len(worlds) > 1:
            exp.name += f" [{world}]"
        if not formed:  # once: its errors would be the same for every world
            _quantifier(checker, entry, path, exp)
            formed = True
        else:
            exp.quantifier, exp.fraction = out[0].quantifier, out[0].fraction
        out.append(exp)
    if not formed:  # the form has errors: its quantifier's own mistakes are reported too
        _quantifier(checker, entry, path, None)
    return out


# The keys of an expectation that hold an expression (conditions, or numbers of seconds).
EXPRESSION_KEYS = ("always", "never", "eventually", "after", "then", "at", "expect", "within")


def _syntax(checker, entry: dict, path: PathKey) -> None:
    """Each expression of an expectation parsed and whitelist-checked alone, without the
    behavior's names: a spec whose behavior file is invalid still shows its own syntax
    mistakes in the same pass (they showed only once the behavior was mended)."""
    for key in EXPRESSION_KEYS:
        if key in entry and isinstance(entry[key], str):
            try:
                parse(entry[key], NAME_FUNCTIONS)
            except ExpressionError as exc:
                checker.error((*path, key), str(exc), spot=exc.spot)


def source_path(path: PathKey, key: str) -> str:
    return format_path((*path, key))


def _form(checker, entry, path, form, behavior, settings) -> Expectation | None:
    scope = spec_scope(behavior)
    dt = behavior.dt
    constants = {"dt": dt, **behavior.constants}
    exp = Expectation(
        index=0, name="", form=form, text="", path=path, line=0, settings=settings, seeds=()
    )
    value = entry[form]
    if form in ("always", "never", "eventually"):
        exp.condition = checker.expr(value, (*path, form), scope, BOOL)
        if exp.condition is not None and form != "eventually":
            exp.shown = _read_locals(exp.condition, scope)
        exp.text = f"{form} {_text(value)}"
        if "within" in entry and form == "eventually":
            exp.within = checker.number(
                entry["within"], (*path, "within"), constants, low=0, high=settings.duration
            )
            exp.text += f" within {_text(entry['within'])} s"
        ok = exp.condition is not None and ("within" not in entry or exp.within is not None)
    elif form == "after":
        exp.condition = checker.expr(value, (*path, "after"), scope, BOOL)
        exp.then = checker.expr(entry.get("then", True), (*path, "then"), scope, BOOL)
        exp.within = checker.number(
            entry.get("within", 0), (*path, "within"), constants, low=0, high=settings.duration
        )
        then, within = _text(entry.get("then")), _text(entry.get("within"))
        exp.text = f"after {_text(value)}, {then} within {within} s"
        ok = None not in (exp.condition, exp.then, exp.within)
    elif form == "at":
        exp.at = checker.number(value, (*path, "at"), constants, low=dt, high=settings.duration)
        at_scope = spec_scope(behavior, at=True)
        exp.expect = checker.expr(entry.get("expect", True), (*path, "expect"), at_scope, BOOL)
        exp.text = f"at {_text(value)} s: {_text(entry.get('expect'))}"
        if exp.expect is not None:
            exp.comparison = _comparison(exp.expect, at_scope)
            exp.reads_coverage = "coverage" in exp.expect.names
        ok = exp.at is not None and exp.expect is not None
    else:  # no_faults
        exp.faults, ok = _faults(checker, value, path)
        exp.text = "no " + ", ".join(exp.faults)
    for expr in (exp.condition, exp.then):
        if expr is not None and "coverage" in expr.names:  # pragma: no cover - scope lacks it
            checker.error(
                (*path, form), "coverage is known at checkpoints only: use at: T with expect:"
            )
    return exp if ok else None


def _read_locals(expr: Expr, scope) -> tuple[tuple[str, str], ...]:
    """(name, the run loop's local) of each variable, sensor and ``time`` ``expr`` reads,
    by name: what a failure of it shows the values of (none for a lone name: `bumper`
    holds says its value)."""
    if isinstance(expr.tree, ast.Name):
        return ()
    locals_ = {**scope.sensors, **scope.variables, "time": scope.sim_time}
    return tuple((n, locals_[n]) for n in sorted(expr.names) if locals_.get(n))


def _faults(checker: _Checker, value: Any, path: PathKey) -> tuple[tuple[str, ...], bool]:
    """The faults a ``no_faults:`` names, and whether each is known."""
    faults = value if isinstance(value, list) else [value]
    ok = bool(faults)
    for i, fault in enumerate(faults):
        where = (*path, "no_faults", i) if isinstance(value, list) else (*path, "no_faults")
        if fault not in FAULTS:
            checker.error(
                where,
                f"unknown fault {fault!r}{suggest(str(fault), FAULTS)}; known: {', '.join(FAULTS)}",
            )
            ok = False
    if not faults:
        checker.error((*path, "no_faults"), "expected a list of faults: " + ", ".join(FAULTS))
    return tuple(str(f) for f in faults), ok


def _comparison(expr: Expr, scope) -> Comparison | None:
    """``LHS op number`` (or ``number op LHS``): the figure a report shows, the value
    ``for: mean`` averages."""
    tree = expr.tree
    if not (isinstance(tree, ast.Compare) and len(tree.ops) == 1):
        return None
    op = _OPS[type(tree.ops[0])]
    left, right = tree.left, tree.comparators[0]
    if isinstance(right, ast.Constant) and not isinstance(right.value, bool | str):
        side, number, first = left, right.value, True
    elif isinstance(left, ast.Constant) and not isinstance(left.value, bool | str):
        side, number, first, op = right, left.value, False, _FLIP[op]
    else:
        return None
    try:
        lhs = compile_expr(ast.unparse(side), scope, expect=NUMBER)
    except ExpressionError:
        return None
    return Comparison(lhs, op, float(number), first)


def _quantifier(checker, entry, path, exp: Expectation | None) -> None:
    """The ``for:`` of an expectation, set on ``exp``; with None (its form had errors),
    only the value's own mistakes are reported."""
    if "for" not in entry:
        return
    value, where = entry["for"], (*path, "for")
    if value == "all":
        return
    if value == "mean":
        if exp is None:
            return
        if exp.form != "at" or exp.comparison is None:
            checker.error(
                where,
                "mean needs at: T with expect: <number> <op> <number>, e.g. coverage >= 0.6",
            )
            return
        exp.quantifier = "mean"
        return
    if isinstance(value, dict) and set(value) == {"fraction"}:
        f = value["fraction"]
        if (
            isinstance(f, int | float)
            and not isinstance(f, bool)
            and 0 < f <= 1
            and math.isfinite(f)
        ):
            if exp is not None:
                exp.quantifier, exp.fraction = "fraction", float(f)
            return
        checker.error((*where, "fraction"), "fraction must be a number in (0, 1]")
        return
    if isinstance(value, dict):
        for key in value:
            if key != "fraction":
                checker.error(
                    (*where, key),
                    f"unknown key {key!r}{key_hint(str(key), ['fraction'])}",
                    key=True,
                )
        return
    checker.error(
        where,
        f"expected all, mean or {{fraction: F}}, got {describe(value):.40}"
        f"{suggest(str(value), ['all', 'mean'])}",
    )


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return " ".join(str(value).split())


# Per process, made again when a file a spec read changed (the Python API and the pytest
# plugin test a rewritten file in the same process): a session's specs, loaded before they
# run, are the ones its runs in this process use (they were loaded twice).
_specs: FileCache[Spec] = FileCache()


def cached_spec(path: str, behavior: str | None = None, naming: Naming = Naming.CLI) -> Spec:
    """``load_spec(path, behavior=behavior)``, once per process while none of the files it
    read changes. ``naming`` only words an invalid one's errors, which are not kept (the
    cache keeps specs, not what a load raised): one entry for both callers."""
    make = lambda: load_spec(path, behavior=behavior, naming=naming)  # noqa: E731
    return _specs.get((path, behavior), make)


class SpecSet(NamedTuple):
    """What ``load_specs`` found: the valid specs; the diagnostics of each invalid one by
    its label (model.spec_label); the spec file and the behavior given (or None) of each
    label there; and the real path of every file named, by its printable name (as a
    Diagnostic holds it: ``--json`` gives a script the real one)."""

    specs: list[Spec]
    invalid: dict[str, list[Diagnostic]]
    pairs: dict[str, tuple[str, str | None]]
    files: dict[str, str]


def load_specs(
    paths: Iterable[str], behaviors: Sequence[str] = (), naming: Naming = Naming.CLI
) -> SpecSet:
    """Every spec under ``paths`` (each against every one of ``behaviors`` when given, in
    place of its own), and the diagnostics of each one that is invalid (or missing), by its
    label: ``--junit`` gives each its own ``<error>``. An invalid one does not stop the
    others: they are all checked. A behavior is named by its path from here, once however
    it is written (``a.yaml``, ``./a.yaml``): one result per file, and one label for a
    valid and an invalid pair alike. ``naming``: who gave ``behaviors``, as the errors
    name them (``--behavior``, ``behavior=``)."""
    files, missing = discover(paths)
    given = list(dict.fromkeys(os.path.relpath(b) for b in behaviors))
    specs: list[Spec] = []
    errors = {p: [Diagnostic(p, 0, 0, "", "no such file or folder")] for p in missing}
    pairs: dict[str, tuple[str, str | None]] = {p: (p, None) for p in missing}
    for f in files:
        for b in given or [None]:
            try:
                specs.append(cached_spec(f, b, naming))
            except BehaviorFileError as exc:
                label = spec_label(f, b)
                errors.setdefault(label, []).extend(exc.diagnostics)
                pairs[label] = (f, b)
    named = {printable(p): p for p in [*files, *missing, *given]}
    return SpecSet(specs, errors, pairs, named)


__all__ = [
    "check_spec",
    "discover",
    "load_spec",
    "load_specs",
]
