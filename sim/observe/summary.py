"""The run summary: one dict for --json and scripts, and its rich rendering."""

from __future__ import annotations

import math

from roombactl.engine.errors import printable

from ..runner import RunResult
from .caps import NAMES, busiest, names_line


def summarize(result: RunResult) -> dict:
    total = max(result.steps, 1)
    per = [
        {
            "name": name,
            "entries": result.entries[i],
            "time": round(result.occupancy[i] * result.dt, 6),
            "share": round(result.occupancy[i] / total, 6),
        }
        for i, name in enumerate(result.names)
        if result.is_leaf[i]
    ]
    x, y, theta = result.final_pose
    return {
        "behavior": result.behavior,
        "kind": result.kind,
        "file": result.file,
        "world": result.world,
        "seed": result.seed,
        "dt": result.dt,
        "steps": result.steps,
        "sim_time": round(result.sim_time, 6),
        "wall_time": round(result.wall_time, 6),
        "real_time_factor": round(result.real_time_factor, 1)
        if math.isfinite(result.real_time_factor)
        else None,
        "steps_per_second": round(result.steps / result.wall_time) if result.wall_time else None,
        "transitions": result.transitions,
        "bumps": result.bumps,
        "distance": round(result.distance, 6),
        "final_pose": {"x": x, "y": y, "theta": theta, "heading_deg": heading_degrees(theta)},
        "interrupted": result.interrupted,
        **(
            {
                "finished": {
                    "state": result.finished,
                    "outcome": result.outcome,
                    "time": round(result.finished_time or 0.0, 6),
                }
            }
            if result.finished is not None
            else {}
        ),
        "states" if result.kind == "fsm" else "leaves": per,
        **result.extras,
    }


def simulated(summary: dict) -> str:
    """``60.00 s in 3600 steps (dt = 0.0166667 s)``."""
    from ..compare import counted

    steps = counted(summary["steps"], "step")
    return f"{summary['sim_time']:.2f} s in {steps} (dt = {summary['dt']:.6g} s)"


def heading_degrees(theta: float) -> float:
    """A heading in radians (unwrapped: it counts every turn) as degrees in (-180, 180]."""
    degrees = math.degrees(math.remainder(theta, math.tau))
    return 180.0 if degrees == -180.0 else degrees


def format_pose(x: float, y: float, theta: float) -> str:
    """``x = 3.170, y = 2.054, θ = -114.7° (net +7.68 turns)``: the heading wrapped, in
    degrees; the turns (counter-clockwise positive) said apart when there are any."""
    degrees = heading_degrees(theta)
    if round(degrees, 1) == 0:  # (a heading a hair below zero is 0.0°, not -0.0°)
        degrees = 0.0
    text = f"x = {x:.3f}, y = {y:.3f}, θ = {degrees:.1f}°"
    turns = theta / math.tau
    if abs(turns) >= 0.995:  # a whole turn or more: where it points hides how it got there
        text += f" (net {turns:+.2f} turns)"
    return text


def finished_row(finished: dict) -> tuple[str, str]:
    """``finished  in Dock at t = 312.42 s (success)``: the run ended in a final state."""
    state, outcome, time = finished["state"], finished["outcome"], finished["time"]
    return "finished", f"in {state} at t = {time:.2f} s ({outcome})"


def render_summary(summary: dict):
    """A rich renderable: headline figures, then time and entries per state or leaf."""
    from rich import box
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    head = Table.grid(padding=(0, 2))
    head.add_column(style="bold cyan", justify="right")
    head.add_column()
    rtf = summary["real_time_factor"]
    pose = summary["final_pose"]
    rows = [
        ("behavior", f"{summary['behavior']} ({summary['kind']}, {summary['file']})"),
        ("world", f"{summary['world']}, seed {summary['seed']}"),
        ("simulated", simulated(summary)),
        (
            "wall time",
            f"{summary['wall_time']:.3f} s" + (f", {rtf:,.0f}× real time" if rtf else ""),
        ),
        ("transitions", str(summary["transitions"])),
        ("bumps", str(summary["bumps"])),
        ("distance", f"{summary['distance']:.2f} m"),
        ("final pose", format_pose(pose["x"], pose["y"], pose["theta"])),
    ]
    if "coverage" in summary:
        cov = summary["coverage"]
        at = [
            f"{v:.1f} % at {k} s"
            for k, v in (cov.get("checkpoints") or {}).items()
            if v is not None
        ]
        cell = f"{100 * cov['cell']:g} cm cells" if "cell" in cov else ""
        rows.append(("coverage", f"{cov['percent']:.1f} %" + (f" ({cell})" if cell else "")))
        if at:
            rows.append(("", ", ".join(at)))
    finished = summary.get("finished")
    if finished:
        rows.append(finished_row(finished))
    if summary["interrupted"]:
        rows.append(("interrupted", "yes: summary so far"))
    for key, value in rows:
        # Names from files are text, never markup, and escaped as diagnostics escape them
        # (a file name's ESC or U+202E would reach the terminal raw).
        head.add_row(key, Text(printable(value)))
    key = "states" if summary["kind"] == "fsm" else "leaves"
    table = Table(box=box.SIMPLE_HEAD, header_style="bold")
    table.add_column("state" if key == "states" else "leaf")
    table.add_column("entries", justify="right")
    table.add_column("time (s)", justify="right")
    table.add_column("share", justify="right")
    for item in table_items(summary[key]):
        table.add_row(
            Text(item["name"], style="dim" if item.get("rest") else ""),
            str(item["entries"]),
            f"{item['time']:.2f}",
            f"{100 * item['share']:.1f} %",
        )
    parts = [head, table]
    for _, message in warning_lines(summary.get("diagnostics") or [], key):
        parts.append(Text(f"⚠ {message}", style="yellow"))
    return Group(*parts)


def table_items(items: list[dict]) -> list[dict]:
    """The rows of a summary's table: every state or leaf, or past caps.ROWS the busiest
    (in the file's order) and one row (``rest``: True) summing the others."""
    shown, rest = busiest(items, lambda item: item["time"])
    if not rest:
        return shown
    return [
        *shown,
        {
            "name": f"… {len(rest):,} more (--json lists all)",
            "entries": sum(item["entries"] for item in rest),
            "time": sum(item["time"] for item in rest),
            "share": sum(item["share"] for item in rest),
            "rest": True,
        },
    ]


def located_lines(diagnostics: list[dict], key: str) -> list[str]:
    """The run's diagnostics as one line each, for standard error: located at their state
    or leaf in the YAML (``FILE:LINE:COL: warning: PATH: message [check]``) when it is
    known, never-entered ones folded as ``warning_lines`` folds them."""
    shown = {d["message"]: d for d in diagnostics}
    lines = []
    for check, message in warning_lines(diagnostics, key):
        found = shown.get(message, {})
        lines.append(found.get("located") or f"warning: {message} [{check}]")
    return lines


def warning_lines(diagnostics: list[dict], key: str) -> list[tuple[str, str]]:
    """(check, message) of each diagnostic to show, never-entered ones folded into one line
    when there are more than caps.NAMES of them (``key``: "states" or "leaves")."""
    never = [d for d in diagnostics if d["check"] == "never-entered"]
    if len(never) <= NAMES:
        return [(d["check"], d["message"]) for d in diagnostics]
    names = names_line([d["name"] for d in never])
    folded = f"never entered: {len(never):,} {key} (in {never[0]['end']:g} s): {names}"
    kept = [(d["check"], d["message"]) for d in diagnostics if d["check"] != "never-entered"]
    return [*kept, ("never-entered", folded)]
