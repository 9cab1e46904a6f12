"""The predator-prey move of PPPIO (paper Eqs. 21–22) as a pure, vectorised kernel."""

from __future__ import annotations

import numpy as np


def predator_prey(
    X: np.ndarray,
    costs: np.ndarray,
    scale: np.ndarray,
    u: np.ndarray,
    rho: float,
    rho_push: float,
    offset_decay: float = 1.0,
    push_decay: float = 1.0,
    worst_becomes_predator: bool = True,
    euclidean: bool = False,
    worst: int | None = None,
) -> np.ndarray:
    """Predator-prey move (Eqs. 21–22) in coordinates ``z = (x − lb)/scale``.

    With ``scale = ub − lb`` these are the coordinates normalised to [0, 1] per dimension of
    spec A10; with ``scale = 1`` the problem's own coordinates. The predator is
    ``p = z_worst + offset_decay·ρ·u`` (Eq. 21 with ``offset_decay = 1 − t/Nc``; A11:
    ``u ~ U(−1, 1)^d`` makes the scalar term a vector); every other pigeon moves away from it.
    Per dimension (A12, the default): ``δ = z − p``, ``z ← z + sign(δ)·ρ'·e^(−|δ|)`` (Eq. 22,
    the second case's sign read as ``+``); with ``euclidean``: ``z ← z + ρ'·e^(−‖δ‖)·δ/‖δ‖``,
    along the unit direction away from the predator (a prey on the predator stays). The push
    is ``ρ' = push_decay·rho_push`` (A19h: its own ``ρ``, optionally decaying).

    Arguments: ``costs`` pick the worst pigeon; ``scale`` (d,); ``u`` (d,); ``rho`` the
    predator's offset of Eq. 21, ``rho_push`` the push of Eq. 22 (A14); ``offset_decay`` and
    ``push_decay`` the factors of this iteration, computed by the caller. The worst pigeon is
    the predator's origin: with ``worst_becomes_predator`` it takes the predator's position
    (Eq. 21 calls the predator "a possible solution", so it is evaluated like the others);
    otherwise it stays where it is. ``worst``: the index of the worst pigeon as the run's
    comparison rule finds it (C9); default the first of the highest costs. Returns the new
    positions in the original coordinates, not yet bounded.
    """
    if worst is None:
        worst = int(costs.argmax())
    p = X[worst] + offset_decay * (rho * scale) * u  # lb + scale·(z_worst + decay·ρ·u)
    D = X - p
    push = (push_decay * rho_push) * scale
    if euclidean:
        Z = D / scale
        dist = np.sqrt(np.einsum("ij,ij->i", Z, Z))[:, None]
        direction = np.divide(Z, dist, out=np.zeros_like(Z), where=dist > 0)
        X_new = X + np.exp(-dist) * direction * push
    else:
        step = np.exp(-np.abs(D) / scale)
        step *= push
        X_new = X + np.sign(D) * step
    X_new[worst] = p if worst_becomes_predator else X[worst]
    return X_new
