"""Seeds of experiment runs, derived from the base seed and the cell's identity.

``run_seed(base, problem_label, algorithm_label, run)`` is
``SeedSequence(base, spawn_key=(h(problem_label), h(algorithm_label), run))`` turned into one
63-bit integer, where ``h`` is the first 32 bits of the label's SHA-256. It depends on nothing
else: not the position of the cell in the file, not the other cells, not the executor. The
integer is stored in the run's record, so ``metaswarm run … --seed S`` repeats the run alone.
"""

from __future__ import annotations

import hashlib

import numpy as np


def label_key(label: str) -> int:
    """A stable 32-bit integer for a label (Python's ``hash`` is salted per process)."""
    return int.from_bytes(hashlib.sha256(label.encode("utf-8")).digest()[:4], "little")


def run_seed(base_seed: int, problem_label: str, algorithm_label: str, run: int) -> int:
    """The seed of run ``run`` (0-based) of the cell (problem label, algorithm label)."""
    sequence = np.random.SeedSequence(int(base_seed), spawn_key=(label_key(problem_label), label_key(algorithm_label), int(run)))
    return int(sequence.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
