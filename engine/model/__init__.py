"""Pure data: the pydantic models of behavior files. No behavior lives here.

The tree nodes' models belong to their kinds in ``engine.nodes``, imported last so that
``BtSpec`` is complete whoever imports first.
"""

from .bt import BtSpec
from .common import Drive, Hook, Robot, Sim, StartPose
from .fsm import FsmSpec, State, Transition

BehaviorSpec = FsmSpec | BtSpec
MODELS = {"fsm": FsmSpec, "bt": BtSpec}

__all__ = [
    "MODELS",
    "BehaviorSpec",
    "BtSpec",
    "Drive",
    "FsmSpec",
    "Hook",
    "Robot",
    "Sim",
    "StartPose",
    "State",
    "Transition",
]

from .. import nodes as _nodes  # noqa: E402, F401 - completes BtSpec (see engine.nodes)
