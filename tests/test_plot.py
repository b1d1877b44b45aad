"""Pictures: files written with the right type and size, and a path picture of a known
run has trajectory pixels where the robot went (and none where it did not)."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim.api import plot_data, plot_data_from_trace, prepare
from roombactl.sim.observe import plot as plotting
from roombactl.sim.observe.palette import OKABE_ITO, PALETTE, state_colors, unique_names


def invoke(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def png_size(path) -> tuple[int, int]:
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG file"
    return struct.unpack(">II", head[16:24])


def hex_rgb(color: str) -> np.ndarray:
    return np.array([int(color[i : i + 2], 16) for i in (1, 3, 5)], dtype=float) / 255


def known_run(duration=3.0, window=None, kind="path"):
    prepared = prepare("behaviors/fsm.yaml")
    return plot_data(
        prepared,
        duration=duration,
        seed=0,
        window=window,
        track_first=kind == "coverage",
    )


@pytest.mark.parametrize("kind", plotting.KINDS)
def test_cli_writes_pngs_of_the_documented_size(tmp_path, kind):
    out = tmp_path / f"{kind}.png"
    result = invoke(
        "plot", "behaviors/fsm.yaml", "--duration", "30", "--kind", kind, "-o", str(out)
    )
    assert result.exit_code == 0, result.output
    assert result.output.strip() == str(out)
    width, height = png_size(out)
    data = known_run(30, kind=kind)
    w_in, h_in = plotting.figure_size(kind, data)
    assert (width, height) == (round(w_in * plotting.DPI), round(h_in * plotting.DPI))


def test_svg_output(tmp_path):
    out = tmp_path / "run.svg"
    result = invoke("plot", "behaviors/bt.yaml", "--duration", "10", "-o", str(out))
    assert result.exit_code == 0
    text = out.read_text(encoding="utf-8")
    assert "<svg" in text[:1000] and "</svg>" in text[-100:]


def test_path_picture_has_trajectory_pixels_where_the_robot_went(tmp_path):
    # The first 3 s of the lab FSM: MoveForward from (3.2, 2.4) along +x at 0.5 m/s.
    data = known_run(3.0)
    assert data.names[data.active[0]] == "MoveForward"
    fig = plotting.render("path", data)
    out = tmp_path / "path.png"
    fig.savefig(out, dpi=plotting.DPI)
    ax = fig.axes[0]
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt

    pixels = mpimg.imread(out)[:, :, :3]
    height = pixels.shape[0]

    def colour_at(x, y):
        px, py = ax.transData.transform((x, y))
        return pixels[round(height - py), round(px)]

    blue = hex_rgb(state_colors(data.names)["MoveForward"])
    assert blue.tolist() == hex_rgb(OKABE_ITO[0]).tolist()
    for x in (3.6, 3.9, 4.2):  # on the way (clear of the start and end robot outlines)
        assert np.abs(colour_at(x, 2.4) - blue).max() < 0.1, x
    for x, y in ((1.25, 1.35), (3.9, 3.55), (5.55, 1.2)):  # where it never went: bare floor
        assert np.abs(colour_at(x, y) - blue).max() > 0.3
        assert np.abs(colour_at(x, y) - hex_rgb("#f7f7f7")).max() < 0.05
    plt.close(fig)


def test_window_draws_only_that_span(tmp_path):
    data = known_run(30.0, window=(3.1, 20.0))
    k0, k1 = data.span()
    assert (k0, k1) == (186, 1200)
    assert {data.names[a] for a in data.active[k0:k1]} == {"MoveInSpiral"}
    fig = plotting.render("path", data)
    fig.savefig(tmp_path / "w.png", dpi=plotting.DPI)
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert legend[0] == "MoveInSpiral"  # MoveForward ends at 3 s: outside the window
    assert not any(t.startswith("MoveForward") for t in legend)
    assert "window 3.1–20 s" in fig.axes[0].get_title()
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_without_a_duration_the_run_ends_with_the_window(tmp_path):
    out = tmp_path / "late.png"
    result = invoke("plot", "behaviors/fsm.yaml", "--window", "70:80", "-o", str(out))
    assert result.exit_code == 0
    assert png_size(out)[0] > 0
    data = plot_data(prepare("behaviors/fsm.yaml"), window=(70.0, 80.0))
    assert data.duration == 80.0  # past the file's 60 s, and the title's figures are at 80 s
    assert data.span() == (4200, 4800)


def test_world_with_obstacles_and_bumps_are_drawn(tmp_path):
    prepared = prepare("behaviors/fsm.yaml", world="furnished-lab")
    data = plot_data(prepared, duration=60, seed=1)
    fig = plotting.render("path", data)
    ax = fig.axes[0]
    # the room outline, its floor and one patch per obstacle
    assert len(ax.patches) >= len(prepared.world.obstacles) + 2
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any(t.startswith("bump (") for t in legend)
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_same_state_same_colour_in_fsm_and_bt_pictures():
    fsm = state_colors(known_run(1.0).names)
    bt = known_bt_colors()
    assert fsm["MoveInSpiral"] == bt["root/node1/MoveInSpiral"]
    assert fsm["GoBack"] == bt["root/node2/GoBack"]


def known_bt_colors():
    data = plot_data(prepare("behaviors/bt.yaml"), duration=1, seed=0)
    return state_colors(data.names, data.is_leaf)


def test_coverage_and_timeline_figures(tmp_path):
    data = known_run(40.0, kind="coverage")
    assert data.first is not None and (data.first >= 0).any()
    fig = plotting.render("coverage", data)
    assert len(fig.axes) >= 2  # heat map (+ colour bar) and the curve
    import matplotlib.pyplot as plt

    plt.close(fig)
    timeline = plotting.render("timeline", known_run(40.0))
    labels = [t.get_text() for t in timeline.axes[0].get_yticklabels()]
    assert labels[:4] == ["MoveForward", "MoveInSpiral", "GoBack", "Rotate"]
    assert labels[-1].startswith("bumps (")
    plt.close(timeline)


def test_plot_usage_errors(tmp_path):
    for args in (
        ["--window", "5"],
        ["--window", "9:3"],
        ["--window", "a:b"],
        ["-o", str(tmp_path / "x.jpg")],
        ["--kind", "pie"],
    ):
        result = invoke("plot", "behaviors/fsm.yaml", "--duration", "5", *args)
        assert result.exit_code == 2, args
        assert "Traceback" not in result.output


def test_plot_of_a_bad_file_is_located(write, tmp_path):
    bad = write("kind: fsm\nname: x\ninitial: A\nstates: {A: {drive: {linear: 1 +}}}\n")
    result = invoke("plot", bad, "-o", str(tmp_path / "x.png"))
    assert result.exit_code == 1
    assert f"{bad}:4:" in result.output
    assert not (tmp_path / "x.png").exists()


def test_compare_plot(tmp_path):
    out = tmp_path / "cmp.png"
    curves = {
        "a": {"runs": 2, "mean": [0, 11, 22.5], "min": [0, 10, 20], "max": [0, 12, 25]},
        "b": {"runs": 1, "mean": [0, 5, 9], "min": [0, 5, 9], "max": [0, 5, 9]},
    }
    plotting.draw_compare(curves, str(out))
    assert png_size(out) == (9 * plotting.DPI, 5 * plotting.DPI)


def test_plot_a_jsonl_trace(tmp_path):
    trace = tmp_path / "run.jsonl"
    ran = invoke("run", "behaviors/bt.yaml", "--duration", "20", "--seed", "1", "--json",
                 "--trace-out", str(trace))  # fmt: skip
    import json

    expected = json.loads(ran.stdout)["coverage"]["percent"]
    data = plot_data_from_trace(str(trace))
    assert data.coverage["percent"] == expected  # the same poses, the same cells
    assert data.names[data.active[0]] == "root/node1/MoveForward"
    for kind in plotting.KINDS:
        out = tmp_path / f"{kind}.png"
        result = invoke("plot", str(trace), "--kind", kind, "-o", str(out))
        assert result.exit_code == 0, result.output
        assert png_size(out)[0] > 0
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"x": 1}\n', encoding="utf-8")
    result = invoke("plot", str(bad), "-o", str(tmp_path / "x.png"))
    assert result.exit_code == 1
    assert f"{bad}:1:1: (file): not a roombactl JSONL trace" in result.output


def test_many_states_get_distinct_colours():
    names = [f"S{i}" for i in range(14)]
    colors = state_colors(names)
    assert len(set(colors.values())) == 14
    assert "#000000" not in colors.values()  # black is the robot's and the bumps'


def legend_texts(fig) -> list[str]:
    return [t.get_text() for t in fig.axes[0].get_legend().get_texts()]


def test_unique_names_are_the_shortest_unambiguous_suffixes():
    names = ["MoveForward", "a/escape/GoBack", "b/escape_home/GoBack", "c/x/Rotate", "d/x/Rotate"]
    assert unique_names(names) == {
        "MoveForward": "MoveForward",
        "a/escape/GoBack": "escape/GoBack",
        "b/escape_home/GoBack": "escape_home/GoBack",
        "c/x/Rotate": "c/x/Rotate",
        "d/x/Rotate": "d/x/Rotate",
    }


def test_a_composed_behavior_names_its_repeated_leaves_apart():
    # clean-and-dock includes the escape part twice: two GoBack, two Rotate leaves.
    data = plot_data(prepare("behaviors/clean-and-dock.yaml"), duration=2, seed=0)
    timeline = plotting.render("timeline", data)
    rows = [t.get_text() for t in timeline.axes[0].get_yticklabels()][:-1]
    assert len(rows) == len(set(rows)) == sum(data.is_leaf)
    assert {"escape/GoBack", "escape_home/GoBack", "escape/Rotate"} <= set(rows)
    assert timeline.axes[0].get_title().startswith("active state: clean-and-dock")  # an FSM
    colors = data.colors()
    assert len(set(colors.values())) == len(colors)  # two GoBack, two colours
    bt = plotting.render("timeline", plot_data(prepare("behaviors/bt.yaml"), duration=1, seed=0))
    assert bt.axes[0].get_title().startswith("active leaf: ")


def test_no_colour_twice_in_one_legend_of_sixteen_states():
    data = plot_data(prepare("behaviors/boustrophedon.yaml"), duration=1, seed=0)
    colors = data.colors()
    assert len(colors) == 16 and len(set(colors.values())) == 16
    names = [f"S{i}" for i in range(len(PALETTE))]
    assert len(set(state_colors(names).values())) == len(PALETTE)


def test_the_coverage_kind_says_its_coverage_counts_in_the_window():
    path = known_run(30.0, window=(10, 30), kind="path")
    assert "in the window" not in path.title()  # the run's coverage
    window = known_run(30.0, window=(10, 30), kind="coverage")
    assert window.coverage["percent"] < path.coverage["percent"]
    assert f"coverage {window.coverage['percent']:.1f} % in the window" in window.title()


def test_the_compare_legend_says_what_the_bands_are():
    curves = {"a": {"runs": 2, "mean": [0, 11], "min": [0, 10], "max": [0, 12]}}
    fig = plotting.compare_figure(curves, "coverage over time · 2 seeds")
    assert legend_texts(fig) == ["a (mean of 2)", plotting.BAND_LABEL]


def test_checkpoint_labels_lie_inside_the_axes_clear_of_the_curve():
    data = plot_data(
        prepare("behaviors/fsm.yaml"), duration=600, seed=1, checkpoints=[60, 300, 595]
    )
    fig = plotting.render("coverage", data)
    curve = fig.axes[1] if fig.axes[1].get_title() == "coverage over time" else fig.axes[2]
    frame = curve.get_window_extent()
    line = curve.get_lines()[0]
    points = curve.transData.transform(line.get_xydata())
    notes = curve.texts
    assert len(notes) == 3 and notes[0].get_text().endswith("% at 60 s")
    for note in notes:
        box = note.get_window_extent()
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1, note.get_text()
        assert frame.y0 <= box.y0 and box.y1 <= frame.y1, note.get_text()
        inside = (box.x0 < points[:, 0]) & (points[:, 0] < box.x1)
        inside &= (box.y0 < points[:, 1]) & (points[:, 1] < box.y1)
        assert not inside.any(), note.get_text()  # vertices a second apart


def test_long_names_are_wrapped_in_titles_and_cut_in_legends(write):
    name = "a-behavior-with-a-very-long-name-" + "x" * 45  # 78 characters
    state = "S" * 60
    path = write(f"""\
        kind: fsm
        name: {name}
        initial: {state}
        states:
          {state}: {{drive: {{linear: 0.3, angular: 0}}, transitions: [{{when: t > 1, to: B}}]}}
          B: {{drive: {{linear: 0.3, angular: 0.5}}}}
        """)
    data = plot_data(prepare(path), duration=3, seed=0)
    fig = plotting.render("path", data)
    title = fig.axes[0].get_title()
    assert all(len(line) <= plotting.TITLE_CHARS["path"] for line in title.splitlines())
    assert title.replace("\n", "").startswith(name)
    labels = legend_texts(fig)
    assert labels[0] == plotting.ellipsize(state) and len(labels[0]) == plotting.LABEL_CHARS
    assert labels[0].startswith("SSS") and "…" in labels[0]
    timeline = plotting.render("timeline", data)
    title = timeline.axes[0].get_title()
    assert all(len(line) <= plotting.TITLE_CHARS["timeline"] for line in title.splitlines())
    rows = [t.get_text() for t in timeline.axes[0].get_yticklabels()]
    assert rows[:2] == [plotting.ellipsize(state), "B"]


def test_only_a_heading_change_in_place_is_called_a_turn_on_the_spot():
    still = np.zeros(5)
    assert plotting._on_the_spot(still, still, np.linspace(0, 1, 5), 2.0)
    assert not plotting._on_the_spot(still, still, np.full(5, 0.3), 2.0)  # pinned, no turn
    # Across the wrap at pi, a small turn is small, not a whole one.
    assert not plotting._on_the_spot(still, still, np.array([3.14, -3.14, 3.14]), 2.0)


def test_a_state_pinned_in_a_corner_is_not_turning_on_the_spot(write):
    path = write("""\
        kind: fsm
        name: tunnel
        robot: {radius: 0.03, max_linear_speed: 1.0}
        initial: Go
        states:
          Go: {drive: {linear: 1.0, angular: 0}, transitions: [{when: bumper, to: Turn}]}
          Turn:
            on_enter: {tt: "uniform(0.2, 3)"}
            drive: {linear: 0, angular: 2}
            transitions: [{when: t > tt, to: Go}]
        sim: {dt: 0.5, duration: 3000}
        """)
    data = plot_data(prepare(path, world="apartment"), seed=0)
    labels = legend_texts(plotting.render("path", data))
    assert labels[:2] == ["Go", "Turn (turning on the spot: arc)"]


def test_window_times_share_one_precision_and_coverage_at_needs_the_coverage_kind(tmp_path):
    data = known_run(None, window=(10, 10.01))
    head, window = data.title().splitlines()
    assert " · 10.02 s · " in head and window == "window 10–10 s"
    for kind in ("path", "timeline"):
        out = tmp_path / f"{kind}.png"
        args = ["behaviors/fsm.yaml", "--kind", kind, "--coverage-at", "60", "-o", str(out)]
        result = invoke("plot", *args)
        assert result.exit_code == 2 and "applies to --kind coverage only" in result.output
        assert not out.exists()
