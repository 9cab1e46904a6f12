"""Checkpoint and resume of one run: the resumed run ends exactly where the uninterrupted one does."""

import pickle

from hypothesis import given, settings, strategies as st

import numpy as np
import pytest

from metaswarm.base.errors import OutputError

import metaswarm as ms
from metaswarm.core.checkpoint import Checkpoint
from metaswarm.base.errors import ConfigError


def stop_at(iteration):
    return lambda state, ctx: state.iteration >= iteration


@pytest.mark.parametrize("algorithm, termination", [
    ("pppio", ms.MaxIterations(30)),          # two phases, population halving (landmark)
    ("pso", ms.MaxEvaluations(2000)),         # personal bests, an FE budget cut mid-batch
    ("de", ms.MaxIterations(25) | ms.Stagnation(8)),
])
def test_resumed_run_equals_uninterrupted_run(tmp_path, algorithm, termination):
    registry = ms.get_registry()
    problem = registry.make_problem("rastrigin", dim=4)
    make = lambda: registry.make_algorithm(algorithm, population_size=20)  # noqa: E731
    whole = make().run(problem, termination, seed=11)
    path = tmp_path / "run.ckpt"
    interrupted = make().run(problem, termination, seed=11, callbacks=[stop_at(13)], checkpoint=path,
                             checkpoint_every=5)
    assert interrupted.stop_reason == "callback" or interrupted == whole
    saved = Checkpoint.load(path)
    assert saved.iteration == min(10, 5 * ((whole.iterations - 1) // 5))
    resumed = make().run(problem, termination, callbacks=[], resume=path)
    assert resumed == whole
    assert np.array_equal(resumed.history_best, whole.history_best)


def test_checkpoint_from_a_callback_in_ask_tell_mode(tmp_path):
    problem = ms.get_registry().make_problem("sphere", dim=3)
    opt = ms.get_registry().make_algorithm("pso", population_size=10)
    whole = opt.run(problem, ms.MaxIterations(12), seed=5)
    taken = []

    def keep(state, ctx):
        if state.iteration == 12:  # the last iteration: resuming must not run a 13th
            taken.append(opt.checkpoint())

    opt.start(problem, ms.MaxIterations(12), seed=5, callbacks=[keep])
    while not opt.done:
        opt.tell(problem.evaluate(opt.ask()))
    assert opt.result() == whole
    with pytest.raises(RuntimeError, match="between iterations"):
        opt.checkpoint()
    resumed = ms.get_registry().make_algorithm("pso", population_size=10).run(
        problem, ms.MaxIterations(12), resume=taken[0])
    assert resumed == whole and resumed.iterations == 12


def test_checkpoint_is_written_atomically_and_read_back(tmp_path):
    path = tmp_path / "c.ckpt"
    r = ms.minimize("sphere", "pso", iterations=9, seed=1, problem_params={"dim": 2}, checkpoint=path,
                    checkpoint_every=4, population_size=8)
    ckpt = Checkpoint.load(path)
    assert ckpt.iteration == 8 and ckpt.seed == 1 and ckpt.problem == "sphere" and ckpt.algorithm == "pso"
    assert [p.name for p in tmp_path.iterdir()] == ["c.ckpt"]  # no temporary file left
    assert "iteration 8" in repr(ckpt)
    assert ms.minimize("sphere", "pso", iterations=9, problem_params={"dim": 2}, resume=path,
                       population_size=8) == r


def test_resume_refuses_another_run(tmp_path):
    path = tmp_path / "c.ckpt"
    ms.minimize("sphere", "pso", iterations=4, seed=1, problem_params={"dim": 2}, checkpoint=path,
                checkpoint_every=2, population_size=8)
    with pytest.raises(ConfigError, match="cannot resume with algorithm 'pso'"):
        ms.minimize("sphere", "pso", iterations=4, problem_params={"dim": 2}, resume=path, population_size=9)
    with pytest.raises(ConfigError, match="cannot resume on problem 'rastrigin'"):
        ms.minimize("rastrigin", "pso", iterations=4, problem_params={"dim": 2}, resume=path, population_size=8)
    with pytest.raises(ConfigError, match="bounds differ"):
        ms.minimize("sphere", "pso", iterations=4, problem_params={"dim": 3}, resume=path, population_size=8)
    with pytest.raises(ConfigError, match="differs from the seed 1"):
        ms.minimize("sphere", "pso", iterations=4, seed=2, problem_params={"dim": 2}, resume=path, population_size=8)


def test_bad_checkpoint_files_are_named(tmp_path):
    junk = tmp_path / "junk.ckpt"
    junk.write_bytes(b"not a pickle")
    other = tmp_path / "other.ckpt"
    other.write_bytes(pickle.dumps({"format": "something else"}))
    for path, words in [(tmp_path / "missing.ckpt", "no such checkpoint"), (junk, "not a metaswarm checkpoint"),
                        (other, "not a metaswarm checkpoint")]:
        with pytest.raises(ConfigError, match=words):
            Checkpoint.load(path)
    from metaswarm.core.checkpoint import FORMAT, VERSION, seal_archive

    import io
    import json

    def archive(header, content=b"{}"):
        buffer = io.BytesIO()
        np.savez(buffer, header=np.frombuffer(json.dumps(header).encode(), dtype=np.uint8),
                 content=np.frombuffer(content, dtype=np.uint8))
        return seal_archive(buffer.getvalue())

    newer = tmp_path / "newer.ckpt"
    newer.write_bytes(archive({"format": FORMAT, "version": VERSION + 1}))
    with pytest.raises(ConfigError, match=rf"newer\.ckpt: checkpoint format version {VERSION + 1}; "
                                          rf"this metaswarm reads version {VERSION}"):
        Checkpoint.load(newer)
    from metaswarm.core.checkpoint import content_checksum

    partial = tmp_path / "partial.ckpt"
    content = json.dumps({"iteration": 3}).encode()
    partial.write_bytes(archive({"format": FORMAT, "version": VERSION, "checksum": content_checksum(content, {})},
                                content))
    with pytest.raises(ConfigError, match=r"partial\.ckpt: the checkpoint: missing field\(s\) algorithm"):
        Checkpoint.load(partial)
    with pytest.raises(ConfigError, match="checkpoint_every"):
        ms.minimize("sphere", "pso", iterations=4, problem_params={"dim": 2}, checkpoint=tmp_path / "x",
                    checkpoint_every=0)


def test_unwritable_checkpoint_is_a_one_line_error(tmp_path, capsys):
    from metaswarm.cli.main import main

    blocker = tmp_path / "file"
    blocker.write_text("")
    seen = []
    with pytest.raises(OutputError, match=r"c\.ckpt: cannot write there: .*file is a file, not a folder"):
        ms.minimize("sphere", "pso", iterations=400, problem_params={"dim": 2}, checkpoint=blocker / "sub" / "c.ckpt",
                    checkpoint_every=399, population_size=8, callback=lambda state, ctx: seen.append(state.iteration))
    assert seen == []                      # refused before the first iteration, not at the first save
    assert main(["run", "--problem", "sphere", "--algorithm", "pso", "--iterations", "2", "--quiet",
                 "--checkpoint", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err
    assert main(["run", "--problem", "sphere", "--algorithm", "pso", "--iterations", "400", "--quiet",
                 "--checkpoint", str(blocker / "c.ckpt"), "--checkpoint-every", "399"]) == 2
    assert "c.ckpt: cannot write there:" in capsys.readouterr().err
    fresh = tmp_path / "new" / "deeper" / "c.ckpt"  # folders made by the save, not left by the check
    ms.minimize("sphere", "pso", iterations=3, problem_params={"dim": 2}, checkpoint=fresh, checkpoint_every=10,
                population_size=8)
    assert not (tmp_path / "new").exists()


@settings(max_examples=15)
@given(algorithm=st.sampled_from(["pppio", "pio", "pso", "de", "pp-pso", "random_search"]),
       total=st.integers(2, 12), data=st.data(), seed=st.integers(0, 2**31))
def test_resume_from_any_iteration_equals_the_uninterrupted_run(algorithm, total, data, seed):
    at = data.draw(st.integers(1, total), label="checkpoint iteration")
    registry = ms.get_registry()
    problem = registry.make_problem("rastrigin", dim=3)
    make = lambda: registry.make_algorithm(algorithm, population_size=12)  # noqa: E731
    term = ms.MaxIterations(total)
    whole = make().run(problem, term, seed=seed)
    opt, saved = make(), []
    opt.run(problem, term, seed=seed, callbacks=[lambda s, c: saved.append(opt.checkpoint()) if s.iteration == at else None])
    if not saved:  # the run ended before that iteration (a schedule with a fixed end)
        assert whole.iterations < at
        return
    resumed = make().run(problem, term, resume=saved[0])
    assert resumed == whole
