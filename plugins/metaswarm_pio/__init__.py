"""Pigeon-inspired optimisation as a metaswarm plugin.

Operators: ``map_compass`` (Eqs. 16–17), ``landmark_halving`` (Eqs. 18–20),
``parallel_landmark`` (Eqs. 23–26), ``predator_prey`` (Eqs. 21–22). Algorithms: ``pio``
(basic PIO, two phases) and ``pppio`` (predator-prey PIO), compositions of these operators.
Equations are those of the PPPIO paper (Zhang & Duan); the readings A1–A19 are those of
``docs/readings.md``; every reading of A19 is a parameter (``docs/algorithms.md``).
"""

from __future__ import annotations

from metaswarm import AlgorithmEntry, hookimpl

from .algorithms import PioParams, PppioParams, build_pio, build_pppio
from .operators import (
    OPERATORS, LandmarkHalving, MapCompass, ParallelLandmark, PredatorPrey, PredatorPreyParams, PreySelection,
)

__all__ = [
    "LandmarkHalving", "MapCompass", "ParallelLandmark", "PioParams", "PppioParams", "PredatorPrey",
    "PredatorPreyParams", "PreySelection", "build_pio", "build_pppio",
]


@hookimpl
def metaswarm_operators():
    return list(OPERATORS)


@hookimpl
def metaswarm_algorithms():
    return [
        AlgorithmEntry("pio", build_pio, PioParams, "basic pigeon-inspired optimisation: map and compass, then landmark"),
        AlgorithmEntry(
            "pppio", build_pppio, PppioParams,
            "predator-prey PIO: map and compass, parallel landmark and predator-prey at every iteration",
        ),
    ]

#: The names this plugin registers, read from this file without importing it, so that 'metaswarm list',
#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "operators": {
        'map_compass': 'PIO map and compass: V = V*exp(-R t) + rand*(X_g - X), X = X + V (Eqs. 16-17)',
        'landmark_halving': 'basic PIO landmark: keep the better half, move towards their weighted centre (Eqs. 18-20)',
        'parallel_landmark': 'PPPIO landmark: all pigeons move towards the centre of the best c*Np, weight omega(t) (Eqs. 23-26)',
        'predator_prey': 'PPPIO predator-prey: a predator near the worst pigeon chases the others away (Eqs. 21-22)',
        'prey_selection': 'greedy acceptance after predator_prey: keep a move only if it improved the pigeon (A13)',
    },
    "algorithms": {
        'pio': 'basic pigeon-inspired optimisation: map and compass, then landmark',
        'pppio': 'predator-prey PIO: map and compass, parallel landmark and predator-prey at every iteration',
    },
}
