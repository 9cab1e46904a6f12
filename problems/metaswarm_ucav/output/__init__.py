"""What the UCAV problem writes for people: figures, the flight animation and the report files.

- :mod:`.figures`: the figures of a scenario and of planned paths (the paper's Figs. 1, 6,
  8/11/14 and 9/12/15), each returned as a matplotlib figure.
- :mod:`.animation`: the animated GIF of the UCAV flying the smoothed path among the moving
  zones (:func:`~.animation.write_flight_gif`, :class:`~.animation.BlitGifWriter`).
- :mod:`.report`: the solution metrics and report files of ``metaswarm run --out`` and of
  experiment reports (:func:`~.report.solution_metrics`, :func:`~.report.write_report`).

These modules may import the problem (scenario, cost, smoothing, reference) and the terrain;
nothing outside this subpackage imports them except the plugin hooks and :mod:`metaswarm_ucav.flight`.
"""
