"""A team of UCAVs in one world, deconflicted by a minimum separation, planned by priority.

``fly --uavs N`` (or ``uavs = N`` in a flight experiment's ``[run]``) flies ``N`` UCAVs through
the same true world (zones, pop-ups, truth). UCAV ``k`` (``k = 0 … N − 1``, its priority) has its
own start and target: S and T of the scenario moved horizontally, perpendicular to S→T, by
``(k − (N − 1)/2)·team_spacing`` (:func:`team_scenarios`; raised to the terrain, U2). All take
off at ``t = 0`` at the same speed; a UCAV leaves the world when it reaches its target.

**Priority planning.** The UCAVs are flown one after the other, in priority order: UCAV 0 flies
as a single UCAV would; UCAV ``k`` plans every plan (take-off and replans) knowing the flown
tracks of UCAVs ``0 … k − 1`` (their shared intent; idealised: a higher-priority UCAV's replans
are known as soon as they are flown) and keeping ``separation`` from them
(:class:`SeparationCheck`). The cost of a team is the cost of ``N`` flights plus, per plan of
UCAV ``k``, the distance checks against ``k`` tracks; nothing is re-planned for a higher
priority, so a lower-priority UCAV may find no separated plan (its record then says so).

**The separation constraint** of a plan: the plan's smoothed path (:func:`.clearance.fillet_chords`)
flown at the UCAV's speed from the plan's time, sampled every ``separation_step`` time units
against the other tracks at the same times; the shortfall ``max(0, d + speed·Δt − d_min,sampled)
/ d`` (``d = separation``, ``Δt = separation_step``: between two samples two UCAVs at speed
``v`` come at most ``v·Δt`` closer) is a violation: ``P + shortfall`` in the plan's cost, and a
part of the violation by which replans are adopted (:mod:`.simulate`).

**The check** (:func:`min_separation`) is exact on the flown tracks as simulated (chords of the
smoothed paths, flown at constant speed): on each interval between the tracks' vertex times the
relative position is linear in time, and its smallest norm is found in closed form. The fillet
arcs lie within their chords' sagittas, so ``min_separation − s_A − s_B`` (largest sagittas)
bounds the separation of the arcs themselves (``min_separation_arcs``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from metaswarm.base.errors import ConfigError

from ..scenario import Scenario
from ..truth import Truth, World
from .clearance import fillet_chords
from .params import FlightParams


def team_scenarios(scenario: Scenario, n: int, spacing: float) -> list[Scenario]:
    """The scenarios of ``n`` UCAVs (module docstring): S and T moved perpendicular to S→T."""
    S, T = np.asarray(scenario.start, dtype=float), np.asarray(scenario.target, dtype=float)
    d = T[:2] - S[:2]
    norm = float(np.hypot(*d))
    if norm == 0:
        raise ConfigError("team: S and T coincide horizontally, so no side-by-side starts exist")
    side = np.array([-d[1], d[0]]) / norm
    out = []
    for k in range(n):
        shift = (k - (n - 1) / 2) * spacing * side
        start = (float(S[0] + shift[0]), float(S[1] + shift[1]), float(S[2]))
        target = (float(T[0] + shift[0]), float(T[1] + shift[1]), float(T[2]))
        try:
            out.append(scenario.with_overrides(start=start, target=target, name=f"{scenario.name}-uav{k + 1}"))
        except (ConfigError, ValueError) as exc:
            raise ConfigError(f"team: UCAV {k + 1} of {n} (S and T moved by {float(np.hypot(*shift)):g} "
                              f"sideways) is not a valid scenario: {exc}") from None
    return out


def track(flight) -> tuple[np.ndarray, np.ndarray]:
    """``(times, points)``: the flown track's chord ends and when the UCAV passes them."""
    P = flight.route
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    return s / flight.scenario.ucav.speed, P


def min_separation(tA, PA, tB, PB) -> tuple[float, float]:
    """Smallest distance between two piecewise-linear tracks over the time both fly, and when
    (``inf, nan`` if they never fly at the same time)."""
    end = min(tA[-1], tB[-1])
    if end < 0:
        return math.inf, math.nan
    T = np.unique(np.concatenate([tA[tA <= end], tB[tB <= end], [0.0, end]]))
    A = np.stack([np.interp(T, tA, PA[:, c]) for c in range(3)], axis=1)
    B = np.stack([np.interp(T, tB, PB[:, c]) for c in range(3)], axis=1)
    r = A - B
    if T.size == 1:
        return float(np.linalg.norm(r[0])), float(T[0])
    r0, d = r[:-1], r[1:] - r[:-1]
    dd = np.einsum("kc,kc->k", d, d)
    with np.errstate(invalid="ignore", divide="ignore"):
        tau = np.clip(np.where(dd > 0, -np.einsum("kc,kc->k", r0, d) / dd, 0.0), 0.0, 1.0)
    dist = np.linalg.norm(r0 + tau[:, None] * d, axis=1)
    j = int(np.argmin(dist))
    return float(dist[j]), float(T[j] + tau[j] * (T[j + 1] - T[j]))


