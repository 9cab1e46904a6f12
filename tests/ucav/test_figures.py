"""Figures a reader can trust: labelled IQR bands, legends beside the data, titles inside the
figure, readable log ticks; UCAV plans, 3D views and GIFs."""

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.patches import Circle

import metaswarm as ms
from metaswarm.base.plotting import Band, convergence_figure


def drawn(fig):
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def band(n, scale=1.0):
    x = np.arange(10.0)
    med = scale * np.geomspace(50, 2, 10)
    return Band(x, med, 0.8 * med, 1.2 * med, n)


def test_convergence_legend_names_the_iqr_band_and_stays_off_the_axes():
    fig = convergence_figure({"pppio": band(30), "a much longer algorithm label": band(30, 2)}, xlabel="iteration",
                             title="a long title " * 8)
    renderer = drawn(fig)
    ax = fig.axes[0]
    legend = ax.get_legend()
    assert "IQR" in legend.get_title().get_text()
    assert [t.get_text() for t in legend.get_texts()][0] == "pppio: median of 30 runs"
    assert legend.get_window_extent(renderer).x0 >= ax.get_window_extent(renderer).x1
    title = ax.title.get_window_extent(renderer)
    whole = fig.bbox
    assert whole.x0 <= title.x0 and title.x1 <= whole.x1 and title.y1 <= whole.y1


def test_single_run_has_no_legend_and_log_ticks_read_as_numbers():
    fig = convergence_figure({"pso": band(1)}, xlabel="iteration")
    drawn(fig)
    ax = fig.axes[0]
    assert ax.get_legend() is None and ax.get_yscale() == "log"
    labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
    assert {"2", "5", "10", "20", "50"} <= set(labels)


@pytest.fixture(scope="module")
def case1():
    return ms.get_registry().make_problem("ucav-case1")


def straight(problem, offset=0.0):
    return problem.scenario, problem.decode(np.full(problem.dimension, offset)).waypoints


def test_plan_draws_closest_approach_zones_for_one_path_only(case1):
    from metaswarm_ucav.output.figures import plan_figure

    scenario, a = straight(case1)
    _, b = straight(case1, 2.0)
    fig = plan_figure(scenario, {"first": a, "second": b}, nearest_for="second")
    dashed = [p for p in fig.axes[0].patches if isinstance(p, Circle) and p.get_linestyle() == "--"]
    moving = sum(1 for z in scenario.zones if any(z.velocity))
    assert len(dashed) == moving
    second_color = fig.axes[0].lines[2].get_color()  # first: line + markers; second: its line
    assert all(np.allclose(p.get_edgecolor()[:3], to_rgb(second_color))
               for p in dashed)
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "zone when the second UCAV is nearest" in texts


def test_view3d_draws_paths_above_the_terrain(case1):
    from metaswarm_ucav.output.figures import view3d_figure

    scenario, a = straight(case1)
    fig = view3d_figure(scenario, {"p": a})
    ax = fig.axes[0]
    assert ax.computed_zorder is False
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    path_z = max(line.get_zorder() for line in ax.lines)
    surfaces = [c for c in ax.collections if isinstance(c, Poly3DCollection)]  # terrain and zone cylinders
    assert surfaces and all(c.get_zorder() < path_z for c in surfaces)


def test_gif_is_at_least_800_pixels_wide(case1, tmp_path):
    from PIL import Image

    from metaswarm_ucav.output.animation import write_flight_gif

    scenario, a = straight(case1)
    path = write_flight_gif(scenario, a, tmp_path / "f.gif", frames=3)
    with Image.open(path) as im:
        assert im.size[0] >= 800 and im.n_frames == 3


def record(total, feasible_search, feasible_recheck):
    return {"terms": {"total": total, "feasible": feasible_search, "sample_step": 0.5},
            "terms_recheck": {"total": total + 10, "feasible": feasible_recheck, "sample_step": 0.01}}


def test_legend_says_why_an_infeasible_path_has_a_lower_f():
    from metaswarm_ucav.output.report import explain_order

    records = {"a": record(1.0, True, True), "b": record(0.5, True, False), "c": record(0.7, False, False),
               "d": record(3.0, True, False)}
    costs = explain_order(records, {k: f"F = {r['terms']['total']}" for k, r in records.items()})
    assert costs["a"] == "F = 1.0" and costs["d"] == "F = 3.0"
    assert "misses a dip below the terrain that the 0.01 re-check finds" in costs["b"]
    assert "penalties" in costs["c"]


def test_box_plot_labels_never_overlap():
    """Many boxes or long names: the tick labels are slanted and anchored at their box (their
    right ends at the tick, so neighbours run parallel instead of over each other); a few short
    names stay level."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from metaswarm.base.plotting import boxes_figure

    names = [f"PPPIO reading number {i}" for i in range(12)]
    fig = boxes_figure({n: [1.0, 2.0, 3.0] for n in names})
    FigureCanvasAgg(fig).draw()
    ticks = fig.axes[0].get_xticklabels()
    assert all(t.get_rotation() == 40 and t.get_horizontalalignment() == "right" for t in ticks)
    right_ends = [t.get_window_extent().x1 for t in ticks]
    assert all(b - a > 0 for a, b in zip(right_ends, right_ends[1:]))  # one label per box, in order
    level = boxes_figure({"PSO": [1.0], "DE": [2.0]})
    assert all(t.get_rotation() == 0 for t in level.axes[0].get_xticklabels())
