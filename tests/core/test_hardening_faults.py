"""Faults are contained: a dead evaluation worker, a plugin hook that raises, a symbolic link
planted under --out, an --out of another experiment, unknown plugin names in the environment;
and elevation files that are not a terrain (no-data cells, several bands, a grid off the map)."""

import json
import os
import signal
import warnings

import numpy as np
import pytest

import metaswarm as ms
from metaswarm.base.errors import ConfigError, LimitError, PluginError
from metaswarm.cli.main import main
from metaswarm.core.parallel import ParallelEvaluator, WorkerLost
from metaswarm.core.problem import FunctionProblem


def dies_on_positive_first_coordinate(X):
    """A cost whose worker process is killed (as by the OOM killer) when a row has x0 > 0.9."""
    X = np.atleast_2d(X)
    if np.any(X[:, 0] > 0.9):
        os.kill(os.getpid(), signal.SIGKILL)
    return np.sum(X**2, axis=1)


def test_a_killed_evaluation_worker_ends_the_run_with_one_line_naming_it():
    problem = FunctionProblem(dies_on_positive_first_coordinate, [-1, -1], [1, 1], name="fragile")
    with ParallelEvaluator(problem, 2) as evaluate:
        assert evaluate(np.zeros((4, 2))).tolist() == [0.0] * 4
        # the workers seen ended are named with how (the killed one, and a sibling ending in the same moment)
        with pytest.raises(WorkerLost, match=r"evaluation worker (process \d+ \([^)]*\)(, \d+ \([^)]*\))*|a process) "
                                             r"of the 2 local processes ended during a batch of 'fragile'"):
            evaluate(np.array([[0.0, 0.0], [0.95, 0.0], [0.0, 0.0], [0.0, 0.1]]))


