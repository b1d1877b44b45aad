"""roombactl: a declarative behavior engine for mobile robots.

FSMs and behavior trees written in YAML are validated, compiled into one specialised loop,
and run on a built-in kinematic Roomba simulator. The repository's folders map onto this one
import package: ``roombactl.engine`` (load, validate, compile; never imports the simulator),
``roombactl.sim`` (the simulator, the runner that composes the two, and observers) and
``roombactl.cli`` (the command line).
"""

from __future__ import annotations

__all__ = ["__version__"]


def __getattr__(name: str):
    # The version lives in pyproject.toml only; an installed package reads it back, on
    # first use: importlib.metadata costs about 0.1-0.3 s, which every command would pay
    # at start-up (and a Ctrl-C there would be Python's, with a traceback).
    if name == "__version__":
        from importlib import metadata

        try:
            version = metadata.version("roombactl")
        except metadata.PackageNotFoundError:  # a source tree that is not installed
            version = "0+source"
        globals()["__version__"] = version
        return version
    raise AttributeError(f"module 'roombactl' has no attribute {name!r}")
