"""The simulator's step as source lines: clamp the command, move with exact unicycle arc
integration, then let the world push the robot out of walls and set the bumper."""

from __future__ import annotations


def clamp_lines(vmax: float, wmax: float) -> list[str]:
    """Commands are clamped to +-max speeds (the command itself is kept as is)."""
    v, w = repr(vmax), repr(wmax)
    return [
        f"vc = v if -{v} <= v <= {v} else ({v} if v > {v} else -{v})",
        f"wc = w if -{w} <= w <= {w} else ({w} if w > {w} else -{w})",
    ]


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