def test_the_run_command_reports_a_killed_worker_in_one_line(capsys):
    code = main(["run", "--problem", "tests.core.test_hardening_faults:dies_on_positive_first_coordinate",
                 "--problem-set", "bounds=[[-1,1],[-1,1]]", "--problem-set", "vectorized=true",
                 "--algorithm", "random_search", "--evaluations", "400", "--seed", "1", "--eval-workers", "2", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "evaluation worker" in err and "ended during a batch of" in err


class BrokenMetrics:
    import pluggy

    hookimpl = pluggy.HookimplMarker("metaswarm")

    @hookimpl
    def metaswarm_solution_metrics(self, problem, x):
        raise ZeroDivisionError("metrics of a plugin that divides by zero")


def test_a_plugin_hook_that_raises_is_named():
    from metaswarm.registry.manager import Registry

    registry = Registry.from_plugins([("broken_metrics", BrokenMetrics())])
    problem = ms.get_registry().make_problem("sphere", dim=2)
    with pytest.raises(PluginError, match=r"plugin 'broken_metrics' failed in metaswarm_solution_metrics: "
                                          r"ZeroDivisionError: metrics of a plugin that divides by zero"):
        registry.solution_metrics(problem, np.zeros(2))


def test_unknown_names_in_metaswarm_disable_plugins_are_named(monkeypatch):
    from metaswarm.registry.manager import PluginLoadWarning, Registry

    monkeypatch.setenv("METASWARM_DISABLE_PLUGINS", "pso, no_such_plugin")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        registry = Registry.from_entry_points()
    messages = [str(w.message) for w in caught if issubclass(w.category, PluginLoadWarning)]
    assert any("'no_such_plugin', which is no installed plugin" in m for m in messages)
    assert not any("'pso'" in m for m in messages)
    assert "pso" not in registry.algorithms


EXPERIMENT = ('name = "{name}"\nruns = 1\nseed = 1\n[[problems]]\nname = "sphere"\ndim = 2\n[[algorithms]]\n'
              'name = "random_search"\npopulation_size = 4\n[termination]\niterations = 2\n')


def test_a_symbolic_link_under_out_is_never_followed(tmp_path, capsys):
    spec = tmp_path / "exp.toml"
    spec.write_text(EXPERIMENT.format(name="exp"))
    out = tmp_path / "out"
    outside = tmp_path / "outside"
    outside.mkdir()
    (out / "records" / "exp").mkdir(parents=True)
    os.symlink(outside, out / "records" / "exp" / "sphere-dim-2")
    for argv in (["experiment", str(spec), "--out", str(out), "--workers", "1", "--resume"],):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "is a symbolic link" in err and "Traceback" not in err
    assert list(outside.iterdir()) == []


def test_resume_into_the_out_of_another_experiment_is_refused(tmp_path, capsys):
    first, second = tmp_path / "first.toml", tmp_path / "second.toml"
    first.write_text(EXPERIMENT.format(name="first"))
    second.write_text(EXPERIMENT.format(name="second"))
    out = tmp_path / "out"
    assert main(["experiment", str(first), "--out", str(out), "--workers", "1"]) == 0
    report = (out / "REPORT.md").read_text()
    capsys.readouterr()
    assert main(["experiment", str(second), "--out", str(out), "--workers", "1", "--resume"]) == 2
    err = capsys.readouterr().err
    assert "holds records of section(s) first" in err and "nothing was changed" in err
    assert (out / "REPORT.md").read_text() == report
    assert main(["experiment", str(first), "--out", str(out), "--workers", "1", "--resume"]) == 0


# ------------------------------------------------------------------------------- elevation files
def write_tif(path, heights, nodata=None):
    import tifffile

    tags = [] if nodata is None else [(42113, "s", 0, str(nodata), True)]
    tifffile.imwrite(path, np.asarray(heights, dtype=np.float32), extratags=tags)


def test_no_data_cells_are_refused_or_filled_as_asked(tmp_path):
    from metaswarm_ucav.terrain import read_heights

    H = np.arange(16, dtype=float).reshape(4, 4)
    H[1, 2] = -9999
    tif = tmp_path / "dem.tif"
    write_tif(tif, H, nodata=-9999)
    with pytest.raises(ConfigError, match=r"1 of 16 cells are no-data \(NaN/inf or the GDAL_NODATA value -9999\)"):
        read_heights(tif)
    assert read_heights(tif, nodata="lowest")[1, 2] == 0.0
    assert read_heights(tif, nodata=3.5)[1, 2] == 3.5
    with_nan = H.copy()
    with_nan[1, 2] = np.nan
    npy = tmp_path / "dem.npy"
    np.save(npy, with_nan)
    with pytest.raises(ConfigError, match=r"1 of 16 cells are no-data \(NaN/inf\)"):
        read_heights(npy)
    with pytest.raises(ConfigError, match="nodata = 'zero' is invalid"):
        read_heights(npy, nodata="zero")
    np.save(npy, np.full((3, 3), np.nan))
    with pytest.raises(ConfigError, match="every cell is no-data"):
        read_heights(npy, nodata="lowest")


def test_only_grids_of_one_band_are_terrains(tmp_path):
    from metaswarm_ucav.terrain import read_heights

    path = tmp_path / "layers.npy"
    np.save(path, np.ones((3, 5, 5)))
    with pytest.raises(ConfigError, match="expected a 2-D grid of heights \\(one band\\), got float64 of 3 bands"):
        read_heights(path)
    np.save(path, np.ones((1, 5, 6)))
    assert read_heights(path).shape == (5, 6)
    np.save(path, np.ones((5, 6, 1)))
    assert read_heights(path).shape == (5, 6)


def test_a_grid_that_does_not_cover_the_map_is_refused(tmp_path):
    from metaswarm_ucav.terrain import load_grid

    path = tmp_path / "dem.npy"
    np.save(path, np.zeros((11, 11)))
    grid = load_grid(path, origin=(0, 0), cell_size=10.0, covers=((0, 100), (0, 100)))
    assert grid.x_range == (0.0, 100.0)
    with pytest.raises(ConfigError, match=r"spans x 500..600, y 0..100, which does not cover the map x 0..100"):
        load_grid(path, origin=(500, 0), cell_size=10.0, covers=((0, 100), (0, 100)))


def test_elevation_files_obey_the_input_size_limit(tmp_path, monkeypatch):
    from metaswarm_ucav.terrain import read_heights

    path = tmp_path / "big.npy"
    np.save(path, np.zeros((600, 600)))  # 2.9 MB
    monkeypatch.setenv("METASWARM_MAX_INPUT_MB", "1")
    with pytest.raises(LimitError, match="larger than the 1 MB limit of input files; set METASWARM_MAX_INPUT_MB"):
        read_heights(path)
    packed = tmp_path / "packed.npz"
    np.savez_compressed(packed, heights=np.zeros((600, 600)))  # a few kB that expand to 2.9 MB
    with pytest.raises(LimitError, match="expand to"):
        read_heights(packed)
    monkeypatch.setenv("METASWARM_MAX_INPUT_MB", "8")
    assert read_heights(path).shape == (600, 600)
