"""The crossings of a (sub-)segment with the lines of a grid, and their merge into pieces, compiled:
the lists of :func:`.grid_kernel._pieces` for one (sub-)segment (:func:`crossing_lists`), and
its pieces one at a time in their order (:func:`merge_start`, :func:`next_piece`), with the same
floating-point operations, so the same parameters bit for bit. The merge is on the key
``index + s/2`` of the vectorised formulation, ``index`` the (sub-)segment's rank in its level's
list, ties: the ``u`` crossing first. Inlined into the walk of :mod:`.grid_walk` (its block levels
and its cells); compiled with numba on first use and cached on disk (``cache=True``), with numpy's
error model.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def crossing_range(u0, u1, first_line, last_line, step):
    """``(a, b, count)`` of the lines ``first_line + k·step``, ``k = a … b``, crossed by ``u0 → u1``
    (as :func:`.grid_kernel._crossings` computes them)."""
    du = u1 - u0
    lo = min(u0, u1)
    hi = max(u0, u1)
    a = max(np.ceil((lo - first_line) / step), 0.0)
    b = min(np.floor((hi - first_line) / step), np.floor((last_line - first_line) / step + 1e-9))
    count = 0
    if du != 0:
        c = b - a + 1
        if c > 0:
            count = int(c)
    return a, b, count


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def crossing(u0, du, a, b, m, first_line, step):
    """Parameter ``s`` of the ``m``-th crossing in the direction of travel."""
    k = a + m if du > 0 else b - m
    return (first_line + k * step - u0) / du


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def crossing_lists(u0, v0, u1, v1, first_u, last_u, first_v, last_v, step):
    """The two lists whose merge cuts the (sub-)segment ``(u0, v0) → (u1, v1)`` into pieces (as
    :func:`.grid_kernel._pieces` builds them): the ``u`` list (``s = 0``, the crossings of the
    ``u`` lines, ``s = 1``) and the ``v`` list (the crossings of the ``v`` lines), each as
    ``(start, step along s, first k, last k, length, first line, line step)``, and the number of
    pieces."""
    du = u1 - u0
    dv = v1 - v0
    au, bu, cu = crossing_range(u0, u1, first_u, last_u, step)
    av, bv, cv = crossing_range(v0, v1, first_v, last_v, step)
    return (u0, du, au, bu, cu + 2, first_u, step), (v0, dv, av, bv, cv, first_v, step), cu + cv + 1


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def merge_start(list_u, list_v, index):
    """State of the merge of :func:`crossing_lists` before its first piece, for the (sub-)segment
    of rank ``index``: the next ``u`` element, its parameter and key, the same for ``v``. The
    ``u`` list's ``s = 0`` is the start of the first piece."""
    u0, du, au, bu, nu, first_u, step = list_u
    v0, dv, av, bv, cv, first_v, _ = list_v
    su = 1.0 if nu == 2 else crossing(u0, du, au, bu, 0, first_u, step)
    sv = crossing(v0, dv, av, bv, 0, first_v, step) if cv > 0 else 0.0
    return 1, su, index + 0.5 * su, 0, sv, index + 0.5 * sv


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def next_crossing(list_u, list_v, index, state):
    """The next parameter of the merge (on the key ``index + s/2``, ties: the ``u`` element first,
    the order of :func:`.grid_kernel._pieces`) and the state after it. A piece runs from the
    previous parameter ``prev`` to ``max(s, prev)``."""
    u0, du, au, bu, nu, first_u, step = list_u
    v0, dv, av, bv, cv, first_v, _ = list_v
    iu, su, key_u, iv, sv, key_v = state
    if iv >= cv or (iu < nu and key_u <= key_v):
        s = su
        iu += 1
        if iu < nu:
            su = 1.0 if iu == nu - 1 else crossing(u0, du, au, bu, iu - 1, first_u, step)
            key_u = index + 0.5 * su
    else:
        s = sv
        iv += 1
        if iv < cv:
            sv = crossing(v0, dv, av, bv, iv, first_v, step)
            key_v = index + 0.5 * sv
    return s, (iu, su, key_u, iv, sv, key_v)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def next_piece(list_u, list_v, index, state, prev):
    """The next piece of the merge of :func:`crossing_lists`: ``(start, end, prev, state)``, from
    the previous parameter ``prev`` to ``max(s, prev)`` with ``s`` the next one
    (:func:`next_crossing`), which becomes ``prev``."""
    s, state = next_crossing(list_u, list_v, index, state)
    return prev, max(s, prev), s, state
