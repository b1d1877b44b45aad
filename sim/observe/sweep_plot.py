"""Pictures of a parameter sweep: mean coverage against one varied constant (a line with
the min–max band over the seeds), or against two (a heat map); the best point marked."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .palette import PALETTE
from .plot import DPI, literal_text, picture_format, save


def draw_sweep(
    names: Sequence[str],
    values: Sequence[dict[str, float]],
    stats: Sequence[dict],
    output: str,
    *,
    best: int | None = None,
    title: str = "",
    ylabel: str = "coverage (%)",
) -> str:
    """``values[i]`` are the varied constants at point ``i`` (grid order, the first name
    changing slowest) and ``stats[i]`` its ``mean``/``min``/``max``."""
    if picture_format(output) is None:  # (before drawing)
        raise ValueError("the output file must end in .png or .svg")
    if len(names) not in (1, 2):
        raise ValueError("a sweep plot shows one or two varied constants")
    with literal_text():  # constant names and the title come from files
        fig = sweep_figure(names, values, stats, best=best, title=title, ylabel=ylabel)
    return save(fig, output)  # atomic: never half a picture


def sweep_figure(
    names: Sequence[str],
    values: Sequence[dict[str, float]],
    stats: Sequence[dict],
    *,
    best: int | None,
    title: str,
    ylabel: str,
):
    """The ``Figure`` that draw_sweep writes (build it inside ``literal_text``)."""
    from matplotlib.figure import Figure

    # A Figure of its own (no pyplot state), written whole or not at all.
    fig = Figure(figsize=(8.0, 5.0), dpi=DPI, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    mean = np.array([np.nan if s["mean"] is None else s["mean"] for s in stats], dtype=float)
    if len(names) == 1:
        _line(ax, names[0], values, stats, mean, best, ylabel)
    else:
        _heat(fig, ax, names, values, mean, best, ylabel)
    ax.set_title(title, fontsize=11)
    return fig


def _line(ax, name, values, stats, mean, best, ylabel) -> None:
    xs = np.array([v[name] for v in values], dtype=float)
    lo = np.array([np.nan if s["min"] is None else s["min"] for s in stats], dtype=float)
    hi = np.array([np.nan if s["max"] is None else s["max"] for s in stats], dtype=float)
    order = np.argsort(xs, kind="stable")
    color = PALETTE[0]
    ax.fill_between(xs[order], lo[order], hi[order], color=color, alpha=0.2, lw=0,
                    label="min–max over the seeds")  # fmt: skip
    ax.plot(xs[order], mean[order], color=color, lw=2, marker="o", ms=4, label="mean")
    if best is not None:
        ax.plot([xs[best]], [mean[best]], marker="*", ms=16, color=PALETTE[1], ls="none",
                label=f"best: {name} = {xs[best]:g}")  # fmt: skip
    ax.set_xlabel(name)
    ax.set_ylabel(ylabel)
    ax.set_ylim(0, 100)
    ax.grid(True, color="#dddddd", lw=0.5)
    ax.legend(loc="best", frameon=False)


def _heat(fig, ax, names, values, mean, best, ylabel) -> None:
    xs = list(dict.fromkeys(v[names[0]] for v in values))
    ys = list(dict.fromkeys(v[names[1]] for v in values))
    grid = np.full((len(ys), len(xs)), np.nan)
    for v, m in zip(values, mean, strict=True):
        grid[ys.index(v[names[1]]), xs.index(v[names[0]])] = m
    image = ax.imshow(grid, origin="lower", cmap="viridis", vmin=0, vmax=100, aspect="auto")
    fig.colorbar(image, ax=ax, label=f"mean {ylabel}")
    ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
    ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    if grid.size <= 144:  # small enough to read every figure
        for j in range(len(ys)):
            for i in range(len(xs)):
                if not np.isnan(grid[j, i]):
                    color = "black" if grid[j, i] > 60 else "white"
                    ax.text(i, j, f"{grid[j, i]:.1f}", ha="center", va="center", fontsize=8,
                            color=color)  # fmt: skip
    if best is not None:
        i, j = xs.index(values[best][names[0]]), ys.index(values[best][names[1]])
        from matplotlib.patches import Rectangle

        box = Rectangle((i - 0.5, j - 0.5), 1, 1, fill=False, lw=2.5, edgecolor=PALETTE[1])
        ax.add_patch(box)
