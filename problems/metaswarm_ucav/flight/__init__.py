"""Flying a plan in a world that differs from the plan's model, and replanning on the way.

:func:`~.simulate.fly` runs one flight (the closed loop, or the open loop with
``replan_every = None``); :func:`~.measure.flight_metrics` measures it against the true world
(:mod:`metaswarm_ucav.truth`); :func:`~.output.write_flight` writes its files and figures.
``metaswarm fly`` (:mod:`.command`) and the experiment run kind ``flight`` (:mod:`.run_kind`)
use them. See ``docs/flight.md``.
"""

from .measure import METRIC_KEYS, flight_metrics
from .params import FlightParams
from .simulate import Flight, Plan, fly, observe

__all__ = ["METRIC_KEYS", "Flight", "FlightParams", "Plan", "flight_metrics", "fly", "observe"]
