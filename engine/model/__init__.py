"""Pure data: the pydantic models of behavior files. No behavior lives here."""

from .bt import (
    ActionLeaf,
    BtSpec,
    Composite,
    ConditionLeaf,
    Decorator,
    InlineAction,
    InlineCondition,
    Repeat,
    Timeout,
)
from .common import Drive, Hook, Robot, Sim, StartPose
from .fsm import FsmSpec, State, Transition

BehaviorSpec = FsmSpec | BtSpec
MODELS = {"fsm": FsmSpec, "bt": BtSpec}

__all__ = [
    "MODELS",
    "ActionLeaf",
    "BehaviorSpec",
    "BtSpec",
    "Composite",
    "ConditionLeaf",
    "Decorator",
    "Drive",
    "FsmSpec",
    "Hook",
    "InlineAction",
    "InlineCondition",
    "Repeat",
    "Robot",
    "Sim",
    "StartPose",
    "State",
    "Timeout",
    "Transition",
]
