"""Pure data shared by both kinds of behavior file: expressions, drive commands, robot, sim."""

from __future__ import annotations

from typing import Annotated, Any, ClassVar

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    PlainValidator,
    StrictInt,
    WithJsonSchema,
    model_validator,
)

from ..loader import describe


def _expression(value: Any) -> float | bool | str:
    if isinstance(value, bool | int | float | str):
        return value
    raise ValueError(f"expected a number or an expression, got {describe(value)}")


Expression = Annotated[
    float | bool | str,
    PlainValidator(_expression),
    WithJsonSchema(
        {
            "anyOf": [{"type": "number"}, {"type": "boolean"}, {"type": "string"}],
            "description": "A number, true/false, or an expression such as "
            "'FORWARD_SPEED / (INITIAL_RADIUS_SPIRAL + SPIRAL_FACTOR * t)'.",
        }
    ),
]


def _whole_expression(value: Any) -> int | float | str:
    if isinstance(value, bool):  # (YAML's true is no count, though Python's is 1)
        raise ValueError(f"must be a whole number, got {describe(value)}")
    if isinstance(value, int | float | str):
        return value  # validation evaluates it and checks it is whole and in range
    raise ValueError(f"expected a whole number or an expression, got {describe(value)}")


def _whole_schema(minimum: int) -> WithJsonSchema:
    return WithJsonSchema(
        {
            "anyOf": [{"type": "integer", "minimum": minimum}, {"type": "string"}],
            "description": "A whole number, or an expression over constants such as 'RETRIES + 1'.",
        }
    )


# Counts (repeat's n, parallel's thresholds): a whole number, or an expression over
# constants that validation evaluates per instance, so an include's with: can set it.
Count = Annotated[int | float | str, PlainValidator(_whole_expression), _whole_schema(1)]
Repeats = Annotated[int | float | str, PlainValidator(_whole_expression), _whole_schema(-1)]

Name = Annotated[
    str,
    Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", description="An identifier: letters, digits, _."),
]


def shown_text(value: str) -> str:
    """A name that tables, summaries and plots print as it is: no control or invisible
    characters (an escape sequence could clear or recolour the terminal)."""
    from roombactl.engine.errors import printable

    bad = next((c for c in value if not c.isprintable() and c != " "), None)
    if bad is not None:
        raise ValueError(
            "a name is printed as it is in tables and summaries: it cannot hold control or "
            f"invisible characters (found {printable(bad)})"
        )
    return value


# A free-text name (a behavior's, a world's): any printable text, or an identifier.
ShownName = Annotated[Name | str, AfterValidator(shown_text)]


