"""Pure data shared by both kinds of behavior file: expressions, drive commands, robot, sim."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, PlainValidator, StrictInt, WithJsonSchema


def _expression(value: Any) -> float | bool | str:
    if isinstance(value, bool | int | float | str):
        return value
    raise ValueError(f"expected a number or an expression, got {_type_name(value)}")


def _type_name(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    return {dict: "a mapping", list: "a list"}.get(type(value), type(value).__name__)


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

Name = Annotated[
    str,
    Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", description="An identifier: letters, digits, _."),
]


class Spec(BaseModel):
    """Base of every model: unknown keys are errors, values are never coerced silently."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class Drive(Spec):
    """The velocity command a state or leaf applies every tick it runs."""

    linear: Expression = Field(0.0, description="Linear speed in m/s (clamped to the robot's max).")
    angular: Expression = Field(
        0.0, description="Angular speed in rad/s, counter-clockwise positive (clamped)."
    )


Assignments = Annotated[
    dict[Name, Expression],
    Field(
        description="Variables evaluated in order when the state or leaf is entered, "
        "e.g. {turn_time: 'uniform(-pi / ANGULAR_SPEED, pi / ANGULAR_SPEED)'}."
    ),
]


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
    name: Name | str = Field(description="The behavior's name, shown in summaries and plots.")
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
        "(see docs/testing.md); validate and run ignore them.",
    )
