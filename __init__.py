"""roombactl: a declarative behavior engine for mobile robots.

FSMs and behavior trees written in YAML are validated, compiled into one specialised loop,
and run on a built-in kinematic Roomba simulator. The repository's folders map onto this one
import package: ``roombactl.engine`` (load, validate, compile; never imports the simulator),
``roombactl.sim`` (the simulator, the runner that composes the two, and observers) and
``roombactl.cli`` (the command line).
"""

from __future__ import annotations

from importlib import metadata as _metadata

try:
    # The version lives in pyproject.toml only; an installed package reads it back.
    __version__: str = _metadata.version("roombactl")
except _metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+source"

__all__ = ["__version__"]
