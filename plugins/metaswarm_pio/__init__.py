"""Pigeon-inspired optimisation as a metaswarm plugin.

Operators: ``map_compass`` (Eqs. 16–17), ``landmark_halving`` (Eqs. 18–20),
``parallel_landmark`` (Eqs. 23–26); the predator-prey step (Eqs. 21–22) is the plugin
:mod:`metaswarm_predator_prey`, which ``pppio`` requires. Algorithms: ``pio``
(basic PIO, two phases) and ``pppio`` (predator-prey PIO), compositions of these operators.
Equations are those of the PPPIO paper (Zhang & Duan); the readings A1–A19 are those of
``docs/readings.md``; every reading of A19a–A19i is a parameter (``docs/algorithms.md``).
"""

from __future__ import annotations

from metaswarm import AlgorithmEntry, hookimpl
from metaswarm.registry.entries import DeferredBuild

from .operators import OPERATORS, LandmarkHalving, MapCompass, ParallelLandmark
from .params import PioParams, PppioParams

__all__ = ["LandmarkHalving", "MapCompass", "ParallelLandmark", "PioParams", "PppioParams"]


def __getattr__(name: str):
    # the builders compose the engine's pipelines: imported on first use, not with the plugin
    # (so not in __all__)
    if name in ("build_pio", "build_pppio"):
        from . import algorithms

        return getattr(algorithms, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: The plugins this one builds on (entry-point names): pppio composes the predator-prey operators.
METASWARM_REQUIRES = ("predator-prey",)


@hookimpl
def metaswarm_operators():
    return list(OPERATORS)


@hookimpl
def metaswarm_algorithms():
    return [
        AlgorithmEntry("pio", DeferredBuild("metaswarm_pio.algorithms", "build_pio"), PioParams,
                       "basic pigeon-inspired optimisation: map and compass, then landmark"),
        AlgorithmEntry(
            "pppio", DeferredBuild("metaswarm_pio.algorithms", "build_pppio"), PppioParams,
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
    },
    "algorithms": {
        'pio': 'basic pigeon-inspired optimisation: map and compass, then landmark',
        'pppio': 'predator-prey PIO: map and compass, parallel landmark and predator-prey at every iteration',
    },
}
