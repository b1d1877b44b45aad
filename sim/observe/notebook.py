"""What notebooks show of results: short reprs and HTML tables (``_repr_html_``)."""

from __future__ import annotations

import html
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..runner import RunResult

__all__ = ["rich_html", "run_html", "run_repr", "run_text", "show_figures_inline"]


def run_repr(result: RunResult) -> str:
    """One line: what ran, where, for how long, and the headline figures."""
    parts = [
        f"{result.behavior} ({result.kind})",
        f"world {result.world}",
        f"seed {result.seed}",
        f"{result.sim_time:g} s",
        f"{result.bumps} bump{'' if result.bumps == 1 else 's'}",
        f"{result.distance:.2f} m",
    ]
    coverage = result.extras.get("coverage")
    if coverage:
        parts.append(f"coverage {coverage['percent']:.1f} %")
    faults = result.extras.get("diagnostics")
    if faults:
        parts.append(f"{len(faults)} faults")
    if result.interrupted:
        parts.append("interrupted")
    return f"<RunResult {', '.join(parts)}>"


def run_text(result: RunResult) -> str:
    """The summary ``roombactl run`` prints (figures, faults, shares), as plain text with
    no trailing spaces."""
    import io

    from .summary import render_summary, summarize
    from .terminal import print_rich

    buffer = io.StringIO()
    print_rich(render_summary(summarize(result)), buffer)
    return buffer.getvalue().rstrip("\n")


def run_html(result: RunResult) -> str:
    """The summary ``roombactl run`` prints, as an HTML table."""
    from roombactl.engine.errors import printable

    from .summary import simulated, summarize, table_items, warning_lines

    s = summarize(result)
    esc = html.escape
    x, y, theta = result.final_pose
    head = [
        ("behavior", f"{s['behavior']} ({s['kind']}, {s['file']})"),
        ("world", f"{s['world']}, seed {s['seed']}"),
        ("simulated", simulated(s)),
        ("transitions", str(s["transitions"])),
        ("bumps", str(s["bumps"])),
        ("distance", f"{s['distance']:.2f} m"),
        ("final pose", f"x = {x:.3f}, y = {y:.3f}, θ = {theta:.3f}"),
    ]
    if "coverage" in s:
        head.append(("coverage", f"{s['coverage']['percent']:.1f} %"))
    out = ['<table class="roombactl-summary">']
    row = "<tr><th style='text-align:right'>{}</th><td>{}</td></tr>"
    out += [row.format(esc(k), esc(printable(v))) for k, v in head]  # as the terminal's
    out.append("</table>")
    key = "states" if s["kind"] == "fsm" else "leaves"
    out.append('<table class="roombactl-shares">')
    out.append(
        f"<tr><th>{'state' if key == 'states' else 'leaf'}</th><th>entries</th>"
        "<th>time (s)</th><th>share</th></tr>"
    )
    for item in table_items(s[key]):
        out.append(
            f"<tr><td>{esc(item['name'])}</td><td style='text-align:right'>{item['entries']}</td>"
            f"<td style='text-align:right'>{item['time']:.2f}</td>"
            f"<td style='text-align:right'>{100 * item['share']:.1f} %</td></tr>"
        )
    out.append("</table>")
    for _, message in warning_lines(s.get("diagnostics") or [], key):
        out.append(f"<p>⚠ {esc(message)}</p>")
    return "\n".join(out)


def rich_html(renderable: Any, width: int = 120) -> str:
    """A rich renderable (a table) as self-contained HTML."""
    import io

    from rich.console import Console

    console = Console(
        record=True, width=width, file=io.StringIO(), force_terminal=False, force_jupyter=False
    )
    console.print(renderable)
    return console.export_html(inline_styles=True, code_format="<pre>{code}</pre>")


def show_figures_inline() -> None:
    """Inside IPython or Jupyter, make matplotlib Figures display as PNG when they are a
    cell's value, whatever the backend (roombactl draws without pyplot's help)."""
    import sys

    if "IPython" not in sys.modules:
        return
    from IPython import get_ipython

    shell = get_ipython()
    formatters = getattr(getattr(shell, "display_formatter", None), "formatters", None)
    if not formatters or "image/png" not in formatters:
        return
    from matplotlib.figure import Figure

    png = formatters["image/png"]
    if Figure not in png.type_printers:  # matplotlib's inline backend may have one already
        png.for_type(Figure, _figure_png)


def _figure_png(fig: Any) -> bytes:
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", bbox_inches="tight")
    return buffer.getvalue()
