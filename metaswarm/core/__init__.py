"""The engine: state, problem, operator, pipeline, termination, run ledger, engine loop, optimizer,
result, checkpoint, parallel evaluation.

It imports only :mod:`metaswarm.base`; it knows no algorithm, no problem and no plugin by name.
"""