class Spec(BaseModel):
    """Base of every model: unknown keys are errors, values are never coerced silently."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class Drive(Spec):
    """The velocity command a state or leaf applies every tick it runs."""

    linear: Expression = Field(0, description="Linear speed in m/s (clamped to the robot's max).")
    angular: Expression = Field(
        0, description="Angular speed in rad/s, counter-clockwise positive (clamped)."
    )


HOOK_DRIVE = "drive"  # the one key of a hook that is not a variable
_ASSIGNMENTS = "(assignments)"  # internal key: never a valid name, so never a user's key


def _hook_schema(schema: dict[str, Any], _model: type) -> None:
    """The JSON Schema shows a hook as the user writes it: one mapping of variables,
    plus the optional `drive` command."""
    assignments = schema["properties"].pop(_ASSIGNMENTS)
    ((pattern, value),) = assignments["patternProperties"].items()
    # `drive` matches the name pattern too, and JSON Schema would check it against both.
    schema["patternProperties"] = {f"^(?!{HOOK_DRIVE}$){pattern.lstrip('^')}": value}
    schema["description"] = " ".join(Hook.__doc__.split())


class Hook(Spec):
    """A lifecycle hook of a state or leaf (`on_enter`): variable assignments, evaluated
    in order, then the optional `drive` command, which can read them.

    Written as one mapping, {turn_time: 'uniform(0, 3)', drive: {angular: 0.5}}: the key
    `drive` is the command, every other key a variable."""

    model_config = ConfigDict(json_schema_extra=_hook_schema)
    INTERNAL_KEYS: ClassVar[frozenset[str]] = frozenset({"assignments"})

    assignments: dict[Name, Expression] = Field(
        default_factory=dict,
        alias=_ASSIGNMENTS,
        description="Variables evaluated in order, e.g. "
        "{turn_time: 'uniform(-pi / ANGULAR_SPEED, pi / ANGULAR_SPEED)'}.",
    )
    drive: Drive | None = Field(
        None,
        description="Command set once, after the assignments; it stays until something "
        "else drives.",
    )

    @classmethod
    def split_input(cls, value: Any) -> Any:
        """{name: expr, ..., drive: {...}} -> the model's two fields."""
        if not isinstance(value, dict) or _ASSIGNMENTS in value:
            return value
        out: dict[str, Any] = {_ASSIGNMENTS: {k: v for k, v in value.items() if k != HOOK_DRIVE}}
        if HOOK_DRIVE in value:
            out[HOOK_DRIVE] = value[HOOK_DRIVE]
        return out

    @model_validator(mode="before")
    @classmethod
    def _split(cls, value: Any) -> Any:
        return cls.split_input(value)


class StartPose(Spec):
    x: Expression = Field(3.2, description="Start x in metres.")
    y: Expression = Field(2.4, description="Start y in metres.")
    theta: Expression = Field(0.0, description="Start heading in radians (0 faces +x).")


class Robot(Spec):
    """The simulated robot. Defaults are the lab's Roomba."""

    radius: Expression = Field(0.17, description="Body radius in metres.")
    max_linear_speed: Expression = Field(1.0, description="Linear command limit, m/s.")
    max_angular_speed: Expression = Field(2.0, description="Angular command limit, rad/s.")
    sensors: list[Name] = Field(
        default_factory=lambda: ["bumper"],
        description="Sensors the robot has besides odometry (x, y, theta): bumper, "
        "bumper_left, bumper_right, wall_distance.",
    )
    start: StartPose | Name = Field(
        default_factory=StartPose,
        description="Start pose, or the name of a start pose declared by the world.",
    )


class Sim(Spec):
    dt: Expression = Field(1 / 60, description="Time step in seconds (the lab uses 1/60).")
    duration: Expression = Field(60.0, description="Default run length in seconds.")
    seed: StrictInt = Field(0, description="Default seed of the run's random number generator.")


class BehaviorBase(Spec):
    name: ShownName = Field(description="The behavior's name, shown in summaries and plots.")
    description: str = Field("", description="Free text.")
    constants: dict[Name, Expression] = Field(
        default_factory=dict,
        description="Named numbers or expressions over other constants; "
        "override with --set NAME=VALUE.",
    )
    variables: dict[Name, Expression] = Field(
        default_factory=dict,
        description="Behavior-wide variables with their initial values. Any on_enter may "
        "assign them; variables assigned only in one on_enter are local to it.",
    )
    robot: Robot = Field(
        default_factory=Robot,
        description="The simulated robot: radius, speed limits, sensors, start pose "
        "(defaults: the lab's Roomba).",
    )
    world: Name | str | dict[str, Any] | None = Field(
        None, description="A shipped world's name, a world file path, or an inline world."
    )
    sim: Sim = Field(
        default_factory=Sim, description="Simulation settings: time step, duration, seed."
    )
    ignore: dict[str, str] = Field(
        default_factory=dict,
        description="Static checks to silence, each with the reason: {trap-state: 'why'}.",
    )
    expect: list[dict[str, Any]] | None = Field(
        None,
        description="Expectations about the behavior's runs, checked by `roombactl test` "
        "(see docs/testing.md) and by `roombactl validate` (without running); run ignores them.",
    )