class SeparationCheck:
    """The separation constraint of a plan made at ``start_time`` (module docstring)."""

    def __init__(self, others: list[tuple[np.ndarray, np.ndarray]], separation: float, speed: float,
                 start_time: float, step: float):
        self.others = others
        self.separation = float(separation)
        self.speed = float(speed)
        self.start_time = float(start_time)
        self.step = float(step)
        horizon = max((t[-1] for t, _ in others), default=start_time)
        self.times = start_time + step * np.arange(max(int(math.ceil((horizon - start_time) / step)) + 1, 1))
        pos, alive = [], []
        for t, P in others:
            pos.append(np.stack([np.interp(self.times, t, P[:, c]) for c in range(3)], axis=1))
            alive.append(self.times <= t[-1])
        self.positions = np.stack(pos) if pos else np.zeros((0, self.times.size, 3))   # (o, K, 3)
        self.alive = np.stack(alive) if alive else np.zeros((0, self.times.size), dtype=bool)

    def shortfall(self, W: np.ndarray) -> np.ndarray:
        """``max(0, d + v·Δt − d_min,sampled) / d`` of each polyline of ``W (n, p, 3)``, flown smoothed."""
        if not self.others:
            return np.zeros(W.shape[0])
        return self.shortfall_of_route(fillet_chords(W)[0])

    def shortfall_of_route(self, P: np.ndarray) -> np.ndarray:
        """The same of routes given as chords, ``(n, M, 3)`` or one ``(M, 3)``, flown as they are."""
        P = np.asarray(P, dtype=float)
        if P.ndim == 2:
            P = P[None]
        n = P.shape[0]
        if not self.others:
            return np.zeros(n)
        seg = np.linalg.norm(np.diff(P, axis=1), axis=2)
        cum = np.concatenate([np.zeros((n, 1)), np.cumsum(seg, axis=1)], axis=1)      # (n, M)
        length = cum[:, -1]
        s = self.speed * (self.times - self.start_time)                                # (K,)
        big = float(length.max()) + 1.0
        flat = (cum + big * np.arange(n)[:, None]).ravel()
        q = (s[None, :] + big * np.arange(n)[:, None])                                 # (n, K)
        idx = np.clip(np.searchsorted(flat, q.ravel(), side="right") - 1, 0, flat.size - 2).reshape(n, -1)
        M = cum.shape[1]
        row_first = (np.arange(n) * M)[:, None]
        idx = np.clip(idx, row_first, row_first + M - 2)
        c0 = flat[idx] - big * np.arange(n)[:, None]
        c1 = flat[idx + 1] - big * np.arange(n)[:, None]
        Pf = P.reshape(-1, 3)
        with np.errstate(invalid="ignore", divide="ignore"):
            u = np.clip(np.where(c1 > c0, (s[None, :] - c0) / (c1 - c0), 0.0), 0.0, 1.0)
        pos = Pf[idx] + u[..., None] * (Pf[idx + 1] - Pf[idx])                          # (n, K, 3)
        mine = s[None, :] <= length[:, None]                                            # (n, K)
        gap = np.linalg.norm(pos[:, None] - self.positions[None], axis=3)              # (n, o, K)
        gap = np.where(mine[:, None, :] & self.alive[None], gap, np.inf)
        nearest = gap.min(axis=(1, 2))
        need = self.separation + self.speed * self.step
        return np.maximum(0.0, need - nearest) / self.separation


@dataclass
class Team:
    """The flights of a team, in priority order, and the separation they kept."""

    flights: list
    separation: float
    pairs: list[dict]      # per pair (i, j): the exact minimum separation and when

    @property
    def min_separation(self) -> float:
        return min((p["min_separation"] for p in self.pairs), default=math.inf)


def fly_team(scenario: Scenario, truth: Truth | None, algorithm, params: FlightParams, seed: int,
             registry=None) -> Team:
    """Fly ``params.uavs`` UCAVs by priority (module docstring); UCAV ``k`` flies with the seed
    derived from ``seed`` and ``k``."""
    from .simulate import fly

    truth = truth if truth is not None else Truth()
    world = World(scenario, truth)
    scenarios = team_scenarios(scenario, params.uavs, params.team_spacing) if params.uavs > 1 else [scenario]
    flights, tracks = [], []
    for k, sc in enumerate(scenarios):
        uav_seed = int(seed) if k == 0 else int(np.random.SeedSequence([int(seed), 1000 + k]).generate_state(1)[0])
        flight = fly(sc, truth, algorithm, params, uav_seed, registry, world=world, others=list(tracks))
        flights.append(flight)
        tracks.append(track(flight))
    pairs = []
    for i in range(len(flights)):
        for j in range(i + 1, len(flights)):
            d, t = min_separation(*tracks[i], *tracks[j])
            sag = float(flights[i].sagitta.max(initial=0.0) + flights[j].sagitta.max(initial=0.0))
            pairs.append({"uavs": [i + 1, j + 1], "min_separation": d, "at_time": t,
                          "min_separation_arcs": d - sag})
    return Team(flights, params.separation, pairs)


def team_metrics(team: Team) -> dict:
    """Per UCAV its :func:`~.measure.flight_metrics`, and the separation kept."""
    from .measure import flight_metrics

    per = [flight_metrics(f) for f in team.flights]
    arcs = min((p["min_separation_arcs"] for p in team.pairs), default=math.inf)
    return {"uavs": per, "pairs": team.pairs, "separation": team.separation,
            "min_separation": team.min_separation, "min_separation_arcs": arcs,
            "separation_kept": bool(team.min_separation >= team.separation)}
