"""Generic figures: the convergence band is computed right and the files are real PNGs."""

import numpy as np
import pytest

from metaswarm.base.plotting import convergence_band, plot_boxes, plot_convergence
from metaswarm.testing import ShiftedSphere


def test_band_is_the_median_and_quartiles_of_step_curves():
    a = (np.array([0, 10, 20]), np.array([9.0, 5.0, 1.0]))
    b = (np.array([0, 15]), np.array([7.0, 3.0]))
    c = (np.array([0, 5]), np.array([8.0, 2.0]))
    band = convergence_band([a, b, c])
    assert band.x.tolist() == [0, 5, 10, 15, 20] and band.n == 3
    # values at each grid point: a = 9,9,5,5,1; b = 7,7,7,3,3; c = 8,2,2,2,2
    assert band.median.tolist() == [8.0, 7.0, 5.0, 3.0, 2.0]
    assert band.q1.tolist() == pytest.approx([7.5, 4.5, 3.5, 2.5, 1.5])
    assert band.q3.tolist() == pytest.approx([8.5, 8.0, 6.0, 4.0, 2.5])


def test_convergence_and_box_plots_write_pngs(tmp_path):
    from metaswarm import MaxEvaluations, get_registry

    opt = get_registry().make_algorithm("random_search", population_size=10)
    results = [opt.run(ShiftedSphere(3), MaxEvaluations(95), seed=s) for s in range(3)]
    for axis in ("iterations", "evaluations"):
        path = plot_convergence({"rs": results}, tmp_path / f"{axis}.png", axis=axis, title="t")
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="axis"):
        plot_convergence({"rs": results}, tmp_path / "x.png", axis="time")
    box = plot_boxes({"rs": [r.best_cost for r in results]}, tmp_path / "box.png")
    assert box.read_bytes()[:4] == b"\x89PNG"


def test_convergence_is_drawn_against_the_chosen_axis(monkeypatch):
    import metaswarm.base.plotting as plotting
    from metaswarm import MaxEvaluations, get_registry

    drawn = {}
    monkeypatch.setattr(plotting, "plot_bands", lambda bands, path, *, xlabel, title="": drawn.update(
        bands=bands, xlabel=xlabel, title=title) or path)
    opt = get_registry().make_algorithm("random_search", population_size=10)
    results = [opt.run(ShiftedSphere(3), MaxEvaluations(95), seed=s) for s in range(2)]
    plot_convergence({"rs": results, "none": []}, "x.png", axis="evaluations", title="t")
    assert drawn["xlabel"] == "function evaluations" and drawn["title"] == "t" and list(drawn["bands"]) == ["rs"]
    assert drawn["bands"]["rs"].x.tolist() == sorted(set(results[0].history_evaluations.tolist()))
    plot_convergence({"rs": results}, "x.png")
    assert drawn["xlabel"] == "iteration" and drawn["bands"]["rs"].x.tolist() == results[0].history_iterations.tolist()


def test_a_long_band_is_thinned_to_an_even_grid_that_keeps_both_ends():
    from metaswarm.base.plotting import MAX_POINTS

    x = np.arange(0, 5000, 3)  # 1667 points, last at 4998
    y = 100.0 / (1 + x)
    late = (np.arange(10, 5001, 10), np.full(500, 0.5))  # starts later, ends later
    band = convergence_band([(x, y), late])
    assert band.x[0] == 0 and band.x[-1] == 5000 and band.x.size == MAX_POINTS
    assert np.allclose(np.diff(band.x), 5000 / (MAX_POINTS - 1))
    # before its first entry a curve has no value: the median is the other curve's alone
    assert band.median[0] == band.q1[0] == band.q3[0] == y[0]
    k = int(np.searchsorted(band.x, 10))
    at = band.x[k]
    assert band.median[k] == np.median([y[np.searchsorted(x, at, side="right") - 1], 0.5])
