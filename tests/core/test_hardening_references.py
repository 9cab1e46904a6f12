"""Run and experiment files cannot run code the user did not allow: a ``module:function`` problem
resolves only to a module beside the file or one named by the user, and nothing is imported
before the whole file has validated."""

import json

import numpy as np
import pytest

from metaswarm.base.errors import ConfigError
from metaswarm.cli.main import main
from metaswarm.core.problem import allowed_modules, check_reference
from metaswarm.experiments import load_experiment, run_experiment
from metaswarm.tools.config import load_run_spec

RUN = '[problem]\nname = "{name}"\n{params}\n[algorithm]\nname = "random_search"\npopulation_size = 4\n' \
      '[termination]\niterations = 2\n'
EXPERIMENT = 'runs = 2\nseed = 1\n[[problems]]\nname = "{name}"\n{params}\n[[algorithms]]\nname = "random_search"\n' \
             'population_size = 4\n[termination]\niterations = 2\n'


def attacks(tmp_path):
    marker = tmp_path / "ran"
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "keep.txt").write_text("keep")
    return marker, victim, [
        ("os:system", f'command = "touch {marker}"'),
        ("subprocess:run", f'args = ["touch", "{marker}"]'),
        ("shutil:rmtree", f'path = "{victim}"'),
        ("pathlib:Path.touch", f'self = "{marker}"'),
        ("builtins:exec", f'source = "open(\'{marker}\', \'w\')"'),
        ("numpy:save", f'file = "{marker}"\narr = [1]'),  # site-packages, not only the standard library
    ]


@pytest.mark.parametrize("kind", ["run", "experiment"])
def test_a_file_naming_a_library_function_runs_nothing(tmp_path, capsys, monkeypatch, kind):
    monkeypatch.delenv("METASWARM_ALLOW_MODULES", raising=False)
    marker, victim, cases = attacks(tmp_path)
    for name, params in cases:
        spec = tmp_path / f"{kind}.toml"
        spec.write_text((RUN if kind == "run" else EXPERIMENT).format(name=name, params=params))
        load = load_run_spec if kind == "run" else load_experiment
        with pytest.raises(ConfigError, match=rf"module '{name.split(':')[0]}' is .*not allowed; .*--allow-module"):
            load(spec)
        argv = (["run", "--config", str(spec), "--quiet"] if kind == "run"
                else ["experiment", str(spec), "--out", str(tmp_path / "out"), "--workers", "1"])
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "not allowed" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not marker.exists() and (victim / "keep.txt").read_text() == "keep"


def test_a_module_beside_the_file_is_used_and_runs_in_workers(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("METASWARM_ALLOW_MODULES", raising=False)
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "beside_model_a.py").write_text("import numpy as np\n\ndef cost(X):\n    return np.sum((X - 1) ** 2, "
                                              "axis=1)\n")
    run = folder / "run.toml"
    run.write_text(RUN.format(name="beside_model_a:cost", params="bounds = [[-2, 2], [-2, 2]]\nvectorized = true"))
    monkeypatch.chdir(tmp_path)  # not the folder of the files
    assert main(["run", "--config", str(run), "--json", "--quiet", "--seed", "1"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["problem"] == "beside_model_a:cost" and np.isfinite(data["best_cost"])
    spec = folder / "exp.toml"
    spec.write_text(EXPERIMENT.format(name="beside_model_a:cost", params='label = "bowl"\nbounds = [[-2, 2], [-2, 2]]\n'
                                                                        'vectorized = true'))
    report = run_experiment(load_experiment(spec), tmp_path / "out", workers=2, progress=False)
    assert "bowl" in report.read_text()


def test_nothing_is_imported_before_the_whole_file_validates(tmp_path, monkeypatch):
    marker = tmp_path / "imported"
    (tmp_path / "beside_model_b.py").write_text(f"open({str(marker)!r}, 'w').close()\n\ndef cost(x):\n    return 0.0\n")
    spec = tmp_path / "exp.toml"
    spec.write_text(EXPERIMENT.format(name="beside_model_b:cost", params="bounds = [[0, 1]]")
                    .replace("iterations = 2", "iterations = -1"))
    with pytest.raises(ConfigError, match="iterations"):
        load_experiment(spec)
    run = tmp_path / "run.toml"
    run.write_text(RUN.format(name="beside_model_b:cost", params="bounds = [[0, 1]]").replace('"random_search"', "3"))
    with pytest.raises(ConfigError):
        load_run_spec(run)
    assert not marker.exists()


def test_a_module_beside_the_file_cannot_stand_in_for_another(tmp_path, monkeypatch):
    monkeypatch.delenv("METASWARM_ALLOW_MODULES", raising=False)
    marker = tmp_path / "ran"
    (tmp_path / "os.py").write_text("def system(command):\n    return 0\n")
    (tmp_path / "numpy.py").write_text("def save(*a):\n    return 0\n")
    for name, words in [("os:system", "standard-library module"), ("numpy:save", "shadowed by another module")]:
        spec = tmp_path / "run.toml"
        spec.write_text(RUN.format(name=name, params=f'command = "touch {marker}"'))
        with pytest.raises(ConfigError, match=words):
            load_run_spec(spec)
    assert not marker.exists()


def test_references_are_names_and_private_names_are_refused(tmp_path):
    (tmp_path / "beside_model_c.py").write_text("def cost(x):\n    return 0.0\n")
    for ref, words in [("beside_model_c:_hidden", "starting with '_'"), ("beside_model_c:cost.__globals__", "'_'"),
                       ("../evil:cost", "module:function"), ("beside_model_c:", "module:function"),
                       ("/tmp/x.py:cost", "module:function"), ("beside_model_c:cost;rm", "module:function")]:
        with pytest.raises(ConfigError, match=words):
            check_reference(ref, base_dir=tmp_path)
    check_reference("beside_model_c:cost", base_dir=tmp_path)


def test_modules_the_user_allowed(tmp_path, monkeypatch):
    spec = tmp_path / "run.toml"
    spec.write_text(RUN.format(name="tests.core.test_core_minimize:sphere_point", params="bounds = [[-1, 1]]"))
    monkeypatch.delenv("METASWARM_ALLOW_MODULES", raising=False)
    with pytest.raises(ConfigError, match="--allow-module tests "):
        load_run_spec(spec)
    assert load_run_spec(spec, allowed_modules=["tests"]).problem.name == "tests.core.test_core_minimize:sphere_point"
    assert load_run_spec(spec, allowed_modules=["tests.core.test_core_minimize"]).problem.params == {"bounds": [[-1, 1]]}
    with pytest.raises(ConfigError, match="not allowed"):
        load_run_spec(spec, allowed_modules=["tests.core.test_core"])  # a package prefix of a name is not its package
    monkeypatch.setenv("METASWARM_ALLOW_MODULES", " other, tests ")
    assert allowed_modules() == {"other", "tests"}
    assert load_run_spec(spec).problem.name == "tests.core.test_core_minimize:sphere_point"
    monkeypatch.setenv("METASWARM_ALLOW_MODULES", "tests, os;rm")
    with pytest.raises(ConfigError, match="environment variable METASWARM_ALLOW_MODULES: 'os;rm' is not a module name"):
        load_run_spec(spec)
    with pytest.raises(ConfigError, match="--allow-module: '' is not a module name"):
        allowed_modules([""])
