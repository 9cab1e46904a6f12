"""Checkpoint files are data with integrity: a crafted, damaged or foreign checkpoint is refused
with a message naming what is wrong, and never runs code."""

import io
import json
import os
import pickle

import numpy as np
import pytest

import metaswarm as ms
from metaswarm.base.errors import ConfigError
from metaswarm.core.checkpoint import FIELDS, LEDGER_FIELDS, STATE_FIELDS, Checkpoint, content_checksum, seal_archive


def run_with_checkpoint(path, iterations=6, algorithm="pso", problem="sphere", **problem_params):
    registry = ms.get_registry()
    prob = registry.make_problem(problem, dim=3, **problem_params)
    opt = registry.make_algorithm(algorithm, population_size=8)
    return opt.run(prob, ms.MaxIterations(iterations), seed=3, checkpoint=path, checkpoint_every=3)


def resume(path, iterations=6, algorithm="pso", problem="sphere", termination=None):
    registry = ms.get_registry()
    prob = registry.make_problem(problem, dim=3)
    opt = registry.make_algorithm(algorithm, population_size=8)
    return opt.run(prob, termination or ms.MaxIterations(iterations), resume=path)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    path = tmp_path_factory.mktemp("ckpt") / "run.ckpt"
    whole = run_with_checkpoint(path)
    return path, whole


def read_members(path):
    with np.load(path, allow_pickle=False) as z:  # an ordinary .npz
        members = {k: z[k] for k in z.files}
    header = json.loads(members.pop("header").tobytes())
    content = json.loads(members.pop("content").tobytes())
    return header, content, members


def write_members(path, header, content, arrays, *, checksum=True):
    raw = json.dumps(content, sort_keys=True).encode()
    if checksum:
        header = dict(header, checksum=content_checksum(raw, arrays))
    buffer = io.BytesIO()
    np.savez(buffer, header=np.frombuffer(json.dumps(header).encode(), dtype=np.uint8),
             content=np.frombuffer(raw, dtype=np.uint8), **arrays)
    path.write_bytes(seal_archive(buffer.getvalue()))


def tampered(saved, tmp_path, change, *, checksum=True):
    header, content, arrays = read_members(saved[0])
    change(content, arrays)
    out = tmp_path / "tampered.ckpt"
    write_members(out, header, content, arrays, checksum=checksum)
    return out


def array_of(content, arrays, *keys):
    ref = content
    for k in keys:
        ref = ref[k]
    return arrays[ref["$array"]]


# ------------------------------------------------------------------------------- the file format
def test_the_file_is_an_npz_without_pickles_and_resumes_exactly(saved, tmp_path):
    path, whole = saved
    header, content, arrays = read_members(path)
    assert header["format"] == "metaswarm-checkpoint" and header["version"] == 3
    assert sorted(content) == sorted(FIELDS)
    assert all(a.dtype != object for a in arrays.values())
    assert resume(path) == whole


def test_a_pickle_that_runs_code_is_never_unpickled(tmp_path):
    marker = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    path = tmp_path / "evil.ckpt"
    path.write_bytes(pickle.dumps({"format": "metaswarm-checkpoint", "version": 3, "x": Payload()}))
    with pytest.raises(ConfigError, match="not a metaswarm checkpoint"):
        resume(path)
    assert not marker.exists()


def test_an_npz_holding_an_object_array_is_refused_without_unpickling(tmp_path, saved):
    marker = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    header, content, arrays = read_members(saved[0])
    arrays["a0"] = np.array([Payload()], dtype=object)
    buffer = io.BytesIO()
    np.savez(buffer, header=np.frombuffer(json.dumps(header).encode(), dtype=np.uint8),
             content=np.frombuffer(json.dumps(content).encode(), dtype=np.uint8), **arrays)
    path = tmp_path / "evil.ckpt"
    path.write_bytes(buffer.getvalue())
    with pytest.raises(ConfigError, match="not a metaswarm checkpoint"):
        Checkpoint.load(path)
    assert not marker.exists()


