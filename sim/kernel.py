"""The simulator's step as source lines: clamp the command, move with exact unicycle arc
integration, then let the world push the robot out of walls and set the bumper."""

from __future__ import annotations


def clamp_lines(vmax: float, wmax: float) -> list[str]:
    """Commands are clamped to +-max speeds (the command itself is kept as is)."""
    return [_clamp("vc", "v", vmax, "linear"), _clamp("wc", "w", wmax, "angular")]


def _clamp(out: str, name: str, limit: float, which: str) -> str:
    m = repr(limit)
    # nan fails every comparison: it lands in the last branch, which reports it.
    return (
        f"{out} = {name} if -{m} <= {name} <= {m} else ({m} if {name} > {m} else "
        f"(-{m} if {name} < -{m} else fn_nan({which!r})))"
    )


def not_a_number(which: str) -> float:
    """Bound as ``fn_nan``: a command that is not a number stops the run, located."""
    raise ValueError(f"the {which} speed command is not a number (nan)")


def move_lines(dt: float) -> list[str]:
    """Unicycle kinematics with exact arc integration, written exactly as specified:
    |w| < 1e-3: x += v*dt*cos(th + w*dt/2); else x += (2v/w)*cos(th + w*dt/2)*sin(w*dt/2);
    then th += w*dt. The operation order is fixed so that traces are bit-reproducible."""
    d = repr(dt)
    return [
        f"hw = wc * {d} / 2",
        "if -0.001 < wc < 0.001:",
        f"    x += vc * {d} * fn_cos(theta + hw)",
        f"    y += vc * {d} * fn_sin(theta + hw)",
        "else:",
        "    sh = fn_sin(hw)",
        "    f2 = 2 * vc / wc",
        "    x += f2 * fn_cos(theta + hw) * sh",
        "    y += f2 * fn_sin(theta + hw) * sh",
        f"theta += wc * {d}",
    ]
