"""Texts from files (behavior, world, state and constant names, titles) are drawn as
written: a ``$`` or a backslash in them is no matplotlib mathtext (it was a traceback or
a mangled title)."""

from __future__ import annotations

import pytest
from roombactl.sim.api import plot_data, prepare
from roombactl.sim.observe import plot as plotting
from roombactl.sim.observe.sweep_plot import draw_sweep

NAMES = ["$x^$", r"\frac{a}{b}", "$5 and $"]


def texts(fig) -> list[str]:
    from matplotlib.text import Text

    return [t.get_text() for t in fig.findobj(Text)]


def math_texts(fig) -> list[str]:
    """Texts with a ``$`` that matplotlib would still read as mathtext."""
    from matplotlib.text import Text

    return [t.get_text() for t in fig.findobj(Text) if "$" in t.get_text() and t.get_parse_math()]


def behavior(write, name: str) -> str:
    return write(f"""\
        kind: fsm
        name: '{name}'
        initial: A
        states:
          A: {{drive: {{linear: 0.3, angular: 0}}, transitions: [{{when: t > 1, to: B}}]}}
          B: {{drive: {{linear: 0.3, angular: 0.5}}}}
        """)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("kind", plotting.KINDS)
def test_a_behavior_name_is_drawn_literally(write, tmp_path, name, kind):
    data = plot_data(prepare(behavior(write, name)), duration=3, seed=0, track_first=True)
    fig = plotting.render(kind, data)
    assert any(name in text for text in texts(fig))
    assert math_texts(fig) == []
    out = tmp_path / "p.png"
    assert plotting.draw(kind, data, str(out)) == str(out)  # was a ValueError from mathtext
    assert out.stat().st_size > 0


@pytest.mark.parametrize("name", NAMES)
def test_compare_legend_and_title_are_literal(tmp_path, name):
    curve = {"runs": 1, "mean": [0, 5, 9], "min": [0, 5, 9], "max": [0, 5, 9]}
    fig = plotting.compare_figure({name: curve}, title=f"world {name}")
    assert f"{name} (mean of 1)" in texts(fig)
    assert fig.axes[0].get_title() == f"world {name}"
    assert math_texts(fig) == []
    plotting.draw_compare({name: curve}, str(tmp_path / "c.svg"), title=f"world {name}")


@pytest.mark.parametrize("name", NAMES)
def test_sweep_axes_and_title_are_literal(tmp_path, name):
    stats = [{"mean": 10.0, "min": 5.0, "max": 15.0}, {"mean": 20.0, "min": 15.0, "max": 25.0}]
    out = tmp_path / "s.png"
    draw_sweep([name], [{name: 1.0}, {name: 2.0}], stats, str(out), best=1, title=name)
    grid = [{name: a, "B$": b} for a in (1.0, 2.0) for b in (1.0, 2.0)]
    draw_sweep([name, "B$"], grid, stats * 2, str(tmp_path / "h.png"), best=0, title=name)
    from roombactl.sim.observe.sweep_plot import sweep_figure

    with plotting.literal_text():
        fig = sweep_figure([name], grid[::2], stats, best=1, title=name, ylabel="coverage (%)")
    assert fig.axes[0].get_xlabel() == name and fig.axes[0].get_title() == name
    assert f"best: {name} = 2" in texts(fig)
    assert math_texts(fig) == []


def test_a_world_label_is_literal(tmp_path):
    world = tmp_path / "w.yaml"
    world.write_text(
        "kind: world\nname: 'room $x^$'\nroom: {width: 6.4, height: 4.8}\n"
        "labels: [{text: 'sofa $x^$', at: [1, 1]}]\n",
        encoding="utf-8",
    )
    data = plot_data(prepare("behaviors/fsm.yaml", world=str(world)), duration=2, seed=0)
    fig = plotting.render("path", data)
    assert "sofa $x^$" in texts(fig) and math_texts(fig) == []
    plotting.draw("path", data, str(tmp_path / "w.png"))