def test_every_flipped_bit_is_detected(saved, tmp_path):
    data = saved[0].read_bytes()
    out = tmp_path / "flipped.ckpt"
    positions = sorted(set(np.linspace(0, len(data) * 8 - 1, 600).astype(int).tolist()))
    positions += list(range((len(data) - 90) * 8, len(data) * 8, 7))  # the end of the directory and the seal
    for bit in positions:
        damaged = bytearray(data)
        damaged[bit // 8] ^= 1 << (bit % 8)
        out.write_bytes(bytes(damaged))
        with pytest.raises(ConfigError, match="checksum does not match|not a metaswarm checkpoint"):
            Checkpoint.load(out)


def test_truncated_files_are_refused(saved, tmp_path):
    data = saved[0].read_bytes()
    out = tmp_path / "short.ckpt"
    for size in (0, 1, 100, len(data) // 2, len(data) - 1):
        out.write_bytes(data[:size])
        with pytest.raises(ConfigError, match="not a metaswarm checkpoint"):
            Checkpoint.load(out)


# ------------------------------------------------------------------------------- every field
def leaf_paths():
    paths = [(name,) for name in FIELDS if name not in ("state", "ledger", "rng_state", "fingerprint")]
    paths += [("state", name) for name in STATE_FIELDS + ("V", "pbest_X", "pbest_cost")]
    paths += [("ledger", name) for name in LEDGER_FIELDS]
    paths += [("rng_state", "bit_generator"), ("rng_state", "state", "state"), ("rng_state", "state", "inc"),
              ("rng_state", "has_uint32"), ("rng_state", "uinteger")]
    paths += [("fingerprint", name) for name in ("problem", "dimension", "params", "n_ieq", "n_eq", "probe")]
    return paths


def _get(content, path):
    for key in path[:-1]:
        content = content[key]
    return content, path[-1]


def _changed(value, arrays):
    if isinstance(value, dict) and "$array" in value:
        a = arrays[value["$array"]]
        if a.size:
            a.flat[0] = a.flat[0] + 1 if a.dtype.kind != "b" else not a.flat[0]
        else:
            arrays[value["$array"]] = np.zeros(1)
        return value
    if isinstance(value, bool):
        return not value
    if isinstance(value, (int, float)):
        return value + 1 if value != float("inf") else 0.0
    if isinstance(value, str):
        return value + "x"
    if isinstance(value, list):
        return value[:-1] if value else [0]
    if isinstance(value, dict):
        return {**value, "extra": 1}
    return 0  # None


@pytest.mark.parametrize("path", leaf_paths(), ids=".".join)
def test_a_changed_field_is_detected_by_the_checksum(saved, tmp_path, path):
    def change(content, arrays):
        parent, key = _get(content, path)
        parent[key] = _changed(parent[key], arrays)

    with pytest.raises(ConfigError, match="checksum does not match"):
        Checkpoint.load(tampered(saved, tmp_path, change, checksum=False))


@pytest.mark.parametrize("path", leaf_paths(), ids=".".join)
def test_a_removed_field_is_detected_even_with_a_new_checksum(saved, tmp_path, path):
    def change(content, arrays):
        parent, key = _get(content, path)
        removed = parent.pop(key)
        if isinstance(removed, dict) and "$array" in removed:
            arrays.pop(removed["$array"])

    out = tampered(saved, tmp_path, change)
    with pytest.raises(ConfigError):
        Checkpoint.load(out)
        resume(out)


# A crafted file (checksum recomputed) with a value that is wrong on its face or against the others.
CRAFTED = {
    "state.best_cost lowered": (lambda c, a: c["state"].update(best_cost=c["state"]["best_cost"] / 2),
                                "state.best_cost"),
    "best_cost and its history lowered alike": (
        lambda c, a: (c["state"].update(best_cost=1e-30), c["ledger"]["history_best"].__setitem__(-1, 1e-30)),
        "problem's cost of state.best_x"),
    "state.evaluations raised": (lambda c, a: c["state"].update(evaluations=c["state"]["evaluations"] + 5),
                                 "state.evaluations"),
    "evaluations and history raised alike": (
        lambda c, a: (c["state"].update(evaluations=10**6), c["ledger"]["history_evaluations"].__setitem__(-1, 10**6)),
        "more evaluations in one iteration"),
    "state.iteration raised": (lambda c, a: c["state"].update(iteration=40), "state.iteration"),
    "state.iteration a string": (lambda c, a: c["state"].update(iteration="6"), "state.iteration"),
    "positions far outside the bounds": (lambda c, a: array_of(c, a, "state", "X").__setitem__((0, 0), 1e6),
                                         "outside the problem's bounds"),
    "best position outside the bounds": (lambda c, a: array_of(c, a, "state", "best_x").__setitem__(0, -1e6),
                                         "outside the problem's bounds"),
    "positions with NaN": (lambda c, a: array_of(c, a, "state", "X").__setitem__((1, 1), np.nan), "state.X"),
    "costs of the wrong shape": (lambda c, a: a.__setitem__(c["state"]["costs"]["$array"], np.zeros(3)),
                                 "state.costs"),
    "velocities of the wrong shape": (lambda c, a: a.__setitem__(c["state"]["V"]["$array"], np.zeros((2, 3))),
                                      "state.V"),
    "positions of another dimension": (lambda c, a: a.__setitem__(c["state"]["X"]["$array"], np.zeros((8, 4))),
                                       "state.X"),
    "garbage generator state": (lambda c, a: c.update(rng_state={"bit_generator": "PCG64", "state": 5}),
                                "rng_state"),
    "even generator increment": (lambda c, a: c["rng_state"]["state"].update(inc=2), "rng_state"),
    "another bit generator": (lambda c, a: c["rng_state"].update(bit_generator="MT19937"), "rng_state"),
    "negative seed": (lambda c, a: c.update(seed=-1), "seed"),
    "planned_iterations 0": (lambda c, a: c.update(planned_iterations=0), "planned_iterations"),
    "negative elapsed time": (lambda c, a: c.update(elapsed_s=-1.0), "elapsed_s"),
    "invalid count over the evaluations": (lambda c, a: c["ledger"].update(invalid=10**6), "ledger.invalid"),
    "last improvement in the future": (lambda c, a: c["ledger"].update(last_improvement=99),
                                       "ledger.last_improvement"),
    "a history that gets worse": (lambda c, a: c["ledger"]["history_best"].__setitem__(0, -1.0),
                                  "ledger.history_best"),
    "histories of different lengths": (lambda c, a: c["ledger"]["history_iterations"].pop(0), "ledger.history"),
    "first feasible evaluation past the budget": (lambda c, a: c["ledger"].update(first_feasible_evaluation=10**6),
                                                  "first_feasible_evaluation"),
    "inverted bounds": (lambda c, a: a.__setitem__(c["lower"]["$array"], np.full(3, 100.0)), "lower/upper"),
    "other bounds": (lambda c, a: a.__setitem__(c["upper"]["$array"], np.full(3, 7.0)), "bounds differ"),
    "other algorithm parameters": (lambda c, a: c["params"].update(population_size=9), "cannot resume with"),
    "other algorithm": (lambda c, a: c.update(algorithm="de"), "cannot resume with algorithm"),
    "other problem": (lambda c, a: (c.update(problem="ackley"), c["fingerprint"].update(problem="ackley")),
                      "cannot resume on problem"),
    "other problem parameters": (lambda c, a: c["fingerprint"].update(params={"dim": 3, "shift": 1}), "params"),
    "other constraint counts": (lambda c, a: c["fingerprint"].update(n_ieq=2), "n_ieq"),
    "other probe costs": (lambda c, a: c["fingerprint"].update(probe=[1.0, 2.0, 3.0]), "fixed points"),
    "a probe of two costs": (lambda c, a: c["fingerprint"].update(probe=[1.0, 2.0]), "fingerprint.probe"),
    "rule state of another rule": (lambda c, a: c.update(rule_state={"level": 1.0}), "rule_state"),
    "an unknown field": (lambda c, a: c.update(extra=1), "unknown field"),
    "an unknown state field of text": (lambda c, a: c["state"].update(note={"$array": "zz"}), "missing array"),
    "a tag that is not ours": (lambda c, a: c["state"].update(note={"$code": "os.system"}), "unknown tag"),
}


@pytest.mark.parametrize("name", sorted(CRAFTED))
def test_a_crafted_checkpoint_is_refused_naming_the_field(saved, tmp_path, name):
    change, words = CRAFTED[name]
    out = tampered(saved, tmp_path, lambda c, a: change(c, a))
    with pytest.raises(ConfigError, match=words.replace("(", r"\(").replace(")", r"\)")):
        resume(out)


def test_the_untouched_checkpoint_passes_the_same_helpers(saved, tmp_path):
    out = tampered(saved, tmp_path, lambda c, a: None)
    assert resume(out) == saved[1]


# ------------------------------------------------------------------------------- resuming
def test_the_checkpoint_of_another_function_with_the_same_bounds_is_refused(tmp_path):
    path = tmp_path / "run.ckpt"
    registry = ms.get_registry()
    square = ms.FunctionProblem(lambda x: float(np.sum(x**2)), [-5] * 3, [5] * 3, name="mine", vectorized=False)
    quartic = ms.FunctionProblem(lambda x: float(np.sum(x**4)), [-5] * 3, [5] * 3, name="mine", vectorized=False)
    registry.make_algorithm("pso", population_size=8).run(square, ms.MaxIterations(6), seed=1, checkpoint=path,
                                                          checkpoint_every=3)
    with pytest.raises(ConfigError, match=r"costs at 3 fixed points"):
        registry.make_algorithm("pso", population_size=8).run(quartic, ms.MaxIterations(6), resume=path)


def test_a_budget_already_overspent_is_refused_and_a_spent_one_stops_at_once(tmp_path):
    path = tmp_path / "run.ckpt"
    run_with_checkpoint(path, iterations=4)  # the last checkpoint: after iteration 3
    saved = Checkpoint.load(path)
    with pytest.raises(ConfigError, match=rf"{saved.evaluations} evaluations are already spent, more than the "
                                          rf"budget of 20"):
        resume(path, termination=ms.MaxEvaluations(20))
    with pytest.raises(ConfigError, match="3 iterations are already done, more than the limit of 2"):
        resume(path, termination=ms.MaxIterations(2))
    at_once = resume(path, termination=ms.MaxEvaluations(saved.evaluations))
    assert at_once.evaluations == saved.evaluations and at_once.stop_reason == "max_evaluations"
    assert at_once.iterations == saved.iteration


def test_stale_temporary_files_of_dead_processes_are_removed_on_the_next_start(tmp_path):
    path = tmp_path / "run.ckpt"
    dead = tmp_path / ".run.ckpt.999999999.abc123.tmp"
    dead.write_bytes(b"x" * 1000)
    live = tmp_path / f".run.ckpt.{os.getppid()}.def456.tmp"  # our parent is alive: its file may be in use
    live.write_bytes(b"y")
    other = tmp_path / ".other.ckpt.999999999.abc.tmp"
    other.write_bytes(b"z")
    registry = ms.get_registry()
    registry.make_algorithm("pso", population_size=8).run(registry.make_problem("sphere", dim=3), ms.MaxIterations(2),
                                                          seed=3, checkpoint=path, checkpoint_every=5)
    assert not path.exists() and not dead.exists()  # removed at the start, before any checkpoint is written
    dead.write_bytes(b"x" * 1000)
    run_with_checkpoint(path, iterations=4)
    assert not dead.exists() and live.exists() and other.exists()
    dead.write_bytes(b"x")
    Checkpoint.load(path)
    assert not dead.exists()


def test_state_values_of_every_kind_round_trip(tmp_path):
    path = tmp_path / "cma.ckpt"
    registry = ms.get_registry()
    problem = registry.make_problem("rastrigin", dim=3)
    make = lambda: registry.make_algorithm("cmaes", population_size=8)  # noqa: E731
    whole = make().run(problem, ms.MaxIterations(12), seed=2)
    make().run(problem, ms.MaxIterations(12), seed=2, checkpoint=path, checkpoint_every=5)
    ckpt = Checkpoint.load(path)
    kinds = {type(v) for v in ckpt.state.values()}
    assert tuple in kinds and np.ndarray in kinds and int in kinds and float in kinds
    again = Checkpoint.from_bytes(ckpt.to_bytes())
    for name, value in ckpt.state.items():
        other = again.state[name]
        assert type(other) is type(value), name
        if isinstance(value, np.ndarray):
            assert value.dtype == other.dtype and np.array_equal(value, other), name
        else:
            assert other == value or (value != value and other != other), name
    assert make().run(problem, ms.MaxIterations(12), resume=path) == whole


def test_a_constrained_checkpoint_is_checked_against_its_constraints(tmp_path):
    from metaswarm.constraints import Epsilon

    def problem(n_constraints):
        ineq = [{"type": "ineq", "fun": lambda X: X.sum(axis=1) - 2}] * n_constraints
        return ms.FunctionProblem(lambda X: (X ** 2).sum(axis=1), [-5] * 3, [5] * 3, constraints=ineq)

    path = tmp_path / "eps.ckpt"
    opt = ms.get_registry().make_algorithm("pso", population_size=12)
    full = opt.run(problem(1), ms.MaxEvaluations(600), seed=5, constraint_handling=Epsilon())
    opt.run(problem(1), ms.MaxEvaluations(600), seed=5, constraint_handling=Epsilon(), checkpoint=path,
            checkpoint_every=10)
    saved = Checkpoint.load(path)
    assert saved.fingerprint["n_ieq"] == 1 and saved.fingerprint["probe"] is not None
    resumed = opt.run(problem(1), ms.MaxEvaluations(600), resume=path, constraint_handling=Epsilon())
    assert resumed.best_cost == full.best_cost
    with pytest.raises(ConfigError, match="n_ieq 1 in the checkpoint, 2 now"):
        opt.run(problem(2), ms.MaxEvaluations(600), resume=path, constraint_handling=Epsilon())
