"""The predator-prey modification of PIO (Zhang & Duan, Eqs. 21–22) as a plugin of its own.

Operators: ``predator_prey`` (the move) and ``prey_selection`` (its greedy acceptance). They
compose with any swarm: the ``pio`` plugin's ``pppio`` and the ``pso`` plugin's ``pp-pso`` both
build on them, and both declare this plugin in ``METASWARM_REQUIRES``, so disabling it disables
them with a warning rather than leaving them half there.
"""

from __future__ import annotations

from metaswarm import hookimpl

from .kernel import predator_prey
from .operators import OPERATORS, PredatorPrey, PredatorPreyParams, PreySelection

__all__ = ["PredatorPrey", "PredatorPreyParams", "PreySelection", "predator_prey"]


@hookimpl
def metaswarm_operators():
    return list(OPERATORS)


#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "operators": {
        'predator_prey': 'PPPIO predator-prey: a predator near the worst pigeon chases the others away (Eqs. 21-22)',
        'prey_selection': 'greedy acceptance after predator_prey: keep a move only if it improved the pigeon (A13)',
    },
}
