"""Building blocks for algorithm plugins: boundary handling and the swarm parameter model with
the paper's defaults (``Np = 150``, ``Nc = 200``, spec A7, A8).

It imports :mod:`metaswarm.core` and :mod:`metaswarm.base`, nothing above them.
"""
